"""The MocoInverse race: muscle redundancy with prescribed kinematics on
opensim-core's exampleSquatToStand (3 DoF, 9 muscles, reserves), as
``benchmarks/moco_inverse_squat.py`` poses it to Moco.

Ours: ``ocp.inverse.squat.squat_inverse_problem(MODEL, KINEMATICS)`` built and
solved once per fresh process, N times (``--repeat``); timed: the problem
(from the processed model: its DAE, the splined kinematics, the mechanics
along the motion), the NLP and solver build, and the solve; also the whole
process and its peak resident memory.  Moco: the recorded
``benchmarks/results/moco_inverse_squat.json`` (``--moco-result``), or, with
``--moco-python`` (the interpreter of a virtual environment with
``opensim``), ``moco_inverse_squat.py --kinematics`` rerun M times in fresh
processes on the same kinematics table, interleaved with ours.  MocoInverse's ``solve()`` (its wall time) includes
its model processing (the reserves) and problem set-up, as our "problem +
build + solve" does; neither includes reading the ``.osim`` file and making
its muscles De Groote's (``osim.Model`` and the replacement before Moco's
timer; ``squat_inverse_model``, timed apart as ``model_s``, for ours, also
reported added in, ``speedup_including_our_model_read``).

Reported: times, Ipopt iterations, objective and terms, peak memory, the
ratio of the medians, the relative objective difference, Moco's terms by our
goals' quadrature on its own solution, and the residual of our equations of
motion under Moco's tendon forces and reserves (how far the two models'
mechanics differ).  With ``--opensim-python`` (or ``--moco-python``), our
problem is also solved with OpenSim's path lengths, lengthening speeds and
moment arms (``moco_inverse_mechanics.py``) in place of ours, and OpenSim's
inverse dynamics and paths are compared with ours: what remains of the
objective difference then is not the models'.  Usage::

    python benchmarks/bench_moco_inverse.py MODEL --repeat 3

The model is not part of this repository (opensim-core's
``Bindings/Python/examples/Moco/exampleSquatToStand/squatToStand_3dof9musc.osim``).
Writes ``benchmarks/results/moco_inverse.json``.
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

from bench_hanging_muscle import run_measured
from common import machine, write_json

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MOCO_RESULT = os.path.join(HERE, "results", "moco_inverse_squat.json")
KINEMATICS = os.path.join(HERE, "results", "moco_inverse_squat_kinematics.sto")


def solve_once(model_path, kinematics_path):
    """One problem + build + solve in this process."""
    start = time.perf_counter()
    from ocp.inverse.squat import squat_inverse_model, squat_inverse_problem

    imported = time.perf_counter()
    model = squat_inverse_model(model_path)
    loaded = time.perf_counter()
    problem = squat_inverse_problem(model, kinematics_path)
    posed = time.perf_counter()
    problem.build()
    built = time.perf_counter()
    solution = problem.solve()
    solved = time.perf_counter()
    return {"objective": solution.objective, "objective_terms": solution.objective_terms,
            "iterations": solution.iterations, "status": solution.status,
            "success": solution.success, "motion_residual_nm": solution.motion_residual,
            "import_s": imported - start, "model_s": loaded - imported,
            "problem_s": posed - loaded, "build_s": built - posed, "solve_s": solved - built,
            "problem_build_solve_s": solved - loaded,
            "model_problem_build_solve_s": solved - imported, "in_process_s": solved - start,
            "solution": {"time": solution.time.tolist(),
                         "series": {k: v.tolist() for k, v in solution.series.items()}}}


def measured_json(command, output_flag):
    """Run ``command`` plus ``output_flag PATH`` in a fresh process; the JSON it
    writes to PATH, its wall time and peak resident memory."""
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "out.json")
        wall, rss = run_measured(command + [output_flag, path])
        with open(path) as fh:
            return json.load(fh), wall, rss


def run_ours(model_path, kinematics_path):
    result, wall, rss = measured_json([sys.executable, os.path.abspath(__file__), model_path,
                                       "--kinematics", kinematics_path], "--child")
    result["process_wall_s"], result["peak_rss_mb"] = wall, rss
    return result


def run_moco(python, model_path, kinematics_path):
    result, wall, rss = measured_json([python, os.path.join(HERE, "moco_inverse_squat.py"),
                                       model_path, "--kinematics", kinematics_path],
                                      "--output")
    inverse = result["inverse"]
    inverse["process_wall_s"], inverse["peak_rss_mb"] = wall, rss
    return inverse


def with_opensim_paths(python, model_path, kinematics_path):
    """Our problem solved with OpenSim's path lengths, lengthening speeds and
    moment arms (``moco_inverse_mechanics.py``) instead of ours; and how far
    OpenSim's inverse dynamics and paths are from ours."""
    import dataclasses

    import numpy as np

    from ocp.inverse.squat import squat_inverse_problem

    problem = squat_inverse_problem(model_path, kinematics_path)
    mech = problem.mechanics()
    with tempfile.TemporaryDirectory() as scratch:
        motion, out = os.path.join(scratch, "motion.json"), os.path.join(scratch, "out.json")
        with open(motion, "w") as fh:
            json.dump({"times": mech.times.tolist(), "coordinates": mech.coordinates,
                       "q": mech.q.tolist(), "qdot": mech.qdot.tolist(),
                       "qddot": mech.qddot.tolist()}, fh)
        subprocess.run([python, os.path.join(HERE, "moco_inverse_mechanics.py"), model_path,
                        motion, out], check=True, capture_output=True)
        with open(out) as fh:
            theirs = json.load(fh)
    if theirs["muscles"] != mech.muscles:
        raise RuntimeError(f"OpenSim's muscles {theirs['muscles']} are not ours {mech.muscles}")
    arms = np.array(theirs["moment_arms"])
    lengths, speeds = np.array(theirs["lengths"]), np.array(theirs["speeds"])
    largest = {
        "required_nm": dict(zip(mech.coordinates, np.max(np.abs(
            np.array(theirs["required"]) - mech.required), axis=0).tolist())),
        "length_mm": dict(zip(mech.muscles, (1e3 * np.max(np.abs(lengths - mech.lengths),
                                                          axis=0)).tolist())),
        "moment_arm_mm": dict(zip(mech.muscles, (1e3 * np.max(np.abs(arms - mech.moment_arms),
                                                              axis=(0, 1))).tolist()))}
    problem.use_mechanics(dataclasses.replace(mech, lengths=lengths, speeds=speeds,
                                              moment_arms=arms, tension_gains=-arms))
    solution = problem.solve()
    return {"objective": solution.objective, "objective_terms": solution.objective_terms,
            "iterations": solution.iterations, "status": solution.status,
            "largest_differences_opensim_minus_ours": largest}


