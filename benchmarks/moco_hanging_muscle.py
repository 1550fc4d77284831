"""Moco's exampleHangingMuscle as a reference optimal-control problem to race.

Runs only inside the separate OpenSim virtual environment (``opensim`` bundles
its own CasADi and must not share a process with the ``casadi`` package)::

    python3 -m venv /work/opensim-venv
    /work/opensim-venv/bin/pip install opensim numpy

    # one solve in this process (Ipopt's log on stdout):
    /work/opensim-venv/bin/python benchmarks/moco_hanging_muscle.py
    # N solves, each in a fresh process; median wall time:
    /work/opensim-venv/bin/python benchmarks/moco_hanging_muscle.py --repeat 5
    # the converged optimum of the same discretization, for tests:
    /work/opensim-venv/bin/python benchmarks/moco_hanging_muscle.py \
        --tolerance 1e-8 --output tests/data/moco_hanging_muscle_tol1e-8.json

The problem (as in opensim-core's exampleHangingMuscle, +x is downward):
a 0.5 kg body on a slider joint (coordinate "height") hangs under gravity
9.81 m/s^2 along +x from a DeGrooteFregly2016Muscle whose path runs from the
ground origin to the body origin: Fo 30 N, lo 0.10 m, T 0.05 m, tendon strain
at one normalized force 0.10, fiber damping 0.01, Vmax 10 lo/s, pennation
0.10 rad, activation dynamics and a compliant tendon with an implicit
normalized-tendon-force state. Lift it from height 0.15 to 0.14 (bounds
[0.14, 0.16]) from rest to rest (speed bounds [-1, 1]), excitation in
[0.01, 1], final time in [0.05, 1], minimizing the final time. Initial
activation equals initial excitation (MocoInitialActivationGoal, a
constraint); the initial normalized tendon force derivative is pushed towards
zero (MocoInitialVelocityEquilibriumDGFGoal in cost mode, weight 0.001).
Solver: MocoCasADiSolver, Hermite-Simpson, 25 mesh intervals, implicit
multibody dynamics (as the example), convergence and constraint tolerances
1e-4, Ipopt. The example's metabolics probes and display geometry are left
out: they do not enter the optimal control problem.

The result JSON (default benchmarks/results/moco_hanging_muscle.json) holds
the final time, Ipopt iterations, solver status, the solve wall time of every
run (``study.solve()`` only) and of every whole process, and the median.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import opensim as osim
from moco_common import provenance

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUTPUT = os.path.join(HERE, "results", "moco_hanging_muscle.json")

MUSCLE = {
    "max_isometric_force": 30.0,
    "optimal_fiber_length": 0.10,
    "tendon_slack_length": 0.05,
    "tendon_strain_at_one_norm_force": 0.10,
    "fiber_damping": 0.01,
    "max_contraction_velocity": 10.0,
    "pennation_angle_at_optimal": 0.10,
    "ignore_activation_dynamics": False,
    "ignore_tendon_compliance": False,
    "tendon_compliance_dynamics_mode": "implicit",
}
SOLVER = {
    "transcription_scheme": "hermite-simpson",
    "num_mesh_intervals": 25,
    "multibody_dynamics_mode": "implicit",
    "optim_convergence_tolerance": 1e-4,
    "optim_constraint_tolerance": 1e-4,
    "optim_solver": "ipopt",
}
INITIAL_EQUILIBRIUM_WEIGHT = 0.001


def build_model():
    """Point mass hanging from a DeGrooteFregly2016 muscle, +x downward."""
    model = osim.Model()
    model.setName("hanging_muscle")
    model.set_gravity(osim.Vec3(9.81, 0, 0))
    body = osim.Body("body", 0.5, osim.Vec3(0), osim.Inertia(1))
    model.addComponent(body)

    joint = osim.SliderJoint("joint", model.getGround(), body)
    joint.updCoordinate().setName("height")
    model.addComponent(joint)

    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.setName("muscle")
    for name, value in MUSCLE.items():
        getattr(muscle, "set_" + name)(value)
    muscle.addNewPathPoint("origin", model.updGround(), osim.Vec3(0))
    muscle.addNewPathPoint("insertion", body, osim.Vec3(0))
    model.addForce(muscle)
    model.finalizeConnections()
    return model


def build_study(model):
    study = osim.MocoStudy()
    study.setName("hanging_muscle")
    problem = study.updProblem()
    problem.setModelAsCopy(model)
    problem.setTimeBounds(0, [0.05, 1.0])
    problem.setStateInfo("/joint/height/value", [0.14, 0.16], 0.15, 0.14)
    problem.setStateInfo("/joint/height/speed", [-1, 1], 0, 0)
    problem.setControlInfo("/forceset/muscle", [0.01, 1])

    initial_activation = osim.MocoInitialActivationGoal("initial_activation")
    problem.addGoal(initial_activation)
    equilibrium = osim.MocoInitialVelocityEquilibriumDGFGoal(
        "initial_velocity_equilibrium")
    equilibrium.setMode("cost")
    equilibrium.setWeight(INITIAL_EQUILIBRIUM_WEIGHT)
    problem.addGoal(equilibrium)
    problem.addGoal(osim.MocoFinalTimeGoal("final_time"))

    solver = study.initCasADiSolver()
    for name, value in SOLVER.items():
        getattr(solver, "set_" + name)(value)
    return study, solver


def parallel_setting(solver):
    """Moco's 'parallel' option (unset means: use all cores)."""
    try:
        return solver.get_parallel()
    except RuntimeError:   # optional property, not set
        return os.environ.get("OPENSIM_MOCO_PARALLEL",
                              "unset (Moco default: all cores)")


