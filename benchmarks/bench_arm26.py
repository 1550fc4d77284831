"""Benchmark of a whole OpenSim arm (arm26: two cylinder and two ellipsoid wraps,
TRIlong over a cylinder, an ellipsoid and another cylinder): the time to
import it and build its DAE, and the medians of its residual evaluation and
of its Jacobian d F / d (xdot, x) at the model's initial state.

    python benchmarks/bench_arm26.py [MODEL.osim] [--repeat R]
        [--source DIR --label NAME ...] [--json OUT.json]

Each ``--source`` is a symmuscle source tree measured in a subprocess of its
own (e.g. an exported older commit, to compare the ellipsoid solves); the
default is this checkout.  Results: benchmarks/results/arm26.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODEL = "/work/scratch/models/arm26.osim"


def measure(model_path, repeat, budget=60.0):
    """{stage: seconds} of this process's symmuscle (medians of the evaluations,
    at most ``repeat`` of them and no more than ``budget`` seconds each)."""
    import statistics
    import warnings

    import casadi as ca
    import numpy as np

    from symmuscle.opensim_io import OsimImportWarning, read_osim_model

    def timed(run):
        start = time.perf_counter()
        value = run()
        return value, time.perf_counter() - start

    def median(run):
        times, total = [], 0.0
        while len(times) < repeat and total < budget:
            times.append(timed(run)[1])
            total += times[-1]
        return statistics.median(times), len(times)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model, read = timed(lambda: read_osim_model(model_path))
    model.name = "arm26"
    dae, build = timed(model.dae)
    arguments = [dae.xdot, dae.x, dae.z, dae.u, dae.p, dae.t]
    values = [np.zeros(dae.nx), dae.x0, np.zeros(dae.nz), dae.read_inputs(),
              dae.read_parameters(), 0.0]
    residual = dae.residual_function()
    jacobian, jacobian_build = timed(lambda: ca.Function(
        "jacobian", arguments, [ca.jacobian(dae.residual, ca.vertcat(dae.xdot, dae.x))]))
    _, first = timed(lambda: jacobian(*values))
    residual_time, residual_runs = median(lambda: residual(*values))
    jacobian_time, jacobian_runs = median(lambda: jacobian(*values))
    finite = bool(np.all(np.isfinite(np.array(jacobian(*values)))))
    return {"read_s": read, "dae_build_s": build, "jacobian_build_s": jacobian_build,
            "jacobian_first_call_s": first, "residual_s": residual_time,
            "residual_runs": residual_runs, "jacobian_s": jacobian_time,
            "jacobian_runs": jacobian_runs, "jacobian_finite": finite,
            "residual_nodes": residual.n_nodes(), "states": int(dae.x0.size)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", nargs="?", default=MODEL, help=f"the .osim file ({MODEL})")
    parser.add_argument("--repeat", type=int, default=5, help="evaluations per median (5)")
    parser.add_argument("--source", action="append", help="symmuscle source trees")
    parser.add_argument("--label", action="append", help="a name per --source")
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "arm26.json"))
    parser.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.model, args.repeat)))
        return
    sources = args.source or [str(ROOT)]
    labels = args.label or [Path(s).name for s in sources]
    if len(labels) != len(sources):
        parser.error("give one --label per --source")
    results = {}
    for label, source in zip(labels, sources):
        run = subprocess.run([sys.executable, __file__, args.model, "--repeat",
                              str(args.repeat), "--measure"], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(Path(source).resolve())})
        if run.returncode:
            raise SystemExit(f"measuring {source} failed:\n{run.stderr[-3000:]}")
        results[label] = json.loads(run.stdout.strip().splitlines()[-1])
        print(label, json.dumps(results[label]), flush=True)
    output = {"benchmark": "arm26 DAE build, residual and Jacobian times",
              "model": os.path.basename(args.model), "platform": platform.platform(),
              "note": "2 cores shared with other jobs (loaded machine); medians",
              "results": results}
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from common import write_json
    write_json(args.json, output)


if __name__ == "__main__":
    main()
