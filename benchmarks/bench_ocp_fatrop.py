"""fatrop against Ipopt on ocp's problems: the star of many muscles and the
hanging muscle.

``solve(solver='fatrop')`` hands CasADi's fatrop ocp's Hermite-Simpson NLP
in stage form (:mod:`ocp.stagewise`); Ipopt solves the NLP as ocp builds it
(pointwise derivatives, MUMPS).  For each muscle count of the star
(``bench_ocp_many_muscles.fresh_problem``: 50 intervals, Ipopt's
tolerance 1e-6, fatrop's ``--fatrop-tolerance``, 1e-8 by default, since at
1e-6 it stops at a barrier parameter of 1e-7, up to 9 % above the optimum
of the star's objective of a few 1e-6; the model's excitation guesses) both
solvers run from the same guesses in the same session, alternating, each
run in a child process stopped after ``--limit`` seconds (fatrop was seen
to spin without iterating).  Each run records iterations, build and solve
time, time per iteration and its split: for fatrop its own timers (search
direction, i.e. the Riccati linear algebra, against function evaluations);
for Ipopt the time in CasADi's function evaluations (``t_wall_nlp_*``)
against the rest of the solve (MUMPS, Ipopt's own work and the assembly of
the pointwise derivatives).  ``--hanging`` runs the hanging muscle instead
(free final time).

Usage: ``python benchmarks/bench_ocp_fatrop.py [--muscles 2 4 8]
[--muscle degroote|millard] [--scaling nominal+constraints]
[--guesses 0.15 0.2 0.25] [--limit 150] [--hanging --intervals 25 100]``.  Rows are merged
into ``benchmarks/results/ocp_fatrop.json`` (keyed by problem, size, muscle
and scaling), so that large counts can be run one at a time.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import queue
import statistics
import time

import bench_ocp_scaling
from bench_ocp_many_muscles import INTERVALS, TOLERANCE, fresh_problem
from common import write_json
from ocp.reference_problems import hanging_muscle_problem
from ocp.settings import SCALINGS

SOLVERS = ("ipopt", "fatrop")


def split(stats):
    """(linear algebra seconds, function evaluation seconds) of a solve."""
    if "fatrop" in stats:
        timers = stats["fatrop"]
        evaluations = sum(value for key, value in timers.items()
                          if key.startswith("eval_") and key.endswith("_time"))
        return timers["compute_sd_time"], evaluations
    evaluations = sum(value for key, value in stats.items() if key.startswith("t_wall_nlp_"))
    return None, evaluations


def timed(make, solver, scaling, tolerance, limit):
    """Build and solve ``make()`` with ``solver`` in a child process; the
    run's numbers, or a failure if it gives none within ``limit`` seconds
    (fatrop was seen to stop printing iterations and spin: the 8-muscle De
    Groote star from guess 0.15 at tolerance 1e-8 after 39 iterations)."""
    context = multiprocessing.get_context("fork")
    results = context.Queue()
    child = context.Process(target=_solve, args=(results, make, solver, scaling, tolerance))
    child.start()
    try:
        run = results.get(timeout=limit)
    except queue.Empty:
        run = {"iterations": None, "success": False, "status": f"no result within {limit} s",
               "objective": float("nan"), "total_s": limit}
        child.terminate()
    child.join()
    return run


def _solve(results, make, solver, scaling, tolerance):
    start = time.perf_counter()
    problem = make()
    solution = problem.solve(quiet=True, tolerance=tolerance, solver=solver, scaling=scaling,
                             raise_on_failure=False)
    total = time.perf_counter() - start
    stats = solution.stats
    solve = total - stats["build_time"]
    linear_algebra, evaluations = split(stats)
    if linear_algebra is None:          # Ipopt: all of the solve but the evaluations
        linear_algebra = solve - evaluations
    iterations = max(solution.iterations, 1)
    results.put({"iterations": solution.iterations, "success": solution.success,
                 "status": str(stats["return_status"]), "objective": solution.objective,
                 "t_final": solution.t_final, "build_s": stats["build_time"], "solve_s": solve,
                 "total_s": total, "per_iteration_s": solve / iterations,
                 "linear_algebra_per_iteration_s": linear_algebra / iterations,
                 "evaluations_per_iteration_s": evaluations / iterations})


def summary(runs):
    """Medians over the runs of one solver that gave a result."""
    keys = ("iterations", "total_s", "build_s", "solve_s", "per_iteration_s",
            "linear_algebra_per_iteration_s", "evaluations_per_iteration_s")
    done = [run for run in runs if run["iterations"] is not None]
    row = {f"median_{key}": statistics.median(run[key] for run in done) if done else None
           for key in keys}
    row["failures"] = sum(not run["success"] for run in runs)
    return row


def ratio(runs, solver, other, key):
    """The median of ``solver``'s ``key`` over ``other``'s, over runs where both finished."""
    values = [run[solver][key] / run[other][key] for run in runs
              if run[solver]["iterations"] is not None and run[other]["iterations"] is not None]
    return statistics.median(values) if values else None


def describe(solver, run):
    """One solver's run in a line."""
    if run["iterations"] is None:
        return f"{solver} FAILED: {run['status']}"
    return (f"{solver} {run['iterations']} it, {run['total_s']:.2f} s ({run['build_s']:.2f} "
            f"build), {1e3 * run['per_iteration_s']:.1f} ms/it "
            f"({1e3 * run['linear_algebra_per_iteration_s']:.1f} linear algebra, "
            f"{1e3 * run['evaluations_per_iteration_s']:.1f} evaluations), objective "
            f"{run['objective']:.8g}{'' if run['success'] else ' FAILED ' + run['status']}")