def moco_terms(moco):
    """Moco's terms with the tendon-force-rate term (the objective minus the
    two recorded goals: Moco reports its implicit-derivative penalty only in
    the total)."""
    terms = dict(moco["objective_terms"])
    terms["tendon_force_rates"] = moco["objective"] - sum(terms.values())
    return terms


def median(runs, key):
    values = [run[key] for run in runs if key in run]
    return statistics.median(values) if values else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="path of squatToStand_3dof9musc.osim")
    parser.add_argument("--kinematics", default=KINEMATICS,
                        help="the kinematics table (default: Moco's recorded prediction)")
    parser.add_argument("--repeat", type=int, default=3, help="our solves (default 3)")
    parser.add_argument("--moco-python", help="python of a virtual environment with opensim")
    parser.add_argument("--moco-repeat", type=int, default=1,
                        help="Moco runs with --moco-python (default 1; ~1 min each)")
    parser.add_argument("--opensim-python",
                        help="python with opensim for the solve with OpenSim's muscle paths "
                             "(default: --moco-python; skipped without either)")
    parser.add_argument("--moco-result", default=MOCO_RESULT,
                        help="Moco's recorded solve, used without --moco-python")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "moco_inverse.json"))
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    load_start = os.getloadavg()
    model_path = os.path.abspath(args.model)
    if not os.path.isfile(model_path):
        parser.error(f"model file not found: {model_path}")
    kinematics_path = os.path.abspath(args.kinematics)
    if not os.path.isfile(kinematics_path):
        parser.error(f"kinematics file not found: {kinematics_path}")
    for name in ("repeat", "moco_repeat"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be a positive integer")
    if args.child:
        with open(args.child, "w") as fh:
            json.dump(solve_once(model_path, kinematics_path), fh)
        return
    ours, moco = [], []
    for k in range(args.repeat):
        ours.append(run_ours(model_path, kinematics_path))
        print(f"symmuscle run {k + 1}/{args.repeat}: {ours[-1]['problem_build_solve_s']:.2f} s, "
              f"{ours[-1]['iterations']} iterations, objective {ours[-1]['objective']:.6f}",
              flush=True)
        if args.moco_python and k < args.moco_repeat:
            moco.append(run_moco(args.moco_python, model_path, kinematics_path))
            print(f"Moco run {k + 1}: {moco[-1]['solve_wall_s']:.1f} s, "
                  f"{moco[-1]['iterations']} iterations, objective {moco[-1]['objective']:.6f}",
                  flush=True)
    recorded = not moco
    if recorded:
        with open(args.moco_result) as fh:
            moco = [json.load(fh)["inverse"]]
    from ocp.inverse.squat import moco_solution_check, squat_inverse_problem

    problem = squat_inverse_problem(model_path, kinematics_path)
    check = moco_solution_check(problem, moco[0]["solution"])
    keys = ("problem_build_solve_s", "model_problem_build_solve_s", "model_s", "problem_s",
            "build_s", "solve_s", "process_wall_s", "peak_rss_mb")
    mine = {"objective": ours[0]["objective"], "objective_terms": ours[0]["objective_terms"],
            "iterations": ours[0]["iterations"], "status": ours[0]["status"],
            **{f"median_{k}": median(ours, k) for k in keys}, "runs": ours}
    theirs = {"objective": moco[0]["objective"], "objective_terms": moco_terms(moco[0]),
              "iterations": moco[0]["iterations"], "status": moco[0]["status"],
              **{f"median_{k}": median(moco, k) for k in ("solve_wall_s", "process_wall_s",
                                                          "peak_rss_mb")},
              "runs": [{k: v for k, v in run.items() if k != "solution"} for run in moco]}
    result = {
        "model": os.path.basename(model_path), "kinematics": os.path.basename(kinematics_path),
        "repeats": args.repeat, "machine": machine(load_start),
        "symmuscle": mine, "moco": theirs, "moco_from_recorded_result": recorded,
        "speedup_moco_solve_over_symmuscle_problem_build_solve":
            theirs["median_solve_wall_s"] / mine["median_problem_build_solve_s"],
        "speedup_including_our_model_read":
            theirs["median_solve_wall_s"] / mine["median_model_problem_build_solve_s"]
            if mine["median_model_problem_build_solve_s"] else None,
        "objective_relative_difference": mine["objective"] / theirs["objective"] - 1,
        "term_relative_differences": {k: mine["objective_terms"][k] / v - 1
                                      for k, v in theirs["objective_terms"].items()},
        "moco_terms_by_our_quadrature": {k: check[k] for k in ("excitation_effort",
                                                                "activation_effort")},
        "our_motion_residual_on_moco_solution_nm":
            check["our_motion_residual_on_moco_solution_nm"],
    }
    opensim_python = args.opensim_python or args.moco_python
    if opensim_python:
        paths = with_opensim_paths(opensim_python, model_path, kinematics_path)
        paths["objective_relative_difference_to_moco"] = \
            paths["objective"] / theirs["objective"] - 1
        paths["term_relative_differences_to_moco"] = {
            k: paths["objective_terms"][k] / v - 1 for k, v in theirs["objective_terms"].items()}
        result["with_opensim_muscle_paths"] = paths
    for run in ours[1:]:
        run.pop("solution", None)
    write_json(args.out, result)
    s, m = mine, theirs
    print(f"symmuscle: {s['median_problem_build_solve_s']:.2f} s (median of {len(ours)}; "
          f"problem {s['median_problem_s']:.2f}, build {s['median_build_s']:.2f}, solve "
          f"{s['median_solve_s']:.2f}), {s['iterations']} iterations, objective "
          f"{s['objective']:.6f}, peak {s['median_peak_rss_mb']:.0f} MB")
    print(f"Moco:      {m['median_solve_wall_s']:.1f} s ({'recorded' if recorded else 'rerun'}),"
          f" {m['iterations']} iterations, objective {m['objective']:.6f}")
    print(f"speed-up {result['speedup_moco_solve_over_symmuscle_problem_build_solve']:.1f}x "
          f"({result['speedup_including_our_model_read'] or float('nan'):.1f}x with our model "
          f"read, {s['median_model_s'] or float('nan'):.2f} s); "
          f"objective {result['objective_relative_difference']:+.2e} (relative); terms "
          + ", ".join(f"{k} {v:+.2e}" for k, v in result["term_relative_differences"].items()))
    print("our motion residual on Moco's solution (N m): " + ", ".join(
        f"{k} {v:.3f}" for k, v in result["our_motion_residual_on_moco_solution_nm"].items()))
    if "with_opensim_muscle_paths" in result:
        paths = result["with_opensim_muscle_paths"]
        print(f"with OpenSim's muscle paths: objective {paths['objective']:.6f} "
              f"({paths['objective_relative_difference_to_moco']:+.2e} relative to Moco), "
              f"{paths['iterations']} iterations")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    main()
