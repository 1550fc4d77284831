"""The race against OpenSim Moco on its exampleHangingMuscle.

Solves ``ocp.reference_problems.hanging_muscle_problem()`` (the same model,
bounds and goals as Moco's example, built from model components through
``model.dae()``; Hermite-Simpson, 25 mesh intervals, tolerances 1e-4) once
per fresh process, N times, and reports the median wall time of building
(model, DAE, NLP, solver) + solving, the final time and the iterations.
Alternating with it, in fresh processes too, it solves the floor: the same
NLP written by hand with ``casadi.nlpsol`` (``bench_ocp_floor.floor_nlp``),
and reports our time over the floor's.  With ``--moco-python`` (the
interpreter of a separate virtual environment with ``opensim``, see
``benchmarks/moco_hanging_muscle.py``) it runs Moco's solves in the same
session, alternating with ours, so that the ratio is measured under the same
machine load.  Each process's peak resident memory is recorded too.

Usage::

    python benchmarks/bench_hanging_muscle.py --repeat 5 \\
        --moco-python /work/opensim-venv/bin/python

Writes ``benchmarks/results/hanging_muscle.json``.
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

from common import write_json

HERE = os.path.dirname(os.path.abspath(__file__))


def solve_once(tolerance):
    """One build + solve in this process (after the imports); the numbers of the run."""
    start = time.perf_counter()
    from ocp.reference_problems import hanging_muscle_problem

    imported = time.perf_counter()
    problem = hanging_muscle_problem(intervals=25, transcription="hermite_simpson")
    solution = problem.solve(quiet=True, tolerance=tolerance, constraint_tolerance=tolerance)
    done = time.perf_counter()
    solve = solution.stats["wall_time"] - solution.stats["build_time"]
    return {"final_time": solution.t_final, "iterations": solution.iterations,
            "status": solution.stats["return_status"], "success": solution.success,
            "build_s": done - imported - solve, "solve_s": solve,
            "build_and_solve_s": done - imported, "in_process_s": done - start}


def floor_once(tolerance):
    """The hand-written nlpsol floor, built and solved in this process."""
    from bench_ocp_floor import time_floor

    run = time_floor(tolerance)
    run["build_and_solve_s"] = run.pop("total_s")
    return run


#: Runs a command and prints the peak resident memory (kB) of its process tree.
_PEAK_RSS = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, "
             "stdout=subprocess.DEVNULL); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")


def run_measured(command):
    """Run ``command`` in a fresh process; its wall time (s) and peak RSS (MB)."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _PEAK_RSS, *command], check=True,
                          capture_output=True, text=True)
    return time.perf_counter() - start, int(done.stdout.split()[-1]) / 1024


def run_ours(tolerance, child="ours"):
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "run.json")
        wall, rss = run_measured([sys.executable, os.path.abspath(__file__), "--child", path,
                                  "--child-runs", child, "--tolerance", repr(tolerance)])
        with open(path) as fh:
            result = json.load(fh)
    result["process_wall_s"], result["peak_rss_mb"] = wall, rss
    return result


def run_moco(python, tolerance):
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "moco.json")
        wall, rss = run_measured([python, os.path.join(HERE, "moco_hanging_muscle.py"),
                                  "--tolerance", repr(tolerance), "--output", path])
        with open(path) as fh:
            summary = json.load(fh)
    run = summary["runs"][0]
    run["opensim_version"] = summary["opensim_version"]
    run["process_wall_s"], run["peak_rss_mb"] = wall, rss
    return run


