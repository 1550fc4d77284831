"""Batches of tracking solves: serial against a pool of worker processes.

The excitation-tracking problem of ``ocp/excitation_tracking.py`` (two
antagonist Millard2012 muscles, Hermite-Simpson, ``--intervals`` intervals)
is solved for ``--solves`` data sets (the simulated motion and tendon forces
with 1 % noise, one seed each).  Three ways, in this order, in one run:

* fresh: every solve builds its own problem (serial, in this process; the
  first ``--fresh`` data sets only, to keep the run short);
* kept, serial: one problem is built, each data set is set with
  ``excitation_tracking.set_data`` (no rebuild) and solved;
* kept, ``--workers`` processes: ``ocp.solve_many`` with the same recipe
  on a local process pool (each worker builds once).

Results must be identical in all three (checked); wall times are reported.
BLAS runs single-threaded (``OMP_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS``
default to 1 here): with its own threads in every worker the pool
oversubscribed the cores and gained nothing, while one serial solve did not
get faster with them either.
Usage: ``python benchmarks/bench_ocp_batch.py [--solves 64 --workers 2]``;
writes ``benchmarks/results/ocp_batch.json``.
"""

from __future__ import annotations

import argparse
import os
import time

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")          # before numpy and casadi load BLAS

import numpy as np  # noqa: E402

import ocp  # noqa: E402
from common import write_json  # noqa: E402
from ocp import excitation_tracking as et  # noqa: E402

SETTINGS = {"intervals": 25}
_MEASURED = {}


def measured():
    """The noise-free measurement, simulated once per process."""
    if not _MEASURED:
        times, data, _ = et.measure()
        _MEASURED.update(times=times, data=data)
    return _MEASURED["times"], _MEASURED["data"]


def noisy(seed):
    times, data = measured()
    return times, et.add_noise(data, 0.01, seed)


def kept_problem():
    times, data = measured()
    return et.tracking_problem(times, data, SETTINGS["intervals"])


def set_seed(problem, seed):
    et.set_data(problem, *noisy(seed))


def fresh_solve(seed):
    times, data = noisy(seed)
    return et.tracking_problem(times, data, SETTINGS["intervals"]).solve(quiet=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solves", type=int, default=64)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--intervals", type=int, default=25)
    parser.add_argument("--fresh", type=int, default=8)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "ocp_batch.json"))
    args = parser.parse_args()
    SETTINGS["intervals"] = args.intervals
    seeds = list(range(args.solves))
    measured()                                   # simulate before forking the workers
    start = time.perf_counter()
    fresh = [fresh_solve(seed) for seed in seeds[:args.fresh]]
    fresh_s = time.perf_counter() - start
    start = time.perf_counter()
    serial = ocp.solve_many(kept_problem, seeds, executor="serial", update=set_seed)
    serial_s = time.perf_counter() - start
    start = time.perf_counter()
    pooled = ocp.solve_many(kept_problem, seeds, update=set_seed, max_workers=args.workers)
    pooled_s = time.perf_counter() - start
    failures = [r.index for r in serial + pooled if not r.success]
    identical = all(np.array_equal(a.solution["left.excitation"], b.solution["left.excitation"])
                    and a.solution.objective == b.solution.objective
                    for a, b in zip(serial, pooled))
    same_as_fresh = max(abs(a.solution.objective / b.objective - 1)
                        for a, b in zip(serial, fresh))
    per_fresh = fresh_s / len(fresh)
    result = {"solves": args.solves, "workers": args.workers, "intervals": args.intervals,
              "fresh_solves": len(fresh), "fresh_serial_per_solve_s": per_fresh,
              "kept_serial_s": serial_s, "kept_pool_s": pooled_s,
              "kept_serial_per_solve_s": serial_s / args.solves,
              "kept_pool_per_solve_s": pooled_s / args.solves,
              "pool_speedup_over_kept_serial": serial_s / pooled_s,
              "pool_speedup_over_fresh_serial": per_fresh * args.solves / pooled_s,
              "pool_identical_to_serial": identical, "failures": failures,
              "largest_relative_objective_difference_kept_vs_fresh": same_as_fresh,
              "median_iterations": float(np.median([r.solution.iterations for r in serial])),
              "cpu_count": os.cpu_count(), "load_average": os.getloadavg()}
    print(f"{args.solves} solves, {args.intervals} intervals: fresh serial {per_fresh:.2f} s "
          f"per solve, kept serial {serial_s:.1f} s, kept on {args.workers} processes "
          f"{pooled_s:.1f} s; "
          f"identical: {identical}; failures: {failures}; load {os.getloadavg()[0]:.1f}")
    write_json(args.out, result)


if __name__ == "__main__":
    main()
