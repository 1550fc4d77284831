"""Evaluations per second of the curve and material functions over 1e6 points.

Compares, in the same run:

* symmuscle's ``casadi.Function`` of each curve (``Law.function()``) and of the
  rigid-tendon muscle materials (``material.function()``: force and both
  derivatives), mapped over N points with ``Function.map``, in CasADi's
  virtual machine and, where a C compiler is available, JIT-compiled;
* a plain NumPy implementation of the same curves written here for comparison
  (vectorised: ``searchsorted`` for the splines, ``np.where`` for branches).

Usage: ``python benchmarks/bench_curves.py [--points 1000000] [--repeat 5]``.
Prints a table of medians and writes ``benchmarks/results/curves.json``.
"""

from __future__ import annotations

import argparse
import os
import platform

import casadi as ca
import numpy as np

import symmuscle as sm
from common import JIT_OPTIONS, jit_available, median_seconds, write_json
from symmuscle.curves import millard2012, thelen2003


# --- plain NumPy comparison implementations -----------------------------------

def numpy_spline(knots):
    """A vectorised cubic Hermite spline with linear extrapolation."""
    x = np.array([k[0] for k in knots])
    y = np.array([k[1] for k in knots])
    dy = np.array([k[2] for k in knots])
    h = np.diff(x)
    a2 = np.append((-3 * y[:-1] / h - 2 * dy[:-1] + 3 * y[1:] / h - dy[1:]) / h, 0.0)
    a3 = np.append((2 * y[:-1] / h + dy[:-1] - 2 * y[1:] / h + dy[1:]) / h ** 2, 0.0)

    def evaluate(v):
        k = np.clip(np.searchsorted(x, v, side="right") - 1, 0, len(x) - 1)
        s = v - x[k]
        cubic = ((a3[k] * s + a2[k]) * s + dy[k]) * s + y[k]
        return np.where(s < 0, y[k] + dy[k] * s, cubic)

    return evaluate


NUMPY_MILLARD = {
    "active_force_length": numpy_spline(millard2012.ACTIVE_FORCE_LENGTH_KNOTS),
    "passive_force_length": numpy_spline(millard2012.PASSIVE_FORCE_LENGTH_KNOTS),
    "force_velocity": lambda v, fv=numpy_spline(millard2012.FORCE_VELOCITY_KNOTS):
        np.where(v < -1, 0.0, fv(v)),
    "tendon_force_length": numpy_spline(millard2012.TENDON_FORCE_LENGTH_KNOTS),
}


def numpy_thelen_force_velocity(vn, a, af=0.25, flen=1.4, threshold=0.99):
    alpha = 0.25 + 0.75 * a
    beta = alpha * (flen - 1) / (1 + 1 / af)
    fvt = flen * threshold
    v_high = beta * (fvt - 1) / (flen - fvt)
    with np.errstate(divide="ignore", invalid="ignore"):
        raw = np.where(vn < 0, (alpha + vn) / (alpha - vn / af), (beta + vn * flen) / (beta + vn))
    slope = beta * (flen - 1) / (beta + v_high) ** 2
    out = np.where(vn > v_high, fvt + slope * (vn - v_high), raw)
    return np.where(vn < -alpha, 0.0, out)


def numpy_thelen_tendon(ltn, e0=0.04):
    e_toe = thelen2003.tendon_toe_strain(e0)
    k_lin = thelen2003.tendon_linear_stiffness(e0)
    x = ltn - 1
    toe = 0.33 / (np.exp(3) - 1) * (np.exp(3 * x / e_toe) - 1)
    return np.where(x > e_toe, k_lin * (x - e_toe) + 0.33, np.where(x > 0, toe, 0.0))


NUMPY_THELEN = {
    "active_force_length": lambda ln: np.exp(-(ln - 1) ** 2 / 0.45),
    "passive_force_length": lambda ln: np.where(ln >= 1, (np.exp(5 * (ln - 1) / 0.6) - 1) /
                                                (np.exp(5) - 1), 0.0),
    "force_velocity": lambda vn: numpy_thelen_force_velocity(vn, 1.0),
    "tendon_force_length": numpy_thelen_tendon,
}

DOMAINS = {"active_force_length": (0.3, 2.0), "passive_force_length": (0.9, 1.9),
           "force_velocity": (-1.2, 1.2), "tendon_force_length": (0.98, 1.06)}


