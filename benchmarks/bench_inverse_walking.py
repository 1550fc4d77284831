"""Muscle redundancy on walking with measured ground reaction forces:
``ocp.inverse.MuscleRedundancyProblem(..., external_loads=...)`` on
Gait10dof18musc (10 DoF, 18 muscles), with and without the loads, and
optionally OpenSim Moco's MocoInverse on the same problem.

The files are not part of this repository: the model ``gait10dof18musc.osim``
(opensim-models ``Models/Gait10dof18musc/``) and, from opensim-models
``Pipelines/Gait10dof18musc/``, the IK kinematics
``OutputReference/IK/subject01_walk_IK.mot`` and the loads
``ExperimentalData/subject01_walk_grf.xml`` (naming
``subject01_walk_grf.mot``, which must lie beside it)::

    python benchmarks/bench_inverse_walking.py MODEL IK.mot GRF.xml --repeat 3 \
        [--moco-python /work/osim-venv/bin/python]

The problem (as the pipeline's ID and Moco's walking examples pose it):
the IK coordinates (degrees converted; their times, printed with 8 digits,
put on the uniform grid they round, which moves them by < 4e-9 s; written
as a radian table both solvers read), low-pass filtered at 6 Hz; 0.6 to
1.4 s (a right stance with both feet on the force plates at its ends);
every muscle DeGrooteFregly2016 with activation dynamics and a compliant
tendon (normalized tendon force state), no passive fibre force, active
force-length width scale 1.5, excitations in [0, 1]; pelvis residuals of
optimal force 250 N m (tilt) and 50 N (translations), a lumbar actuator of
100 N m (no muscle crosses the lumbar joint) and reserves of 1 N m on the
leg joints, all unbounded and weighted 1; mesh interval 0.05 s; tolerances
1e-4; squared activations minimized too.

Reported per solve: time (problem + build + solve, in this process, from
the imported and processed model: its DAE, the kinematics and loads read
and splined, the mechanics along the motion, the NLP, Ipopt),
Ipopt iterations, objective and terms; per coordinate the RMS of the
required generalized force and of the reserve's (the reserves' share of
the leg joints: the ratio of their sums); Moco's time, iterations and
objective when ``--moco-python`` is given (it is run once, with and
without loads, and abandoned after ``--moco-timeout`` seconds).  Writes
``benchmarks/results/inverse_walking.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from common import machine, write_json  # noqa: E402

from ocp.inverse import MuscleRedundancyProblem, PrescribedKinematics, reserve_name  # noqa: E402
from ocp.inverse.models import degroote_inverse_model  # noqa: E402
from symmuscle.opensim_io import write_storage  # noqa: E402

SETTINGS = {"initial_time": 0.6, "final_time": 1.4, "mesh_interval": 0.05, "tolerance": 1e-4,
            "lowpass_cutoff": 6.0, "width_scale": 1.5}
RESIDUALS = {"pelvis_tilt": 250.0, "pelvis_tx": 50.0, "pelvis_ty": 50.0,
             "lumbar_extension": 100.0}
LEG_RESERVE = 1.0


def walking_model(model_path):
    """The imported model, its muscles made DeGrooteFregly2016 as the problem needs."""
    return degroote_inverse_model(model_path, width_scale=SETTINGS["width_scale"],
                                  no_passive_force=True)


def reserves_of(model):
    return {c.name: RESIDUALS.get(c.name, LEG_RESERVE) for c in model.coordinates()
            if c.is_free}


def write_uniform_kinematics(model, ik_path, out_path):
    """The IK coordinates (radians) on the uniform grid of their times, as a
    ``/jointset/J/C/value`` table; the largest time moved (s)."""
    names = list(reserves_of(model))
    table = PrescribedKinematics.from_table(ik_path, names)
    grid = np.linspace(table.time[0], table.time[-1], table.time.size)
    joints = {c.name: j.name for j in model.joints() for c in j.coordinates}
    write_storage(out_path, grid, {f"/jointset/{joints[c]}/{c}/value": table.samples[c]
                                   for c in names})
    return float(np.max(np.abs(grid - table.time)))


def solve_ours(model_path, kinematics_path, loads_path):
    model = walking_model(model_path)
    start = time.perf_counter()
    problem = MuscleRedundancyProblem(
        model, kinematics_path, reserves=reserves_of(model),
        initial_time=SETTINGS["initial_time"], final_time=SETTINGS["final_time"],
        mesh_interval=SETTINGS["mesh_interval"], tolerance=SETTINGS["tolerance"],
        lowpass_cutoff=SETTINGS["lowpass_cutoff"], excitation_bounds=(0.0, 1.0),
        minimize_sum_squared_activations=True, external_loads=loads_path)
    solution = problem.solve()
    wall = time.perf_counter() - start
    weights = problem.quadrature_weights()
    mech = problem.mechanics()

    def rms(values):
        return float(np.sqrt(weights @ values ** 2 / weights.sum()))

    required, reserve = {}, {}
    for j, c in enumerate(problem.coordinates):
        required[c] = rms(mech.required[:, j])
        reserve[c] = rms(problem.reserves[c] * solution[f"{reserve_name(model, c)}.control"])
    legs = [c for c in problem.coordinates if c not in RESIDUALS]
    return {"problem_build_solve_s": wall, "iterations": solution.iterations,
            "objective": solution.objective, "objective_terms": solution.objective_terms,
            "status": solution.status, "success": solution.success,
            "motion_residual": solution.motion_residual,
            "required_rms": required, "reserve_rms": reserve,
            "leg_reserves_share": sum(reserve[c] for c in legs) / sum(required[c] for c in legs),
            "loads": [load.name for load in model.external_forces()]}


def run_moco(python, model_path, kinematics_path, loads_path, reserves, no_loads, timeout):
    with tempfile.TemporaryDirectory() as scratch:
        out = os.path.join(scratch, "moco.json")
        command = [python, os.path.join(HERE, "moco_inverse_walking.py"), model_path,
                   kinematics_path, loads_path, "--output", out, "--reserves",
                   json.dumps(reserves), "--initial-time", str(SETTINGS["initial_time"]),
                   "--final-time", str(SETTINGS["final_time"]),
                   "--mesh-interval", str(SETTINGS["mesh_interval"]),
                   "--tolerance", str(SETTINGS["tolerance"])] + (["--no-loads"] if no_loads
                                                                 else [])
        start = time.perf_counter()
        try:
            subprocess.run(command, check=True, capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"finished": False, "abandoned_after_s": timeout}
        except subprocess.CalledProcessError as error:
            return {"finished": False, "error": error.stderr.decode()[-2000:]}
        wall = time.perf_counter() - start
        with open(out) as stream:
            result = json.load(stream)["inverse"]
    result.pop("solution", None)
    result.update(finished=True, process_wall_s=wall)
    return result


def main():
    load_start = os.getloadavg()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="gait10dof18musc.osim")
    parser.add_argument("ik", help="subject01_walk_IK.mot")
    parser.add_argument("external_loads", help="subject01_walk_grf.xml")
    parser.add_argument("--repeat", type=int, default=3, help="our solves with loads")
    parser.add_argument("--moco-python", help="python of a virtual environment with opensim")
    parser.add_argument("--moco-timeout", type=float, default=300.0)
    parser.add_argument("--out", default=os.path.join(HERE, "results", "inverse_walking.json"))
    args = parser.parse_args()
    paths = [os.path.abspath(p) for p in (args.model, args.ik, args.external_loads)]
    for path in paths:
        if not os.path.isfile(path):
            parser.error(f"file not found: {path}")
    if args.repeat < 1:
        parser.error("--repeat must be a positive integer")
    model_path, ik_path, loads_path = paths
    with tempfile.TemporaryDirectory() as scratch:
        kinematics = os.path.join(scratch, "walking_kinematics.sto")
        moved = write_uniform_kinematics(walking_model(model_path), ik_path, kinematics)
        runs = []
        for k in range(args.repeat):
            runs.append(solve_ours(model_path, kinematics, loads_path))
            print(f"with loads, run {k + 1}: {runs[-1]['problem_build_solve_s']:.2f} s, "
                  f"{runs[-1]['iterations']} iterations, objective {runs[-1]['objective']:.4f}, "
                  f"leg reserves' share {runs[-1]['leg_reserves_share']:.4f}", flush=True)
        unloaded = solve_ours(model_path, kinematics, None)
        print(f"without loads: {unloaded['problem_build_solve_s']:.2f} s, "
              f"{unloaded['iterations']} iterations, objective {unloaded['objective']:.4f}",
              flush=True)
        moco = {}
        if args.moco_python:
            reserves = reserves_of(walking_model(model_path))
            for key, no_loads in (("with_loads", False), ("without_loads", True)):
                moco[key] = run_moco(args.moco_python, model_path, kinematics, loads_path,
                                     reserves, no_loads, args.moco_timeout)
                print(f"Moco {key}: {moco[key]}", flush=True)
    times = [r["problem_build_solve_s"] for r in runs]
    result = {
        "benchmark": "ocp.inverse on Gait10dof18musc walking with ground reaction forces "
                     "(benchmarks/bench_inverse_walking.py)",
        "files": [os.path.basename(p) for p in paths], "settings": SETTINGS,
        "residuals_and_reserves": reserves_of(walking_model(model_path)),
        "kinematics_times_moved_s": moved,
        "machine": machine(load_start),
        "with_loads": {"median_problem_build_solve_s": statistics.median(times),
                       "runs": runs},
        "without_loads": unloaded, "moco": moco or None,
    }
    ours = {"with_loads": runs[0], "without_loads": unloaded}
    for key, theirs in moco.items():
        if theirs.get("finished"):
            theirs["objective_relative_difference_ours_minus_moco"] = \
                (ours[key]["objective"] - theirs["objective"]) / abs(theirs["objective"])
    if moco.get("with_loads", {}).get("finished"):
        result["moco_over_ours_time"] = moco["with_loads"]["solve_wall_s"] / \
            statistics.median(times)
    write_json(args.out, result)


if __name__ == "__main__":
    main()
