"""MocoInverse on opensim-core's exampleSquatToStand, solved by Moco, as a problem to race.

Muscle redundancy with given kinematics: which excitations of the 9 muscles
(plus weak reserve actuators) produce a prescribed squat-to-stand motion of
the 3-DoF model. Runs only inside the separate OpenSim virtual environment
(``opensim`` bundles its own CasADi). The model is not part of this
repository: take ``squatToStand_3dof9musc.osim`` from opensim-core
(``Bindings/Python/examples/Moco/exampleSquatToStand/``, or the same file in
the Matlab examples) and pass its path::

    /work/opensim-venv/bin/python benchmarks/moco_inverse_squat.py \
        /path/to/squatToStand_3dof9musc.osim [--output OUT.json]

The kinematics come from the example's first part, solved here too: a
torque-driven predictive squat-to-stand (muscles removed; CoordinateActuators
of 150, 300 and 150 N m on hip, knee and ankle, controls in [-1, 1]; 1 s;
hip from -2 to 0 within [-2, 0.5], knee -2 to 0 within [-2, 0], ankle -0.5 to
0 within [-0.5, 0.7]; speeds start and end at 0; minimum sum of squared
controls; 25 mesh intervals; tolerances 1e-4), low-pass filtered at 6 Hz as
the example's TableProcessor does. Its states are written next to the result
(``*_kinematics.sto``) so the other side of the race tracks the same motion;
``--kinematics FILE`` solves the inverse problem on a table written so
before, without the prediction.

The inverse problem, as the example poses it: every muscle a
DeGrooteFregly2016Muscle with activation dynamics, a compliant tendon with an
implicit normalized-tendon-force state (soleus without passive fibre force),
twice the file's maximum isometric force and an active force-length width
scale of 1.5, excitations in [0, 1]; reserves of optimal force 2 on every
coordinate (ModOpAddReserves(2)); time 0 to 1 s with a mesh interval of 0.05
s; tolerances 1e-4; sum of squared activations minimized as well
(MocoInverse: excitation effort with reserves weight 1, initial activation
equal to initial excitation, implicit auxiliary derivatives weighted 0.01,
forward finite differences).

The result JSON holds the wall times and numbers of both solves and the
inverse solution (times, states, controls).
"""

import argparse
import json
import os
import time

import opensim as osim
from moco_common import degroote_muscles, in_scratch_directory, provenance, trajectory

PREDICT_BOUNDS = {
    "/jointset/hip_r/hip_flexion_r/value": ([-2, 0.5], -2, 0),
    "/jointset/knee_r/knee_angle_r/value": ([-2, 0], -2, 0),
    "/jointset/ankle_r/ankle_angle_r/value": ([-0.5, 0.7], -0.5, 0),
}
TORQUES = {"hip_flexion_r": 150.0, "knee_angle_r": 300.0, "ankle_angle_r": 150.0}
FILTER_HZ = 6.0
INVERSE = {"mesh_interval": 0.05, "tolerance": 1e-4, "reserve_optimal_force": 2.0,
           "width_scale": 1.5, "force_scale": 2.0}


def torque_driven_model(path):
    model = osim.Model(path)
    model.updForceSet().clearAndDestroy()
    model.initSystem()
    for name, optimal_force in TORQUES.items():
        actuator = osim.CoordinateActuator()
        actuator.setName("tau_" + name)
        actuator.setCoordinate(model.updCoordinateSet().get(name))
        actuator.setOptimalForce(optimal_force)
        actuator.setMinControl(-1)
        actuator.setMaxControl(1)
        model.addComponent(actuator)
    model.finalizeConnections()
    return model


def muscle_driven_model(path):
    return degroote_muscles(osim.Model(path), INVERSE["force_scale"], INVERSE["width_scale"],
                            ("soleus_r",))


