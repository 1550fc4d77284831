"""Evaluation speed of OpenSim's Millard2012 Bezier curves against ArtiSynth's
cubic Hermite curves, measured in the same run.

For each of the four curves: the value, and the value with its slope (by AD),
as ``casadi.Function`` mapped over N points in CasADi's virtual machine and,
where a C compiler is available, JIT-compiled.  The Bezier curves solve for
their parameter with a fixed number of Newton steps chosen per curve
(``curve.iterations``).  Also the
compliant-tendon static solve of Millard2012AxialMuscle with either curve set
(the whole equilibrium, per call).

Usage: ``python benchmarks/bench_opensim_curves.py [--points 200000] [--repeat 5]``.
Prints medians and the Bezier/Hermite time ratios and writes
``benchmarks/results/opensim_curves.json``.
"""

from __future__ import annotations

import argparse
import os
import platform

import casadi as ca
import numpy as np

import symmuscle as sm
from bench_curves import DOMAINS, mapped
from common import jit_available, median_seconds, write_json
from symmuscle.curves import millard2012
from symmuscle.curves import opensim_millard2012 as bezier

HERMITE = {"active_force_length": millard2012.active_force_length,
           "passive_force_length": millard2012.passive_force_length,
           "force_velocity": millard2012.force_velocity,
           "tendon_force_length": millard2012.tendon_force_length}
BEZIER = {"active_force_length": bezier.active_force_length_curve(minimum_value=0.0),
          "passive_force_length": bezier.fiber_force_length_curve(),
          "force_velocity": bezier.force_velocity_curve(),
          "tendon_force_length": bezier.tendon_force_length_curve()}


def with_slope(curve, name):
    """(x) -> (y, dy/dx by AD) as a casadi.Function."""
    x = ca.SX.sym("x")
    y = curve(x)
    return ca.Function(name, [x], [y, ca.jacobian(y, x)])


def value_only(curve, name):
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [curve(x)])


def bench_curves(n, repeat, use_jit):
    rows = []
    x01 = np.random.default_rng(0).random(n)
    for name in HERMITE:
        lo, hi = DOMAINS[name]
        x = (lo + (hi - lo) * x01).reshape(1, -1)
        for kind, build in (("value", value_only), ("value+slope", with_slope)):
            row = {"curve": name, "kind": kind, "points": n}
            for family, curve in (("hermite", HERMITE[name]), ("bezier", BEZIER[name])):
                f = build(curve, f"{family}_{name}")
                vm = mapped(f, n, False)
                row[f"{family}_vm_s"] = median_seconds(lambda: vm(x), repeat)
                if use_jit:
                    jf = mapped(f, n, True)
                    row[f"{family}_jit_s"] = median_seconds(lambda: jf(x), repeat)
            rows.append(row)
    return rows


def bench_static_solve(calls, repeat):
    """Seconds per compute_lm_with_constant_vm call (numeric Brent solve)."""
    rows = []
    lengths = 0.2 + 0.1 * np.linspace(0.8, 1.3, calls)
    for curves in ("artisynth", "opensim"):
        m = sm.Millard2012AxialMuscle(1000, 0.1, 0.2, 0.2, curves=curves)
        m.compute_lm_with_constant_vm(0.3, 0.0, 0.5)       # compile outside the timing

        def run():
            for l in lengths:
                m.compute_lm_with_constant_vm(l, 0.0, 0.5)
        rows.append({"curves": curves, "calls": calls,
                     "seconds_per_call": median_seconds(run, repeat, calls)})
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--solves", type=int, default=200)
    parser.add_argument("--no-jit", action="store_true")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "opensim_curves.json"))
    args = parser.parse_args()
    use_jit = not args.no_jit and jit_available()
    print(f"{args.points} points, median of {args.repeat} runs, JIT: {use_jit}")
    rows = bench_curves(args.points, args.repeat, use_jit)
    print(f"{'curve':22s} {'kind':12s} {'Hermite VM':>11s} {'Bezier VM':>10s} {'ratio':>6s}"
          f" {'Hermite JIT':>12s} {'Bezier JIT':>11s} {'ratio':>6s}  (M evals/s)")
    for row in rows:
        rate = lambda key: row["points"] / row[key] / 1e6 if key in row else float("nan")  # noqa
        ratio = lambda a, b: row[a] / row[b] if a in row and b in row else float("nan")  # noqa
        print(f"{row['curve']:22s} {row['kind']:12s} {rate('hermite_vm_s'):11.1f} "
              f"{rate('bezier_vm_s'):10.1f} {ratio('bezier_vm_s', 'hermite_vm_s'):6.1f} "
              f"{rate('hermite_jit_s'):12.1f} {rate('bezier_jit_s'):11.1f} "
              f"{ratio('bezier_jit_s', 'hermite_jit_s'):6.1f}")
    solves = bench_static_solve(args.solves, args.repeat)
    for row in solves:
        print(f"static solve, {row['curves']:9s} curves: {row['seconds_per_call'] * 1e6:8.1f} us")
    write_json(args.out, {"machine": platform.platform(), "processor": platform.processor(),
                          "casadi": ca.__version__, "numpy": np.__version__,
                          "repeat": args.repeat,
                          "newton_iterations": {n: c.iterations for n, c in BEZIER.items()},
                          "curves": rows, "static_solve": solves})


if __name__ == "__main__":
    main()