def solve_once():
    """Build and solve the problem once; return the numbers of this run."""
    start = time.perf_counter()
    study, solver = build_study(build_model())
    setup = time.perf_counter() - start
    start = time.perf_counter()
    solution = study.solve()
    solve = time.perf_counter() - start
    solution.unseal()
    return {
        "final_time": solution.getFinalTime(),
        "objective": solution.getObjective(),
        "iterations": solution.getNumIterations(),
        "status": solution.getStatus(),
        "success": bool(solution.success()),
        "setup_wall_s": setup,
        "solve_wall_s": solve,
        "moco_solver_duration_s": solution.getSolverDuration(),
        "parallel": parallel_setting(solver),
    }


def run_child(result_path):
    """Solve in this process; write the run's numbers to result_path."""
    with tempfile.TemporaryDirectory() as scratch:
        os.chdir(scratch)           # Moco may write files into the cwd
        result = solve_once()
    with open(result_path, "w") as f:
        json.dump(result, f)


def set_tolerance(tolerance):
    """Moco's convergence and constraint tolerances (both)."""
    SOLVER["optim_convergence_tolerance"] = tolerance
    SOLVER["optim_constraint_tolerance"] = tolerance


def run_in_subprocess(quiet):
    """One solve in a fresh Python process; returns its result and wall time."""
    with tempfile.TemporaryDirectory() as scratch:
        result_path = os.path.join(scratch, "run.json")
        command = [sys.executable, os.path.abspath(__file__),
                   "--child", result_path,
                   "--tolerance", repr(SOLVER["optim_convergence_tolerance"])]
        start = time.perf_counter()
        subprocess.run(command, check=True,
                       stdout=subprocess.DEVNULL if quiet else None)
        process_wall = time.perf_counter() - start
        with open(result_path) as f:
            result = json.load(f)
    result["process_wall_s"] = process_wall
    return result


def summarize(runs):
    first = runs[0]
    solve_times = [run["solve_wall_s"] for run in runs]
    process_times = [run["process_wall_s"] for run in runs
                     if "process_wall_s" in run]
    summary = {
        **provenance("Moco exampleHangingMuscle (benchmarks/moco_hanging_muscle.py)"),
        "final_time": first["final_time"],
        "objective": first["objective"],
        "iterations": first["iterations"],
        "status": first["status"],
        "success": first["success"],
        "repeats": len(runs),
        "median_solve_wall_s": statistics.median(solve_times),
        "solve_wall_s": solve_times,
        "process_wall_s": process_times,
        "all_runs_identical": all(
            (run["final_time"], run["iterations"], run["status"])
            == (first["final_time"], first["iterations"], first["status"])
            for run in runs),
        "runs": runs,
        "problem": {
            "muscle": MUSCLE,
            "solver": SOLVER,
            "body_mass_kg": 0.5,
            "gravity": [9.81, 0, 0],
            "height": {"bounds": [0.14, 0.16], "initial": 0.15, "final": 0.14},
            "speed": {"bounds": [-1, 1], "initial": 0, "final": 0},
            "excitation_bounds": [0.01, 1],
            "final_time_bounds": [0.05, 1.0],
            "goals": ["MocoFinalTimeGoal",
                      "MocoInitialActivationGoal (endpoint constraint)",
                      "MocoInitialVelocityEquilibriumDGFGoal (cost, weight "
                      f"{INITIAL_EQUILIBRIUM_WEIGHT})"],
        },
        "notes": "solve_wall_s times study.solve() only; process_wall_s is the "
                 "whole subprocess (Python start, import opensim, model build, "
                 "solve). Moco's CasADi solver uses finite differences for the "
                 "model's derivatives; 'parallel' 1 evaluates them on all cores.",
    }
    if process_times:
        summary["median_process_wall_s"] = statistics.median(process_times)
    return summary


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=0, metavar="N",
                        help="run N solves, each in its own process")
    parser.add_argument("--output", default=DEFAULT_OUTPUT,
                        help="result JSON path (default %(default)s)")
    parser.add_argument("--verbose", action="store_true",
                        help="with --repeat, show the subprocesses' Ipopt logs")
    parser.add_argument("--tolerance", type=float, default=1e-4,
                        help="convergence and constraint tolerance "
                             "(default %(default)s, as the example)")
    parser.add_argument("--child", metavar="PATH", help=argparse.SUPPRESS)
    return parser.parse_args()


def main():
    args = parse_args()
    set_tolerance(args.tolerance)
    osim.Logger.removeFileSink()          # write no opensim.log here
    if args.child:
        run_child(args.child)
        return
    if args.repeat > 0:
        runs = [run_in_subprocess(quiet=not args.verbose)
                for _ in range(args.repeat)]
    else:
        with tempfile.TemporaryDirectory() as scratch:
            cwd = os.getcwd()
            os.chdir(scratch)
            try:
                runs = [solve_once()]
            finally:
                os.chdir(cwd)
    summary = summarize(runs)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    shown = ("opensim_version", "final_time", "iterations", "status",
             "success", "all_runs_identical", "repeats", "median_solve_wall_s",
             "solve_wall_s", "median_process_wall_s", "process_wall_s")
    print(json.dumps({key: summary[key] for key in shown if key in summary},
                     indent=1))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
