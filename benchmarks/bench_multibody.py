"""Benchmark of jointed models: residual cost against chain length, the arm's
simulation step, and the arm's excitation-tracking solve.

    PYTHONPATH=. python benchmarks/bench_multibody.py [--repeat N] [--quick]

1. Chains of n = 1..64 bodies on hinges (axes alternating between z and x of
   the parent, so the chain moves in 3-D).  Per n: the SX node count of the
   residual, the time to build ``model.dae()``, and the median time of one
   residual evaluation (a batch of 1000 calls through ``Function.map``, so the
   Python call overhead does not count).  The competitor, in the same run: the
   explicit form that forms the mass matrix ``M = dF/dudot`` (by AD of the same
   residual) and solves ``M udot = -F(udot=0)`` with CasADi's ``solve`` - what a
   simulator without inverse dynamics does per evaluation.  The log-log slope
   of time against n says how each grows.
2. The arm (symmuscle/data/arm.json): microseconds per simulation step,
   backward Euler and Radau IIA (3 stages), 1 s at h = 0.005 with constant
   excitations (steps batched in CasADi); the equilibrium-muscle demo's step in
   the same run as a yardstick.
3. The arm's excitation tracking (examples/arm_excitation_tracking.py) at 50 and
   100 intervals: wall time and Ipopt iterations.

Medians of ``--repeat`` runs (default 5) go to benchmarks/results/multibody.json.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import platform
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np

from common import median_seconds, write_json
from symmuscle.demos import build_equilibrium_muscle_demo
from symmuscle.model import HingeJoint, MechModel, RigidBody, build_model
from symmuscle.simulation import Simulator

ROOT = Path(__file__).resolve().parents[1]
AXIS_X = np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]])   # z of the joint frame = x


def chain(n) -> MechModel:
    """n links of 0.3 m on hinges, the axes alternating between z and x."""
    model = MechModel(f"chain{n}")
    parent = None
    for i in range(n):
        body = model.add_rigid_body(RigidBody(f"link{i}", 1.0, (0.01, 0.002, 0.01)))
        model.add_joint(HingeJoint(
            f"j{i}", parent, body, location_in_parent=(0, 0, 0) if parent is None
            else (0, -0.15, 0), orientation_in_parent=None if i % 2 == 0 else AXIS_X,
            location_in_child=(0, 0.15, 0), orientation_in_child=None if i % 2 == 0
            else AXIS_X))
        parent = body
    for c in model.coordinates():
        c.set_default_value(0.3)
        c.set_default_speed(0.5)
    return model


def explicit_form(dae):
    """``udot = -M^-1 F(xdot with udot = 0)`` of a residual linear in udot."""
    xdot, x, z, u, p, t = dae.arguments
    F = dae.residual
    speeds = [i for i, name in enumerate(dae.state_names) if name.endswith(".speed")]
    udot = ca.vertcat(*[xdot[i] for i in speeds])
    rows = ca.vertcat(*[F[i] for i in speeds])
    M = ca.jacobian(rows, udot)
    bias = ca.substitute(rows, xdot, ca.SX.zeros(xdot.shape))
    accelerations = ca.solve(M, -bias)
    return ca.Function("explicit", [x, z, u, p, t], [accelerations])


def slope(ns, values):
    return float(np.polyfit(np.log(ns), np.log(values), 1)[0])


def bench_chains(ns, repeat, batch=1000):
    rows = {}
    for n in ns:
        start = time.perf_counter()
        model = chain(n)
        dae = model.dae()
        build = time.perf_counter() - start
        x, u, p = dae.x0, dae.read_inputs(), dae.read_parameters()
        xdot = np.zeros_like(x)
        residual = dae.residual_function().map(batch)
        X, XD = np.tile(x[:, None], batch), np.tile(xdot[:, None], batch)
        U, P = np.tile(u[:, None], batch), np.tile(p[:, None], batch)
        T = np.zeros((1, batch))
        Z = np.zeros((0, batch))
        t_residual = median_seconds(lambda: residual(XD, X, Z, U, P, T), repeat, batch)
        explicit = explicit_form(dae)
        explicit_batch = explicit.map(batch)
        t_explicit = median_seconds(lambda: explicit_batch(X, Z, U, P, T), repeat, batch)
        rows[n] = {"build_s": build, "residual_nodes": dae.residual_function().n_nodes(),
                   "residual_us": 1e6 * t_residual,
                   "explicit_nodes": explicit.n_nodes(), "explicit_us": 1e6 * t_explicit,
                   "explicit_over_residual": t_explicit / t_residual}
        print(f"chain {n:3d}: residual {rows[n]['residual_nodes']:7d} nodes "
              f"{rows[n]['residual_us']:9.2f} us   explicit (mass matrix + solve) "
              f"{rows[n]['explicit_nodes']:8d} nodes {rows[n]['explicit_us']:10.2f} us "
              f"(x{rows[n]['explicit_over_residual']:.1f})   build {build:.2f} s")
    large = [n for n in ns if n >= 8]
    fits = {"residual_time_slope": slope(large, [rows[n]["residual_us"] for n in large]),
            "residual_nodes_slope": slope(large, [rows[n]["residual_nodes"] for n in large]),
            "explicit_time_slope": slope(large, [rows[n]["explicit_us"] for n in large]),
            "explicit_nodes_slope": slope(large, [rows[n]["explicit_nodes"] for n in large]),
            "fit_range": [min(large), max(large)]}
    print("log-log slopes (n >= 8):", {k: round(v, 2) for k, v in fits.items()
                                       if k != "fit_range"})
    return {"n": {str(n): row for n, row in rows.items()}, "fits": fits}


def excited_arm():
    model = build_model("arm")
    for name in ("BIClong", "BICshort", "BRA", "TRIlong", "TRIlat"):
        model.axial_spring(name).set_excitation(0.2)
    return model


def bench_arm_steps(repeat, h=0.005, t_final=1.0):
    """Per-step time of the arm and, as a yardstick measured in the same run, of
    the equilibrium-muscle demo (one compliant Millard2012 muscle on a particle,
    the case of benchmarks/bench_simulate.py)."""
    cases = {}
    models = {"arm/backward_euler": (excited_arm, "backward_euler"),
              "arm/radau_iia": (excited_arm, "radau_iia"),
              "equilibrium_muscle_demo/backward_euler":
                  (build_equilibrium_muscle_demo, "backward_euler")}
    for label, (build, integrator) in models.items():
        runs = []
        for _ in range(repeat):
            model = build()
            simulator = Simulator(model, h, integrator)
            result = simulator.run(t_final)
            runs.append((result.stats["build_time"], result.stats["step_time"],
                         result.stats["n_steps"]))
        build = statistics.median(r[0] for r in runs)
        step = statistics.median(r[1] for r in runs)
        n = runs[0][2]
        cases[label] = {"build_s": build, "step_s": step, "n_steps": n,
                        "per_step_us": 1e6 * step / n, "h": h}
        print(f"{label:40s}: {1e6 * step / n:7.1f} us per step ({n} steps), "
              f"build {build:.2f} s")
    yardstick = cases["equilibrium_muscle_demo/backward_euler"]["per_step_us"]
    for label in ("arm/backward_euler", "arm/radau_iia"):
        cases[label]["over_equilibrium_demo_step"] = cases[label]["per_step_us"] / yardstick
    return cases


def bench_arm_tracking(repeat, intervals=(50, 100)):
    path = ROOT / "examples" / "arm_excitation_tracking.py"
    spec = importlib.util.spec_from_file_location("arm_excitation_tracking", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    times, data, _ = example.measure()
    cases = {}
    for n in intervals:
        runs = [example.recover(times, data, intervals=n) for _ in range(repeat)]
        wall = statistics.median(s.stats["wall_time"] for s in runs)
        errors = example.excitation_errors(runs[0])
        cases[str(n)] = {"wall_time_s": wall, "iterations": runs[0].iterations,
                         "build_s": statistics.median(s.stats["build_time"] for s in runs),
                         "max_rms_excitation_error": max(errors.values())}
        print(f"arm tracking {n:3d} intervals: {wall:.2f} s, {runs[0].iterations} Ipopt "
              f"iterations, max RMS excitation error {max(errors.values()):.4f}")
    return cases


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="chains up to 16 only")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                             "multibody.json"))
    args = parser.parse_args(argv)
    ns = [1, 2, 4, 8, 16] if args.quick else [1, 2, 4, 8, 16, 32, 64]
    report = {"python": platform.python_version(), "casadi": ca.__version__,
              "machine": platform.machine(), "repeat": args.repeat,
              "note": "shared machine under load; times are medians, compare ratios",
              "chains": bench_chains(ns, args.repeat),
              "arm_steps": bench_arm_steps(args.repeat),
              "arm_tracking": bench_arm_tracking(max(1, math.ceil(args.repeat / 2)))}
    write_json(args.out, report)


if __name__ == "__main__":
    main()
