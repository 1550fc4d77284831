"""The Moco paper's predictive squat-to-stand, solved by Moco, as a problem to race.

Runs only inside the separate OpenSim virtual environment (``opensim`` bundles
its own CasADi and must not share a process with the ``casadi`` package). The
model is not part of this repository: take ``resources/squat_to_stand_4dof9musc.osim``
from https://github.com/stanfordnmbl/mocopaper and pass its path::

    /work/opensim-venv/bin/python benchmarks/moco_squat_to_stand.py \
        /path/to/squat_to_stand_4dof9musc.osim [--intervals 50] [--output OUT.json]

One solve per process (Moco's CasADi solver keeps state between solves);
the race runner starts this script once per run and measures the process.

The problem (Dembia et al. 2020, PLoS Comput Biol 16(12): e1008493, the
predictive squat-to-stand of Table 1), as posed here:

* model processing: every muscle becomes a DeGrooteFregly2016Muscle with
  twice its maximum isometric force (the model has one leg), no passive fibre
  force and, where the file's muscle has a compliant tendon, an implicit
  normalized-tendon-force state;
* time from 0 to a free final time in [0.1, 2] s;
* squat start (degrees, from the ARED initial states, adjusted so that the
  centre of mass is over the feet): lumbar -22, hip -98, knee -104, ankle
  -30; each coordinate's value bounded by [1.5 x start, 0.5] (knee [1.5 x
  start, 0]) and ending at 0 (standing); all speeds start and end at 0;
* goals: the sum of squared controls (MocoControlGoal, weight 1), initial
  activation equal to initial excitation (MocoInitialActivationGoal), the
  final time (MocoFinalTimeGoal, weight 1);
* solver: MocoCasADiSolver, Hermite-Simpson, 50 mesh intervals, implicit
  multibody dynamics with the accelerations' squares added at weight 0.001,
  the implicit auxiliary (tendon force) derivatives' squares at weight 0.001,
  convergence and constraint tolerances 1e-3 (``--tolerance`` changes both),
  forward finite differences;
* initial guess: Moco's default, with normalized tendon forces 0.1 (compliant
  tendons),
  activations and excitations 0.05.

The result JSON holds the final time, objective, Ipopt iterations, status, the
wall time of ``study.solve()`` and the whole solution (times, states,
controls, derivatives) for comparison.
"""

import argparse
import json
import math
import os
import time

import opensim as osim
from moco_common import in_scratch_directory, provenance, trajectory

#: start pose (degrees) and the upper bound of each coordinate's trajectory
START_POSE = {
    "/jointset/back/lumbar_extension/value": (-22.0, 0.5),
    "/jointset/hip_r/hip_extension_r/value": (-98.0, 0.5),
    "/jointset/knee_r/knee_extension_r/value": (-104.0, 0.0),
    "/jointset/ankle_r/ankle_plantarflexion_r/value": (-30.0, 0.5),
}
SOLVER = {
    "multibody_dynamics_mode": "implicit",
    "minimize_implicit_multibody_accelerations": True,
    "implicit_multibody_accelerations_weight": 0.001,
    "minimize_implicit_auxiliary_derivatives": True,
    "implicit_auxiliary_derivatives_weight": 0.001,
    "optim_convergence_tolerance": 1e-3,
    "optim_constraint_tolerance": 1e-3,
    "optim_finite_difference_scheme": "forward",
    "transcription_scheme": "hermite-simpson",
}
FINAL_TIME_BOUNDS = (0.1, 2.0)
GUESS = {"normalized_tendon_force": 0.1, "activation": 0.05, "excitation": 0.05}


def processed_model(path):
    """The squat model with De Groote muscles as the paper processes it."""
    model = osim.Model(path)
    model.finalizeConnections()
    osim.DeGrooteFregly2016Muscle.replaceMuscles(model)
    for muscle in model.getMuscles():
        muscle.set_max_isometric_force(2.0 * muscle.get_max_isometric_force())
        dgf = osim.DeGrooteFregly2016Muscle.safeDownCast(muscle)
        dgf.set_ignore_passive_fiber_force(True)
        dgf.set_tendon_compliance_dynamics_mode("implicit")
    model.finalizeConnections()
    return model


