"""Muscle redundancy as muscles are added: ``ocp.inverse.MuscleRedundancyProblem``
on imported models of 9 to 80 muscles along one synthetic motion, with
MUMPS's permuting scaling off (the problem's default,
``ocp.inverse.problem.DEFAULT_IPOPT_OPTIONS``) and with MUMPS's automatic
choice (Ipopt's default, ``mumps_permuting_scaling=7``), alternating, in
one process.

The model files are not part of this repository: opensim-models'
``Models/Rajagopal/Rajagopal2016.osim`` and
``Models/Gait10dof18musc/gait10dof18musc.osim``, and opensim-core's Moco
example ``exampleSquatToStand/squatToStand_3dof9musc.osim``::

    python benchmarks/bench_inverse_many_muscles.py MODEL [MODEL ...] --repeat 3

The motion (no measured data is needed): over 1 s, every free coordinate
whose name holds a key of ``MOVED`` swings sinusoidally about a centre with
an amplitude (radians; hip flexion 0.3 +- 0.4, knee flexion 0.7 +- 0.4,
ankle 0 +- 0.25, lumbar extension -0.1 +- 0.1; left and right half a cycle
apart), negated for a coordinate whose range lies mostly below zero (a knee
that flexes negatively), clipped to its range; the other free coordinates
stay at their defaults (clipped too); 101 samples.
The problem is the walking benchmark's (``bench_inverse_walking.py``):
DeGrooteFregly2016 muscles, compliant tendons, no passive fibre force,
force-length width scale 1.5, mesh interval 0.05 s, tolerance 1e-4,
squared activations minimized too; a reserve of optimal force 1 on every
free coordinate and 1000 on the pelvis's (no ground contact: the pelvis
reserves hold the body up).  Reported per model and setting: medians of
problem + build + solve and of the solve alone, iterations, time per
iteration, objective; and the ratio of the two settings' solve times.
Writes ``benchmarks/results/inverse_many_muscles.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from bench_inverse_walking import SETTINGS, walking_model  # noqa: E402
from common import machine, write_json  # noqa: E402

from ocp.inverse import MuscleRedundancyProblem, PrescribedKinematics  # noqa: E402

#: Moved coordinates (by name part): centre and amplitude (rad), flexion positive.
MOVED = {"hip_flexion": (0.3, 0.4), "knee_angle": (0.7, 0.4), "ankle_angle": (0.0, 0.25),
         "lumbar_extension": (-0.1, 0.1)}
PELVIS_RESERVE, OTHER_RESERVE = 1000.0, 1.0
DURATION, SAMPLES = 1.0, 101
#: The settings compared: the problem's default and MUMPS's automatic choice.
SETTINGS_COMPARED = {"permuting scaling off (default)": None,
                     "MUMPS automatic (Ipopt's default)": {"ipopt": {"mumps_permuting_scaling": 7}}}


def synthetic_motion(model):
    """The benchmark's motion (module docstring) as PrescribedKinematics."""
    t = np.linspace(0.0, DURATION, SAMPLES)
    values = {}
    for c in model.coordinates():
        if not c.is_free:
            continue
        low, high = c.range
        moved = [shape for key, shape in MOVED.items() if key in c.name]
        if moved:
            centre, amplitude = moved[0]
            sign = 1.0 if high >= -low else -1.0
            phase = np.pi if c.name.endswith("_l") else 0.0
            value = sign * (centre + amplitude * np.sin(2 * np.pi * t / DURATION + phase))
        else:
            value = np.full_like(t, c.default_value)
        values[c.name] = np.clip(value, low, high)
    return PrescribedKinematics(t, values)


def reserves_of(model):
    return {c.name: PELVIS_RESERVE if c.name.startswith("pelvis") else OTHER_RESERVE
            for c in model.coordinates() if c.is_free}


def solve_once(model_path, options):
    model = walking_model(model_path)
    start = time.perf_counter()
    problem = MuscleRedundancyProblem(
        model, synthetic_motion(model), reserves=reserves_of(model),
        mesh_interval=SETTINGS["mesh_interval"], tolerance=SETTINGS["tolerance"],
        minimize_sum_squared_activations=True, excitation_bounds=(0.0, 1.0), options=options)
    solution = problem.solve()
    total = time.perf_counter() - start
    return {"total_s": total, "solve_s": solution.timings["solve_s"],
            "iterations": solution.iterations, "objective": solution.objective,
            "status": solution.status, "muscles": len(problem.muscles),
            "coordinates": len(problem.coordinates)}


def main():
    load_start = os.getloadavg()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", help="OpenSim model files")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=os.path.join(HERE, "results",
                                                      "inverse_many_muscles.json"))
    args = parser.parse_args()
    rows = []
    for path in args.models:
        runs = {name: [] for name in SETTINGS_COMPARED}
        for _ in range(args.repeat):
            for name, options in SETTINGS_COMPARED.items():
                run = solve_once(path, options)
                runs[name].append(run)
                print(f"{os.path.basename(path)} ({run['muscles']} muscles), {name}: "
                      f"{run['total_s']:.2f} s, solve {run['solve_s']:.2f} s, "
                      f"{run['iterations']} iterations, objective {run['objective']:.6g}, "
                      f"{run['status']}", flush=True)
        first = next(iter(runs.values()))[0]
        row = {"model": os.path.basename(path), "muscles": first["muscles"],
               "coordinates": first["coordinates"], "settings": {}}
        for name, results in runs.items():
            solve = statistics.median(r["solve_s"] for r in results)
            iterations = statistics.median(r["iterations"] for r in results)
            row["settings"][name] = {
                "median_total_s": statistics.median(r["total_s"] for r in results),
                "median_solve_s": solve, "median_iterations": iterations,
                "ms_per_iteration": 1e3 * solve / max(iterations, 1), "runs": results}
        default, automatic = (row["settings"][name]["median_solve_s"]
                              for name in SETTINGS_COMPARED)
        row["solve_speedup_of_default"] = automatic / default
        print(f"{row['model']}: solve {default:.2f} s against {automatic:.2f} s, "
              f"{row['solve_speedup_of_default']:.2f}x", flush=True)
        rows.append(row)
    write_json(args.out, {"benchmark": "ocp.inverse with many muscles, MUMPS permuting scaling "
                          "off against automatic (benchmarks/bench_inverse_many_muscles.py)",
                          "settings": {**SETTINGS, "duration": DURATION, "samples": SAMPLES,
                                       "pelvis_reserve": PELVIS_RESERVE,
                                       "other_reserve": OTHER_RESERVE},
                          "machine": machine(load_start), "rows": rows})


if __name__ == "__main__":
    main()
