"""What sharing the model's repeated subexpressions (``casadi.cse`` in
:mod:`symmuscle.model.residual`) saves and costs.

    python benchmarks/bench_cse.py [--repeat N] [--squat MODEL.osim]

Per model, built twice in the same run (``plain``: the builder's
``share_subexpressions`` replaced by the identity, as before the change;
``cse``: as built now): the residual's SX instructions and nodes; the median
time of one residual evaluation and of one evaluation of its Jacobian with
respect to ``w = (xdot, x, u)`` and of the Hessian of ``lambda' F`` in ``w``
(batches through ``Function.map``, so Python's
call overhead does not count); the time of ``model.dae()`` and of the
``cse`` call inside it; and the largest relative difference
(``|a - b| / max(|a|, 1)``) between the two builds' residuals, derivatives
and outputs at random points near the initial state (0: bitwise equal).  Models: a 16-link hinge chain
(``bench_multibody.chain``), the star of ``bench_ocp_scaling`` with 4
Millard2012 muscles, the arm (symmuscle/data/arm.json) and, with
``--squat``, the squat-to-stand model (``ocp/squat_to_stand.py``).  Then
the arm demo's simulation with each build (:func:`arm_demo_simulation`).

Results go to benchmarks/results/cse.json.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np

from bench_multibody import chain
from bench_ocp_scaling import star_model
from common import median_seconds, write_json
from symmuscle.demos import build_arm
from symmuscle.model import build_model
from symmuscle.model.residual import _Builder
from symmuscle.simulation import Simulator

SHARED = _Builder.share_subexpressions


def timed_cse(record):
    """A ``share_subexpressions`` that appends its duration to ``record``."""
    def share(builder, residual):
        start = time.perf_counter()
        shared = SHARED(builder, residual)
        record.append(time.perf_counter() - start)
        return shared
    return share


def build(make_model, shared, repeat):
    """The model's DAE, the median build time and the median cse time."""
    builds, cse_times = [], []
    for _ in range(repeat):
        model = make_model()
        _Builder.share_subexpressions = (timed_cse(cse_times) if shared
                                         else (lambda builder, residual: residual))
        try:
            start = time.perf_counter()
            dae = model.dae()
            builds.append(time.perf_counter() - start)
        finally:
            _Builder.share_subexpressions = SHARED
    return dae, statistics.median(builds), (statistics.median(cse_times) if shared else 0.0)


def points(dae, count, seed=0):
    """``count`` columns (xdot, x, z, u, p, t) near the initial state."""
    rng = np.random.default_rng(seed)
    nx, nu = dae.states.size, dae.inputs.size
    x = dae.x0[:, None] + 0.01 * rng.standard_normal((nx, count))
    xdot = 0.1 * rng.standard_normal((nx, count))
    u = rng.uniform(0.05, 0.95, (nu, count))
    p = np.tile(dae.read_parameters()[:, None], count)
    return [xdot, x, np.zeros((0, count)), u, p, np.zeros((1, count))]


def derivative_functions(dae):
    """The residual's Jacobian with respect to ``w = (xdot, x, u)`` and the
    Hessian of ``lambda' F`` (what an optimal-control solve evaluates; the
    multipliers ``lambda`` are a seventh input)."""
    F = dae.residual
    wrt = ca.vertcat(dae.xdot, dae.x, dae.u)
    multipliers = ca.SX.sym("lambda", F.numel())
    arguments = dae.arguments
    hessian, _ = ca.hessian(ca.dot(multipliers, F), wrt)
    return (ca.Function("jacobian", arguments, [ca.jacobian(F, wrt)]),
            ca.Function("hessian", arguments + [multipliers], [hessian]))


