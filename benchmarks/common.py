"""Helpers shared by the benchmark scripts (run as ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import json
import os
import statistics
import time

import casadi as ca

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")

#: Options for CasADi functions JIT-compiled to C with the system compiler.
JIT_OPTIONS = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}}


def jit_available() -> bool:
    """True when CasADi can JIT-compile with the system's C compiler."""
    try:
        x = ca.SX.sym("x")
        ca.Function("probe", [x], [2 * x], JIT_OPTIONS)(1.0)
        return True
    except Exception:
        return False


def median_seconds(run, repeat, calls=1) -> float:
    """Median over ``repeat`` runs of the wall time of ``run()`` divided by ``calls``."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)


def machine(load_average_start) -> dict:
    """The machine a benchmark ran on: cores and the load averages (1, 5,
    15 minutes) at its start (``load_average_start``, from
    ``os.getloadavg()``) and now."""
    return {"cores": os.cpu_count(), "load_average_start": list(load_average_start),
            "load_average_end": list(os.getloadavg())}


def write_json(path, data):
    """Write ``data`` as indented JSON, creating the directory; print the path."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as fh:
        json.dump(data, fh, indent=1)
    print(f"wrote {path}")