def median(runs, key):
    return statistics.median(run[key] for run in runs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--tolerance", type=float, default=1e-4)
    parser.add_argument("--moco-python", help="python of a virtual environment with opensim")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "hanging_muscle.json"))
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--child-runs", choices=("ours", "floor"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        once = solve_once if args.child_runs == "ours" else floor_once
        with open(args.child, "w") as fh:
            json.dump(once(args.tolerance), fh)
        return
    ours, floor, moco = [], [], []
    for k in range(args.repeat):
        ours.append(run_ours(args.tolerance))
        floor.append(run_ours(args.tolerance, "floor"))
        print(f"run {k + 1}/{args.repeat}: symmuscle {ours[-1]['build_and_solve_s']:.3f} s, "
              f"floor {floor[-1]['build_and_solve_s']:.3f} s", end="", flush=True)
        if args.moco_python:
            moco.append(run_moco(args.moco_python, args.tolerance))
            print(f", Moco {moco[-1]['solve_wall_s']:.3f} s", end="")
        print()
    result = {"tolerance": args.tolerance, "repeats": args.repeat, "symmuscle": {
        "final_time": ours[0]["final_time"], "iterations": ours[0]["iterations"],
        "status": ours[0]["status"], "median_build_and_solve_s": median(ours, "build_and_solve_s"),
        "median_build_s": median(ours, "build_s"), "median_solve_s": median(ours, "solve_s"),
        "median_process_wall_s": median(ours, "process_wall_s"),
        "median_peak_rss_mb": median(ours, "peak_rss_mb"), "runs": ours}}
    result["floor"] = {
        "final_time": floor[0]["final_time"], "iterations": floor[0]["iterations"],
        **{f"median_{key}": median(floor, key) for key in
           ("build_and_solve_s", "build_s", "solve_s", "process_wall_s", "peak_rss_mb")},
        "runs": floor}
    result["symmuscle_over_floor"] = statistics.median(
        a["build_and_solve_s"] / b["build_and_solve_s"] for a, b in zip(ours, floor))
    print(f"floor:     t_f {floor[0]['final_time']:.7f} s, {floor[0]['iterations']} iterations, "
          f"median build + solve {result['floor']['median_build_and_solve_s']:.3f} s; "
          f"symmuscle / floor (median of the runs' ratios) {result['symmuscle_over_floor']:.2f}")
    print(f"symmuscle: t_f = {ours[0]['final_time']:.7f} s, {ours[0]['iterations']} iterations, "
          f"median build + solve {result['symmuscle']['median_build_and_solve_s']:.3f} s "
          f"(build {result['symmuscle']['median_build_s']:.3f} s), whole process "
          f"{result['symmuscle']['median_process_wall_s']:.3f} s, peak memory "
          f"{result['symmuscle']['median_peak_rss_mb']:.0f} MB")
    if moco:
        result["moco"] = {"final_time": moco[0]["final_time"], "iterations": moco[0]["iterations"],
                          "status": moco[0]["status"], "opensim_version": moco[0]["opensim_version"],
                          "median_solve_s": median(moco, "solve_wall_s"),
                          "median_process_wall_s": median(moco, "process_wall_s"),
                          "median_peak_rss_mb": median(moco, "peak_rss_mb"),
                          "median_setup_and_solve_s": statistics.median(
                              r["solve_wall_s"] + r["setup_wall_s"] for r in moco),
                          "runs": moco}
        speedup = result["moco"]["median_solve_s"] / result["symmuscle"]["median_build_and_solve_s"]
        result["speedup_moco_solve_over_symmuscle_build_and_solve"] = speedup
        result["final_time_relative_difference"] = \
            ours[0]["final_time"] / moco[0]["final_time"] - 1
        print(f"Moco:      t_f = {moco[0]['final_time']:.7f} s, {moco[0]['iterations']} iterations, "
              f"median solve {result['moco']['median_solve_s']:.3f} s, whole process "
              f"{result['moco']['median_process_wall_s']:.3f} s, peak memory "
              f"{result['moco']['median_peak_rss_mb']:.0f} MB")
        print(f"speed-up {speedup:.1f}x; final times differ by "
              f"{result['final_time_relative_difference']:.2e} (relative)")
    write_json(args.out, result)


if __name__ == "__main__":
    main()
