"""How close ``ocp`` is to the floor: a minimal hand-written CasADi NLP.

The floor is Moco's exampleHangingMuscle (25 intervals, Hermite-Simpson,
tolerances 1e-4) written directly with ``casadi.nlpsol``: the same
variables in the same order (x, xdot, u at nodes and midpoints, then t_f),
the same constraints (residual at every point, Simpson and Hermite defects,
midpoint controls the mean of their neighbours, initial activation equal to
initial excitation), the same objective and the same Ipopt options, all in
SX, on the hand-written equations (``hanging_muscle_equations``).  It is
timed against ``hanging_muscle_problem()`` (built from model components
through ``model.dae()``, the path users take), each as build (model, NLP
and solver) and solve, in the same process, alternating, ``--repeat`` times
(medians).  Re-solving a built problem with a new final height (no rebuild)
is timed as well.

Usage: ``python benchmarks/bench_ocp_floor.py [--repeat 5]``; writes
``benchmarks/results/ocp_floor.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import casadi as ca
import numpy as np

from common import write_json
from ocp.reference_problems import (hanging_muscle_equations, hanging_muscle_material,
                                    hanging_muscle_model, hanging_muscle_problem,
                                    linearized_equilibrium_rate)
from ocp.settings import SolverSettings

INTERVALS = 25
TOLERANCE = 1e-4
#: ocp's guess of the normalized tendon force: the model's initial state
#: (the muscle in static equilibrium at activation 0.5), computed once, untimed
TENDON_FORCE_GUESS = float(hanging_muscle_model().dae().x0[3])


def settings(tolerance=TOLERANCE):
    return SolverSettings(tolerance, tolerance, quiet=True, objective_scaling=INTERVALS)


def floor_nlp(intervals=INTERVALS):
    """The hanging muscle's Hermite-Simpson NLP written out by hand; returns
    the nlpsol arguments (problem, x0, bounds)."""
    muscle = hanging_muscle_material()
    residual = hanging_muscle_equations(muscle)
    rate = linearized_equilibrium_rate(muscle)
    tf = ca.SX.sym("t_final")
    h = tf / intervals
    points = []                 # (x, xdot, u, tau) in the order ocp builds them
    for k in range(2 * intervals + 1):
        points.append((ca.SX.sym(f"x{k}", 4), ca.SX.sym(f"xdot{k}", 4), ca.SX.sym(f"u{k}"),
                       k / (2 * intervals)))
    order = [0] + [j for k in range(intervals) for j in (2 * k + 1, 2 * k + 2)]
    w = ca.vertcat(*[ca.vertcat(*points[k][:3]) for k in order], tf)
    g = [residual(points[k][1], points[k][0], points[k][2]) for k in order]
    for k in range(intervals):
        (x0, d0, u0, _), (xm, dm, um, _), (x1, d1, u1, _) = points[2 * k: 2 * k + 3]
        g += [x1 - x0 - h / 6 * (d0 + 4 * dm + d1), xm - (x0 + x1) / 2 - h / 8 * (d0 - d1),
              um - (u0 + u1) / 2]
    x0, d0, u0, _ = points[0]
    g.append(x0[2] - u0)                                   # initial activation = excitation
    f = tf + 0.001 * rate(x0[0], x0[1], x0[3], d0[3], x0[2]) ** 2
    lower = {"x": [0.14, -1, 0, 0], "u": [0.01]}
    upper = {"x": [0.16, 1, 1, 5], "u": [1.0]}
    lbw, ubw, w0 = [], [], []
    for k in order:
        tau = points[k][3]
        xl, xu = list(lower["x"]), list(upper["x"])
        if tau in (0.0, 1.0):
            xl[0] = xu[0] = 0.15 if tau == 0 else 0.14
            xl[1] = xu[1] = 0.0
        guess = [0.15 + tau * (0.14 - 0.15), 0.0, 0.5, TENDON_FORCE_GUESS]
        lbw += xl + [-np.inf] * 4 + lower["u"]
        ubw += xu + [np.inf] * 4 + upper["u"]
        w0 += list(np.clip(guess, xl, xu)) + [0.0] * 4 + [0.505]
    lbw.append(0.05), ubw.append(1.0), w0.append(0.525)
    nlp = {"x": w, "f": f, "g": ca.vertcat(*g)}
    return nlp, dict(x0=w0, lbx=lbw, ubx=ubw, lbg=0, ubg=0)


def time_floor(tolerance=TOLERANCE):
    """Build and solve the floor; its times (s), final time and iterations."""
    start = time.perf_counter()
    nlp, arguments = floor_nlp()
    solver = ca.nlpsol("floor", "ipopt", nlp, settings(tolerance).nlpsol_options())
    built = time.perf_counter()
    result = solver(**arguments)
    done = time.perf_counter()
    return {"build_s": built - start, "solve_s": done - built, "total_s": done - start,
            "final_time": float(result["x"][-1]), "iterations": solver.stats()["iter_count"]}


def time_ours():
    start = time.perf_counter()
    problem = hanging_muscle_problem(INTERVALS)
    solution = problem.solve(quiet=True, tolerance=TOLERANCE, constraint_tolerance=TOLERANCE)
    done = time.perf_counter()
    problem.set_final("height.value", 0.145)       # a new target: no rebuild
    again = time.perf_counter()
    resolved = problem.solve(quiet=True, tolerance=TOLERANCE, constraint_tolerance=TOLERANCE)
    solve = solution.stats["wall_time"] - solution.stats["build_time"]
    return {"build_s": done - start - solve, "solve_s": solve, "total_s": done - start,
            "final_time": solution.t_final, "iterations": solution.iterations,
            "resolve_s": time.perf_counter() - again,
            "resolve_build_s": resolved.stats["build_time"],
            "resolve_final_time": resolved.t_final}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "ocp_floor.json"))
    args = parser.parse_args()
    runs = {"floor": [], "components": []}
    for _ in range(args.repeat):
        runs["floor"].append(time_floor())
        runs["components"].append(time_ours())
    result = {"intervals": INTERVALS, "tolerance": TOLERANCE, "repeat": args.repeat}
    for name, rows in runs.items():
        summary = {key: statistics.median(row[key] for row in rows)
                   for key in rows[0] if key.endswith("_s")}
        summary.update(final_time=rows[0]["final_time"], iterations=rows[0]["iterations"],
                       runs=rows)
        result[name] = summary
        print(f"{name:10s}: t_f {rows[0]['final_time']:.7f} s, {rows[0]['iterations']} "
              f"iterations, median build {summary['build_s']:.3f} s, solve "
              f"{summary['solve_s']:.3f} s, total {summary['total_s']:.3f} s"
              + (f", re-solve {summary['resolve_s']:.3f} s" if "resolve_s" in summary else ""))
    result["components_over_floor"] = \
        result["components"]["total_s"] / result["floor"]["total_s"]
    print(f"components / floor (build + solve): {result['components_over_floor']:.2f}")
    write_json(args.out, result)


if __name__ == "__main__":
    main()