def largest_difference(a, b):
    """The largest ``|a - b| / max(|a|, 1)``."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0))) if a.size else 0.0


KINDS = ("residual", "jacobian", "hessian")


def prepared(make_model, shared, repeat, batch):
    """Build information and the mapped functions with their arguments."""
    dae, build_s, cse_s = build(make_model, shared, repeat)
    jac, hess = derivative_functions(dae)
    args = points(dae, batch)
    multipliers = np.random.default_rng(1).standard_normal((dae.states.size, batch))
    calls = {"residual": (dae.residual_function().map(batch), args),
             "jacobian": (jac.map(batch), args),
             "hessian": (hess.map(batch), args + [multipliers])}
    residual = dae.residual_function()
    info = {"build_s": build_s, "cse_s": cse_s, "residual_nodes": residual.n_nodes(),
            **{f"{kind}_instructions": f.n_instructions()
               for kind, f in (("residual", residual), ("jacobian", jac),
                               ("hessian", hess))}}
    values = [np.asarray(f(*a)) for f, a in calls.values()]
    outputs = dae.output_function(list(dae.outputs)).map(batch)(*args)
    values += [np.asarray(value) for value in
               (outputs if isinstance(outputs, (list, tuple)) else [outputs])]
    return info, calls, values


def measure(label, make_model, repeat, batch=200):
    """One model's row; the two builds' evaluations alternate round by round,
    so both see the same load, and each speed-up is the median of the
    per-round ratios."""
    variants = {v: prepared(make_model, v == "cse", repeat, batch) for v in ("plain", "cse")}
    row = {v: dict(info) for v, (info, _, _) in variants.items()}
    for kind in KINDS:
        rounds = {v: [] for v in variants}
        for _ in range(repeat):
            for v, (_, calls, _) in variants.items():
                f, a = calls[kind]
                rounds[v].append(median_seconds(lambda: f(*a), 1, batch))
        for v in variants:
            row[v][f"{kind}_us"] = 1e6 * statistics.median(rounds[v])
        row[f"{kind}_speedup"] = statistics.median(
            p / c for p, c in zip(rounds["plain"], rounds["cse"]))
    row["max_relative_difference"] = {
        kind: largest_difference(a, b) for kind, a, b in
        zip(KINDS + ("outputs",), variants["plain"][2], variants["cse"][2])}
    plain, shared = row["plain"], row["cse"]
    parts = [f"{kind} {plain[kind + '_instructions']} -> {shared[kind + '_instructions']} "
             f"instr, {plain[kind + '_us']:.2f} -> {shared[kind + '_us']:.2f} us "
             f"(x{row[kind + '_speedup']:.2f})" for kind in KINDS]
    print(f"{label:8s} " + ";  ".join(parts) + f";  build {plain['build_s']:.3f} -> "
          f"{shared['build_s']:.3f} s (cse {shared['cse_s']:.3f} s);  max relative "
          f"difference {row['max_relative_difference']}")
    return row


def arm_demo_simulation(repeat, t_final=1.5, h=0.005):
    """The arm demo (``python -m symmuscle demo arm``: Python excitation
    controllers, one step per call) simulated by backward Euler with each
    build, alternating: build and step times, and the largest relative
    difference of the states along the run."""
    times = {"plain": [], "cse": []}
    states = {}
    for _ in range(repeat):
        for variant in times:
            model = build_arm()
            _Builder.share_subexpressions = (SHARED if variant == "cse"
                                             else (lambda builder, residual: residual))
            try:
                simulator = Simulator(model, h, "backward_euler")
            finally:
                _Builder.share_subexpressions = SHARED
            result = simulator.run(t_final)
            times[variant].append((result.stats["build_time"], result.stats["step_time"]))
            states[variant] = result.states
    row = {v: {"build_s": statistics.median(b for b, _ in runs),
               "step_s": statistics.median(s for _, s in runs)} for v, runs in times.items()}
    row["max_relative_state_difference"] = largest_difference(states["plain"], states["cse"])
    print(f"arm demo simulation ({t_final} s, h = {h}): build {row['plain']['build_s']:.3f} -> "
          f"{row['cse']['build_s']:.3f} s, steps {row['plain']['step_s']:.3f} -> "
          f"{row['cse']['step_s']:.3f} s, max relative state difference "
          f"{row['max_relative_state_difference']:.1e}")
    return row


def squat(path):
    from ocp.squat_to_stand import squat_to_stand_model

    return lambda: squat_to_stand_model(path)[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--squat", help="squat_to_stand_4dof9musc.osim (optional)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "cse.json"))
    args = parser.parse_args(argv)
    models = {"chain16": lambda: chain(16), "star4": lambda: star_model(4),
              "arm": lambda: build_model("arm")}
    if args.squat:
        models["squat"] = squat(args.squat)
    report = {"python": platform.python_version(), "casadi": ca.__version__,
              "machine": platform.machine(), "repeat": args.repeat,
              "note": "shared machine under load; times are medians, compare ratios",
              "models": {label: measure(label, make, args.repeat)
                         for label, make in models.items()},
              "arm_demo_simulation": arm_demo_simulation(args.repeat)}
    write_json(args.out, report)


if __name__ == "__main__":
    main()
