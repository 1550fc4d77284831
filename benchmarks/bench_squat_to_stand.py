"""The race against OpenSim Moco on a real model: the Moco paper's predictive
squat-to-stand (Dembia et al. 2020, Table 1) on ``squat_to_stand_4dof9musc.osim``.

Solves ``ocp.squat_to_stand.squat_to_stand_problem(MODEL)`` (the imported
model with De Groote muscles as Moco processes it, Hermite-Simpson, 50 mesh
intervals, tolerances 1e-3, Moco's guess) once per fresh process, N times,
and with ``--moco-python`` (the interpreter of a separate virtual environment
with ``opensim``) Moco's solve of the same problem
(``benchmarks/moco_squat_to_stand.py``), also in fresh processes, M times,
in the same session.  Reported: wall times, Ipopt iterations, objective and
its terms, final time, peak resident memory of each process, the ratio of
the medians, the relative differences of objective and final time, and the
largest differences of the coordinate trajectories.  Our objective terms are
also evaluated on Moco's own solution (``moco_terms_in_our_goals``): the two
objectives are the same function when these reproduce Moco's terms; and our
model's residual on it (``our_residual_on_moco_solution``, largest of each
row): how far the two models are apart.

The model is not part of this repository: take
``resources/squat_to_stand_4dof9musc.osim`` from
https://github.com/stanfordnmbl/mocopaper.  Usage::

    python benchmarks/bench_squat_to_stand.py MODEL --repeat 3 \\
        --moco-python /work/opensim-venv/bin/python --moco-repeat 1

Our solves use :data:`FASTEST` (``derivatives='pointwise'``, 2 threads);
``--compile`` adds ``compiled=True`` (its first, compiling run is timed
and recorded too; ``--cold`` compiles in every run), ``--threads`` sets
the threads and ``--automatic-derivatives`` solves with CasADi's
derivatives of the whole NLP (``derivatives='automatic'``).

Without ``--moco-python``, Moco's numbers are read from
``benchmarks/results/moco_squat_to_stand.json`` (``--moco-result``), a
solve recorded earlier on the same machine.  Writes
``benchmarks/results/squat_to_stand.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time

from bench_hanging_muscle import run_measured
from common import machine, write_json

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MOCO_RESULT = os.path.join(HERE, "results", "moco_squat_to_stand.json")


#: The fastest solver settings measured, a first run included (README, "The
#: race on a real model"): the residual's sparse per-point derivatives on 2
#: threads, not compiled (compiling costs minutes once, and did not pay
#: reliably on the loaded machine).
FASTEST = {"derivatives": "pointwise", "compiled": False, "threads": 2}


def solver_options(args):
    """The ``solve`` keywords of the command line: :data:`FASTEST` unless
    ``--automatic-derivatives``; ``--threads`` and ``--compile`` adjust."""
    if args.automatic_derivatives:
        return {"derivatives": "automatic"}
    return {**FASTEST, "threads": args.threads, "compiled": args.compile}


def solve_once(model_path, intervals, options):
    """One build + solve in this process; the numbers and the trajectory."""
    start = time.perf_counter()
    from ocp.squat_to_stand import (TOLERANCE, squat_to_stand_problem, trajectory_of,
                                    weighted_terms)

    problem = squat_to_stand_problem(model_path, intervals=intervals)
    setup = time.perf_counter() - start
    solution = problem.solve(quiet=True, tolerance=TOLERANCE, constraint_tolerance=TOLERANCE,
                             raise_on_failure=False, **options)
    stats = solution.stats
    return {"final_time": solution.t_final, "objective": solution.objective,
            "objective_terms": weighted_terms(problem, solution.goals), "iterations": solution.iterations,
            "status": stats["return_status"], "success": bool(stats["success"]),
            "setup_s": setup, "build_s": stats["build_time"],
            "solve_s": stats["wall_time"] - stats["build_time"],
            "build_and_solve_s": stats["wall_time"],
            "in_process_s": time.perf_counter() - start,
            "function_evaluation_s": {key[len("t_wall_"):]: value for key, value in stats.items()
                                      if key.startswith("t_wall_nlp")},
            "options": options, "solution": trajectory_of(solution, problem)}


def run_ours(model_path, intervals, flags, cache_dir=None):
    """One solve in a fresh process; with ``cache_dir``, compiled code is
    cached there (a new empty directory: a cold run that compiles)."""
    if cache_dir is not None:
        os.environ["SYMMUSCLE_CACHE_DIR"] = cache_dir      # inherited by the child
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "run.json")
        wall, rss = run_measured([sys.executable, os.path.abspath(__file__), model_path,
                                  "--child", path, "--intervals", str(intervals), *flags])
        with open(path) as fh:
            result = json.load(fh)
    result["process_wall_s"], result["peak_rss_mb"] = wall, rss
    return result


def run_moco(python, model_path, intervals):
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "moco.json")
        wall, rss = run_measured([python, os.path.join(HERE, "moco_squat_to_stand.py"),
                                  model_path, "--intervals", str(intervals), "--output", path])
        with open(path) as fh:
            result = json.load(fh)
    result["process_wall_s"], result["peak_rss_mb"] = wall, rss
    return result


def median(runs, key):
    values = [run[key] for run in runs if key in run]
    return statistics.median(values) if values else None


def comparison(ours, moco, model_path, intervals):
    """Relative differences, trajectory differences and our terms on Moco's solution."""
    import numpy as np

    from ocp.squat_to_stand import (moco_objective_terms, our_names_of_moco,
                                    residual_on_trajectory, squat_to_stand_problem,
                                    terms_on_trajectory)

    moco_solution = moco["solution"]
    moco_tau = np.asarray(moco_solution["time"]) / moco_solution["time"][-1]
    ours_solution = ours["solution"]
    names = our_names_of_moco(moco_solution)
    largest = {}
    for moco_name, name in names["states"].items():
        if name in ours_solution["states"] and name.endswith(".value"):
            ours_tau = np.asarray(ours_solution["time"]) / ours_solution["time"][-1]
            values = np.interp(moco_tau, ours_tau, ours_solution["states"][name])
            largest[name] = float(np.max(np.abs(values - moco_solution["states"][moco_name])))
    out = {"objective_relative_difference": ours["objective"] / moco["objective"] - 1,
           "final_time_relative_difference": ours["final_time"] / moco["final_time"] - 1,
           "largest_coordinate_difference_rad": largest}
    if moco_solution.get("derivatives"):
        problem = squat_to_stand_problem(model_path, intervals=intervals)
        out["moco_terms"] = moco_objective_terms(moco)
        out["moco_terms_in_our_goals"] = terms_on_trajectory(problem, moco_solution)
        out["our_residual_on_moco_solution"] = residual_on_trajectory(problem, moco_solution)
    return out