def build_study(model, intervals):
    study = osim.MocoStudy()
    study.setName("squat_to_stand")
    problem = study.updProblem()
    problem.setModelAsCopy(model)
    problem.setTimeBounds(0, list(FINAL_TIME_BOUNDS))
    for path, (start_degrees, upper) in START_POSE.items():
        start = math.radians(start_degrees)
        problem.setStateInfo(path, [1.5 * start, upper], start, 0)
    problem.setStateInfoPattern("/jointset/.*/speed", [], 0, 0)
    problem.addGoal(osim.MocoControlGoal("effort"))
    problem.addGoal(osim.MocoInitialActivationGoal("initial_activation"))
    problem.addGoal(osim.MocoFinalTimeGoal("final_time"))
    solver = study.initCasADiSolver()
    for name, value in SOLVER.items():
        getattr(solver, "set_" + name)(value)
    solver.set_num_mesh_intervals(intervals)
    solver.resetProblem(problem)
    guess = solver.createGuess()
    n = guess.getNumTimes()
    model.initSystem()
    for muscle in model.getMuscles():
        path = muscle.getAbsolutePathString()
        constant = lambda value: osim.createVectorLinspace(n, value, value)  # noqa: E731
        if not muscle.get_ignore_tendon_compliance():
            guess.setState(f"{path}/normalized_tendon_force",
                           constant(GUESS["normalized_tendon_force"]))
        guess.setState(f"{path}/activation", constant(GUESS["activation"]))
        guess.setControl(path, constant(GUESS["excitation"]))
    solver.setGuess(guess)
    return study


def solve(path, intervals):
    start = time.perf_counter()
    study = build_study(processed_model(path), intervals)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    solution = study.solve()
    wall = time.perf_counter() - start
    solution.unseal()
    return {
        **provenance("Moco predictive squat-to-stand (benchmarks/moco_squat_to_stand.py)"),
        "model": os.path.basename(path),
        "intervals": intervals,
        "final_time": solution.getFinalTime(),
        "objective": solution.getObjective(),
        "objective_terms": {name: solution.getObjectiveTerm(name)
                            for name in ("effort", "final_time")},
        "iterations": solution.getNumIterations(),
        "status": solution.getStatus(),
        "success": bool(solution.success()),
        "setup_wall_s": setup,
        "solve_wall_s": wall,
        "moco_solver_duration_s": solution.getSolverDuration(),
        "problem": {"start_pose_degrees": {k: v[0] for k, v in START_POSE.items()},
                    "value_upper_bounds": {k: v[1] for k, v in START_POSE.items()},
                    "final_time_bounds": FINAL_TIME_BOUNDS, "solver": SOLVER,
                    "guess": GUESS},
        "solution": trajectory(solution, derivatives=True),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="path of squat_to_stand_4dof9musc.osim")
    parser.add_argument("--intervals", type=int, default=50,
                        help="mesh intervals (default %(default)s, as the paper)")
    parser.add_argument("--tolerance", type=float, default=SOLVER["optim_convergence_tolerance"],
                        help="convergence and constraint tolerance (default %(default)s, "
                             "the paper's)")
    parser.add_argument("--output", default=os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "results", "moco_squat_to_stand.json"),
        help="result JSON (default %(default)s)")
    args = parser.parse_args()
    if args.intervals < 1:
        parser.error(f"--intervals must be a positive integer, got {args.intervals}")
    if not args.tolerance > 0:
        parser.error(f"--tolerance must be positive, got {args.tolerance}")
    SOLVER["optim_convergence_tolerance"] = SOLVER["optim_constraint_tolerance"] = \
        args.tolerance
    model_path = os.path.abspath(args.model)
    if not os.path.isfile(model_path):
        parser.error(f"model file not found: {model_path}")
    osim.Logger.removeFileSink()
    result = in_scratch_directory(solve, model_path, args.intervals)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    shown = ("final_time", "objective", "objective_terms", "iterations", "status",
             "success", "solve_wall_s")
    print(json.dumps({key: result[key] for key in shown}, indent=1))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