def predict_kinematics(path, sto_path):
    """The torque-driven predictive solve; writes its solution to ``sto_path``."""
    study = osim.MocoStudy()
    problem = study.updProblem()
    problem.setModel(torque_driven_model(path))
    problem.setTimeBounds(0, 1)
    for state, (bounds, initial, final) in PREDICT_BOUNDS.items():
        problem.setStateInfo(state, bounds, initial, final)
    problem.setStateInfoPattern("/jointset/.*/speed", [], 0, 0)
    problem.addGoal(osim.MocoControlGoal("effort"))
    solver = study.initCasADiSolver()
    solver.set_num_mesh_intervals(25)
    solver.set_optim_convergence_tolerance(1e-4)
    solver.set_optim_constraint_tolerance(1e-4)
    start = time.perf_counter()
    solution = study.solve()
    wall = time.perf_counter() - start
    solution.unseal()
    solution.write(sto_path)
    return {"objective": solution.getObjective(), "iterations": solution.getNumIterations(),
            "status": solution.getStatus(), "solve_wall_s": wall}


def solve_inverse(path, kinematics_sto):
    inverse = osim.MocoInverse()
    processor = osim.ModelProcessor(muscle_driven_model(path))
    processor.append(osim.ModOpAddReserves(INVERSE["reserve_optimal_force"]))
    inverse.setModel(processor)
    table = osim.TableProcessor(kinematics_sto)
    table.append(osim.TabOpLowPassFilter(FILTER_HZ))
    inverse.setKinematics(table)
    inverse.set_initial_time(0)
    inverse.set_final_time(1)
    inverse.set_mesh_interval(INVERSE["mesh_interval"])
    inverse.set_convergence_tolerance(INVERSE["tolerance"])
    inverse.set_constraint_tolerance(INVERSE["tolerance"])
    inverse.set_kinematics_allow_extra_columns(True)
    inverse.set_minimize_sum_squared_activations(True)
    start = time.perf_counter()
    inverse_solution = inverse.solve()   # keep it: the MocoSolution below is a reference
    wall = time.perf_counter() - start
    solution = inverse_solution.getMocoSolution()
    solution.unseal()
    return {
        "objective": solution.getObjective(),
        "objective_terms": {name: solution.getObjectiveTerm(name)
                            for name in ("excitation_effort", "activation_effort")},
        "iterations": solution.getNumIterations(),
        "status": solution.getStatus(),
        "success": bool(solution.success()),
        "solve_wall_s": wall,
        "solution": trajectory(solution),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="path of squatToStand_3dof9musc.osim")
    parser.add_argument("--kinematics",
                        help="solve MocoInverse on this kinematics table (e.g. the recorded "
                             "*_kinematics.sto) and skip the prediction that makes it")
    parser.add_argument("--output", default=os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "results", "moco_inverse_squat.json"),
        help="result JSON (default %(default)s); the kinematics go beside it")
    args = parser.parse_args()
    model_path = os.path.abspath(args.model)
    if not os.path.isfile(model_path):
        parser.error(f"model file not found: {model_path}")
    output = os.path.abspath(args.output)
    kinematics = os.path.splitext(output)[0] + "_kinematics.sto"
    os.makedirs(os.path.dirname(output), exist_ok=True)
    osim.Logger.removeFileSink()
    if args.kinematics:
        kinematics = os.path.abspath(args.kinematics)
        predict = None
    else:
        predict = in_scratch_directory(predict_kinematics, model_path, kinematics)
    inverse = in_scratch_directory(solve_inverse, model_path, kinematics)
    result = {
        **provenance("MocoInverse on exampleSquatToStand (benchmarks/moco_inverse_squat.py)"),
        "model": os.path.basename(model_path),
        "kinematics_file": os.path.basename(kinematics),
        "kinematics_filter_hz": FILTER_HZ,
        "problem": INVERSE,
        "predict": predict,
        "inverse": inverse,
    }
    with open(output, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    print(json.dumps({"predict": predict, **{k: inverse[k] for k in (
        "objective", "objective_terms", "iterations", "status", "solve_wall_s")}}, indent=1))
    print(f"wrote {output}" + ("" if args.kinematics else f" and {kinematics}"))


if __name__ == "__main__":
    main()
