"""MocoInverse on the Gait10dof18musc walking data with its ground reaction
forces, posed as ``benchmarks/bench_inverse_walking.py`` poses it to
``ocp.inverse``.

Runs only inside OpenSim's own virtual environment::

    /work/osim-venv/bin/python benchmarks/moco_inverse_walking.py MODEL KINEMATICS \
        EXTERNAL_LOADS --output OUT.json [--initial-time 0.6 --final-time 1.4]

``KINEMATICS``: the radian ``/jointset/J/C/value`` table the benchmark writes
(the IK coordinates on a uniform time grid); ``EXTERNAL_LOADS``: the
pipeline's ``subject01_walk_grf.xml`` (``ModOpAddExternalLoads``).  The
problem: every muscle a DeGrooteFregly2016Muscle with activation dynamics, a
compliant tendon with an implicit normalized-tendon-force state, no passive
fibre force, active force-length width scale 1.5, excitations in [0, 1];
one CoordinateActuator per coordinate with unbounded control (optimal
forces from ``--reserves``, a JSON object, as the benchmark's); kinematics
low-pass filtered at 6 Hz; mesh interval and tolerances as given; squared
activations minimized too.  ``--no-loads`` leaves the loads out.
"""

import argparse
import json
import math
import os
import time

import opensim as osim
from moco_common import degroote_muscles, in_scratch_directory, provenance, trajectory


def muscle_driven_model(path, loads, reserves):
    processor = osim.ModelProcessor(path)
    if loads:
        processor.append(osim.ModOpAddExternalLoads(loads))
    model = degroote_muscles(processor.process(), width_scale=1.5, no_passive_force=True)
    for name, force in reserves.items():
        coordinate = model.updCoordinateSet().get(name)
        actuator = osim.CoordinateActuator()
        joint = coordinate.getJoint().getName()
        actuator.setName(f"reserve_jointset_{joint}_{name}")
        actuator.setCoordinate(coordinate)
        actuator.setOptimalForce(force)
        actuator.setMinControl(-math.inf)
        actuator.setMaxControl(math.inf)
        model.addForce(actuator)
    model.finalizeConnections()
    return model


def solve_inverse(args, reserves):
    inverse = osim.MocoInverse()
    model = muscle_driven_model(args.model, None if args.no_loads else args.external_loads,
                                reserves)
    inverse.setModel(osim.ModelProcessor(model))
    table = osim.TableProcessor(args.kinematics)
    table.append(osim.TabOpLowPassFilter(6.0))
    inverse.setKinematics(table)
    inverse.set_initial_time(args.initial_time)
    inverse.set_final_time(args.final_time)
    inverse.set_mesh_interval(args.mesh_interval)
    inverse.set_convergence_tolerance(args.tolerance)
    inverse.set_constraint_tolerance(args.tolerance)
    inverse.set_kinematics_allow_extra_columns(True)
    inverse.set_minimize_sum_squared_activations(True)
    start = time.perf_counter()
    inverse_solution = inverse.solve()
    wall = time.perf_counter() - start
    solution = inverse_solution.getMocoSolution()
    solution.unseal()
    return {"objective": solution.getObjective(),
            "objective_terms": {name: solution.getObjectiveTerm(name)
                                for name in ("excitation_effort", "activation_effort")},
            "iterations": solution.getNumIterations(), "status": solution.getStatus(),
            "success": bool(solution.success()), "solve_wall_s": wall,
            "solution": trajectory(solution)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model")
    parser.add_argument("kinematics")
    parser.add_argument("external_loads")
    parser.add_argument("--output", required=True)
    parser.add_argument("--reserves", required=True, help="JSON {coordinate: optimal force}")
    parser.add_argument("--initial-time", type=float, default=0.6)
    parser.add_argument("--final-time", type=float, default=1.4)
    parser.add_argument("--mesh-interval", type=float, default=0.05)
    parser.add_argument("--tolerance", type=float, default=1e-4)
    parser.add_argument("--no-loads", action="store_true")
    args = parser.parse_args()
    for name in ("model", "kinematics", "external_loads"):
        setattr(args, name, os.path.abspath(getattr(args, name)))
    osim.Logger.removeFileSink()
    result = {**provenance("MocoInverse on Gait10dof18musc walking "
                           "(benchmarks/moco_inverse_walking.py)"),
              "inverse": in_scratch_directory(solve_inverse, args, json.loads(args.reserves))}
    with open(args.output, "w") as stream:
        json.dump(result, stream)


if __name__ == "__main__":
    main()