def mapped(function, n, jit):
    """``function`` mapped over n points; JIT-compiled to C when ``jit``."""
    if not jit:
        return function.map(n, "serial")
    inputs = function.map(n).mx_in()
    return ca.Function(function.name() + "_jit", inputs, function.map(n).call(inputs), JIT_OPTIONS)


def bench_curves(n, repeat, use_jit):
    rows = []
    x01 = np.random.default_rng(0).random(n)
    thelen_casadi = {
        "active_force_length": thelen2003.active_force_length,
        "passive_force_length": thelen2003.passive_force_length,
        "force_velocity": thelen2003.force_velocity,
        "tendon_force_length": thelen2003.tendon_force_length,
    }
    millard_casadi = {
        "active_force_length": millard2012.active_force_length,
        "passive_force_length": millard2012.passive_force_length,
        "force_velocity": millard2012.force_velocity,
        "tendon_force_length": millard2012.tendon_force_length,
    }
    for family, casadi_laws, numpy_laws in (("Millard2012", millard_casadi, NUMPY_MILLARD),
                                            ("Thelen2003", thelen_casadi, NUMPY_THELEN)):
        for name, law in casadi_laws.items():
            lo, hi = DOMAINS[name]
            x = lo + (hi - lo) * x01
            row = {"curve": f"{family}.{name}", "points": n}
            f = law.function()
            inputs = [x.reshape(1, -1)]
            defaults = {"k_shape_active": 0.45, "k_shape_passive": 5.0, "fmax_muscle_strain": 0.6,
                        "fmax_tendon_strain": 0.04, "activation": 1.0, "af": 0.25, "flen": 1.4,
                        "fv_linear_extrap_threshold": 0.99}
            inputs += [defaults[nm] for nm in f.name_in()[1:]]
            vm = mapped(f, n, False)
            reference = np.asarray(vm(*inputs)).ravel()
            row["casadi_vm_s"] = median_seconds(lambda: vm(*inputs), repeat)
            if use_jit:
                jf = mapped(f, n, True)
                assert np.allclose(np.asarray(jf(*inputs)).ravel(), reference, rtol=1e-12)
                row["casadi_jit_s"] = median_seconds(lambda: jf(*inputs), repeat)
            numpy_law = numpy_laws[name]
            assert np.allclose(numpy_law(x), reference, rtol=1e-10, atol=1e-12), name
            row["numpy_s"] = median_seconds(lambda: numpy_law(x), repeat)
            rows.append(row)
    return rows


def bench_materials(n, repeat, use_jit):
    rows = []
    rng = np.random.default_rng(1)
    for cls in (sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle):
        m = cls(10, 0.5, 0.2, 0.3)
        m.rigid_tendon = True
        l = 0.45 + 0.5 * rng.random(n)
        ldot = -2 + 4 * rng.random(n)
        inputs = [l.reshape(1, -1), ldot.reshape(1, -1), 0.0, 1.0]
        row = {"curve": f"{cls.__name__} (rigid) F, dF/dl, dF/dldot", "points": n}
        vm = mapped(m.function(), n, False)
        row["casadi_vm_s"] = median_seconds(lambda: vm(*inputs), repeat)
        if use_jit:
            jf = mapped(m.function(), n, True)
            row["casadi_jit_s"] = median_seconds(lambda: jf(*inputs), repeat)
        rows.append(row)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-jit", action="store_true")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "curves.json"))
    args = parser.parse_args()
    use_jit = not args.no_jit and jit_available()
    print(f"{args.points} points, median of {args.repeat} runs, JIT: {use_jit}")
    rows = bench_curves(args.points, args.repeat, use_jit) + \
        bench_materials(args.points, args.repeat, use_jit)
    header = f"{'function':58s} {'CasADi VM':>12s} {'CasADi JIT':>12s} {'NumPy':>12s}  (M evals/s)"
    print(header)
    for row in rows:
        rate = lambda key: f"{row['points'] / row[key] / 1e6:12.1f}" if key in row else " " * 12
        print(f"{row['curve']:58s} {rate('casadi_vm_s')} {rate('casadi_jit_s')} {rate('numpy_s')}")
    write_json(args.out, {"machine": platform.platform(), "processor": platform.processor(),
                          "casadi": ca.__version__, "numpy": np.__version__,
                          "repeat": args.repeat, "rows": rows})


if __name__ == "__main__":
    main()
