"""Cost of what a material rebuilds from its properties, cached or not, in the
same run: OpenSim's Millard curves (``curves_in_use``, consulted by every
numeric curve lookup) and the minimum muscle length of OpenSim's rules
(consulted by every compliant-tendon solve and its polish).

"rebuilt" clears the material's per-property-set cache before each call (what
every call did before the cache); "cached" keeps it.  Also the number of
residual evaluations per compliant-tendon solve (deterministic; the polish
reuses the residual the bracketing solve ended with).

Usage: ``python benchmarks/bench_material_constants.py [--calls 300] [--repeat 7]``.
Prints medians per call and the rebuilt/cached ratios and writes
``benchmarks/results/material_constants.json``.
"""

from __future__ import annotations

import argparse
import os
import platform

import symmuscle as sm
from common import RESULTS, median_seconds, write_json


def cases(m):
    return {
        "active_force_length(0.9)": lambda i: m.active_force_length(0.9),
        "curves_in_use()": lambda i: m.curves_in_use(),
        "compute_lm_with_constant_vm": lambda i: m.compute_lm_with_constant_vm(
            0.28 + 1e-4 * (i % 100), 0.0, 0.5),
    }


def residual_evaluations(m, solves=100) -> float:
    """Residual evaluations per ``compute_lm_with_constant_vm`` call."""
    count = [0]
    original = m._residual_of_lm

    def counted(*args):
        g = original(*args)

        def evaluate(lm):
            count[0] += 1
            return g(lm)
        return evaluate

    m._residual_of_lm = counted
    try:
        for i in range(solves):
            m.compute_lm_with_constant_vm(0.28 + 1e-4 * i, 0.0, 0.5)
    finally:
        del m._residual_of_lm
    return count[0] / solves


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    m = sm.Millard2012AxialMuscle(1000.0, 0.1, 0.2, 0.2, curves="opensim")
    rows = {}
    for name, call in cases(m).items():
        call(0)

        def cached():
            for i in range(args.calls):
                call(i)

        def rebuilt():
            for i in range(args.calls):
                m._constants = {}
                call(i)

        times = {"cached": median_seconds(cached, args.repeat, args.calls),
                 "rebuilt": median_seconds(rebuilt, args.repeat, args.calls)}
        times["ratio_rebuilt_over_cached"] = times["rebuilt"] / times["cached"]
        rows[name] = times
        print(f"{name:32s} rebuilt {1e6 * times['rebuilt']:8.1f} us  cached "
              f"{1e6 * times['cached']:8.1f} us  ratio {times['ratio_rebuilt_over_cached']:.2f}")
    evaluations = residual_evaluations(m)
    print(f"residual evaluations per solve: {evaluations:.2f}")
    write_json(os.path.join(RESULTS, "material_constants.json"),
               {"calls": args.calls, "residual_evaluations_per_solve": evaluations, "repeat": args.repeat, "machine": platform.machine(),
                "python": platform.python_version(), "note": "shared, loaded machine",
                "seconds_per_call": rows})


if __name__ == "__main__":
    main()