def measure(label, make_runs, scaling, tolerances, limit):
    """Both solvers on each ``make`` of ``make_runs``, alternating, at their
    ``tolerances``, each run given ``limit`` seconds; the row."""
    runs = []
    for tag, make in make_runs:
        run = {"guess": tag}
        for solver in SOLVERS:
            run[solver] = timed(make, solver, scaling, tolerances[solver], limit)
        run["objective_fatrop_over_ipopt"] = run["fatrop"]["objective"] / run["ipopt"]["objective"]
        runs.append(run)
        print(f"{label} ({tag}): " + "; ".join(describe(solver, run[solver]) for solver in SOLVERS)
              + f"; objectives fatrop / ipopt {run['objective_fatrop_over_ipopt']:.6f}", flush=True)
    row = {solver: summary([run[solver] for run in runs]) for solver in SOLVERS}
    row["fatrop_over_ipopt_total"] = ratio(runs, "fatrop", "ipopt", "total_s")
    row["fatrop_over_ipopt_per_iteration"] = ratio(runs, "fatrop", "ipopt", "per_iteration_s")
    row.update(load_average=os.getloadavg(), runs=runs)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--muscles", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--muscle", choices=bench_ocp_scaling.MUSCLES, default="degroote")
    parser.add_argument("--scaling", choices=SCALINGS, default="nominal+constraints")
    parser.add_argument("--guesses", type=float, nargs="+", default=[0.15, 0.2, 0.25])
    parser.add_argument("--hanging", action="store_true",
                        help="the hanging muscle (free final time) instead of the star")
    parser.add_argument("--intervals", type=int, nargs="+", default=[25, 100],
                        help="meshes of the hanging muscle")
    parser.add_argument("--fatrop-tolerance", type=float, default=1e-8,
                        help="fatrop's tolerance (Ipopt's is 1e-6): at 1e-6 fatrop stops at mu "
                             "1e-7, up to 9 %% above the star's optimum")
    parser.add_argument("--limit", type=float, default=150.0,
                        help="seconds a run may take (build + solve) before it is stopped")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "ocp_fatrop.json"))
    args = parser.parse_args()
    tolerances = {"ipopt": TOLERANCE, "fatrop": args.fatrop_tolerance}
    rows = {}
    if os.path.exists(args.out):
        with open(args.out) as fh:
            rows = {tuple(r["key"]): r for r in json.load(fh)["rows"]}
    if args.hanging:
        for n in args.intervals:
            key = ("hanging_muscle", n, "degroote", args.scaling)
            make = lambda n=n: hanging_muscle_problem(n)  # noqa: E731
            rows[key] = {"key": key, "problem": "hanging_muscle", "intervals": n,
                         "scaling": args.scaling,
                         **measure(f"hanging muscle, {n} intervals", [("default", make)],
                                   args.scaling, tolerances, args.limit)}
    else:
        for muscles in args.muscles:
            key = ("star", muscles, args.muscle, args.scaling)
            makes = [(guess, lambda guess=guess: fresh_problem(muscles, guess, "model",
                                                               args.muscle))
                     for guess in args.guesses]
            rows[key] = {"key": key, "problem": "star", "muscles": muscles,
                         "intervals": INTERVALS, "muscle": args.muscle, "scaling": args.scaling,
                         **measure(f"{muscles} {args.muscle} muscles", makes, args.scaling,
                                    tolerances, args.limit)}
    write_json(args.out, {"tolerances": tolerances,
                          "rows": [rows[key] for key in sorted(rows)]})


if __name__ == "__main__":
    main()