def summary(runs, keys):
    first = runs[0]
    out = {key: first[key] for key in ("final_time", "objective", "iterations", "status")}
    out.update({f"median_{key}": median(runs, key) for key in keys})
    out["runs"] = runs
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", help="path of squat_to_stand_4dof9musc.osim")
    parser.add_argument("--repeat", type=int, default=3, help="our solves (default 3)")
    parser.add_argument("--moco-python", help="python of a virtual environment with opensim")
    parser.add_argument("--moco-repeat", type=int, default=1,
                        help="Moco solves with --moco-python (default 1; ~4 min each)")
    parser.add_argument("--moco-result", default=MOCO_RESULT,
                        help="Moco's recorded solve used without --moco-python")
    parser.add_argument("--intervals", type=int, default=50)
    parser.add_argument("--out", default=os.path.join(HERE, "results", "squat_to_stand.json"))
    parser.add_argument("--automatic-derivatives", action="store_true",
                        help="solve with CasADi's derivatives of the whole NLP "
                             "(derivatives='automatic') instead of the fastest settings")
    parser.add_argument("--threads", type=int, default=FASTEST["threads"],
                        help="threads of the per-point derivatives (default 2)")
    parser.add_argument("--compile", action="store_true",
                        help="evaluate the per-point derivatives as compiled C (compiled once, "
                             "in a first run that is timed too, then cached)")
    parser.add_argument("--cold", action="store_true",
                        help="with --compile: compile in every run (an empty cache each "
                             "time); default: one first run compiles (recorded apart) and the "
                             "repeats load its library")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    load_start = os.getloadavg()
    model_path = os.path.abspath(args.model)
    if not os.path.isfile(model_path):
        parser.error(f"model file not found: {model_path}")
    for name in ("repeat", "moco_repeat", "intervals"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be a positive integer")
    options = solver_options(args)
    if args.child:
        with open(args.child, "w") as fh:
            json.dump(solve_once(model_path, args.intervals, options), fh)
        return
    flags = [*(["--automatic-derivatives"] if args.automatic_derivatives else []),
             "--threads", str(args.threads), *(["--compile"] if args.compile else [])]
    compiled = options.get("compiled", False)
    cache = tempfile.TemporaryDirectory(prefix="symmuscle-cache-")
    cold_run = None
    if compiled and not args.cold:           # warms the cache: what a first run costs
        cold_run = run_ours(model_path, args.intervals, flags, cache.name)
        cold_run.pop("solution")
        print(f"symmuscle first run (compiles): {cold_run['build_and_solve_s']:.1f} s, "
              f"build {cold_run['build_s']:.1f} s", flush=True)
    ours, moco = [], []
    for k in range(args.repeat):
        cache_dir = tempfile.mkdtemp(dir=cache.name) if args.cold else cache.name
        ours.append(run_ours(model_path, args.intervals, flags, cache_dir if compiled else None))
        print(f"symmuscle run {k + 1}/{args.repeat}: {ours[-1]['build_and_solve_s']:.1f} s, "
              f"{ours[-1]['iterations']} iterations, objective {ours[-1]['objective']:.7f}",
              flush=True)
        if args.moco_python and k < args.moco_repeat:
            moco.append(run_moco(args.moco_python, model_path, args.intervals))
            print(f"Moco run {k + 1}/{args.moco_repeat}: {moco[-1]['solve_wall_s']:.1f} s, "
                  f"{moco[-1]['iterations']} iterations, objective "
                  f"{moco[-1]['objective']:.7f}", flush=True)
    recorded = not moco
    if recorded:
        with open(args.moco_result) as fh:
            moco = [json.load(fh)]
    cache.cleanup()
    result = {"model": os.path.basename(model_path), "intervals": args.intervals,
              "solve_options": options, "compiled_cache": ("cold: compiled in every run"
                                                           if args.cold else "warm")
              if compiled else None,
              "repeats": args.repeat, "machine": machine(load_start),
              "symmuscle": summary(ours, ("build_and_solve_s", "build_s", "solve_s",
                                          "process_wall_s", "peak_rss_mb")),
              "moco": summary(moco, ("solve_wall_s", "setup_wall_s", "process_wall_s",
                                     "peak_rss_mb")),
              "moco_from_recorded_result": recorded, "symmuscle_first_compiling_run": cold_run}
    result["moco"]["objective_terms"] = moco[0].get("objective_terms")
    result["symmuscle"]["objective_terms"] = ours[0]["objective_terms"]
    result["speedup_moco_solve_over_symmuscle_build_and_solve"] = \
        result["moco"]["median_solve_wall_s"] / result["symmuscle"]["median_build_and_solve_s"]
    result.update(comparison(ours[0], moco[0], model_path, args.intervals))
    for side in ("symmuscle", "moco"):
        for run in result[side]["runs"][1:]:
            run.pop("solution", None)          # one trajectory per side is enough
    write_json(args.out, result)
    s, m = result["symmuscle"], result["moco"]
    print(f"symmuscle: {s['median_build_and_solve_s']:.1f} s (median of {len(ours)}), "
          f"{s['iterations']} iterations, objective {s['objective']:.7f}, t_f "
          f"{s['final_time']:.7f} s, peak {s['median_peak_rss_mb']:.0f} MB")
    print(f"Moco:      {m['median_solve_wall_s']:.1f} s (median of {len(moco)}"
          f"{', recorded' if recorded else ''}), {m['iterations']} iterations, objective "
          f"{m['objective']:.7f}, t_f {m['final_time']:.7f} s"
          + (f", peak {m['median_peak_rss_mb']:.0f} MB" if m.get("median_peak_rss_mb")
             and not recorded else ""))
    print(f"speed-up {result['speedup_moco_solve_over_symmuscle_build_and_solve']:.1f}x; "
          f"objective {result['objective_relative_difference']:+.2e}, final time "
          f"{result['final_time_relative_difference']:+.2e} (relative)")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    main()
