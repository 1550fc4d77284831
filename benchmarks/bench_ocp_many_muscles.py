"""Many muscles: iterations, time and time per iteration of the star
benchmark against the floor, a hand-written CasADi NLP.

The problem is ``bench_ocp_scaling.circle_problem(n, 50)``: a particle
pulled by ``n`` Millard2012 compliant-tendon muscles tracks a 1 cm circle
(Hermite-Simpson, 50 intervals, tolerance 1e-6).  For each muscle count it
is solved by ``ocp`` (build + solve) and by the floor: the same NLP written
directly with ``casadi.nlpsol`` in SX (the same variables in the same order,
x, xdot, u at the nodes and midpoints; the same constraints in the same
order, Simpson and Hermite defects and midpoint controls per interval, then
the DAE residual at every point; the same objective, bounds, guess and
Ipopt options), as in ``bench_ocp_floor.py`` for the hanging muscle, once
in SX (residual inlined at every point) and once in MX (one mapped call of
the residual, as ocp builds problems this size); the floor is the faster.  With
``--scaling nominal`` both solve in variables divided by the nominal values
``ocp`` derives (:mod:`ocp.scaling`): the floor takes them as numbers.

Iteration counts on this problem are chaotic (a different excitation guess
of the same problem changes them by up to 2x), so each muscle count is
solved from several guesses (``--guesses``, the model's excitation, its
muscle lengths in equilibrium there), ocp and floors alternating; rows hold
the medians over the guesses, iterations, time per iteration and ocp / floor
(the faster floor, per guess).  ``--start static`` guesses the circle's
motion and, along it, muscle lengths and excitations by
``guess_from_static_optimization`` (its time included; no floor).

``--scaling nominal+constraints`` also scales the constraint rows
(:func:`ocp.scaling.constraint_nominal_values`); ``--muscle degroote``
builds the star of DeGrooteFregly2016 muscles with their normalized
tendon-force states instead of Millard2012's muscle lengths, ``--muscle
millard_ft`` the Millard2012 star with those tendon-force states
(``millard_ft_plain``: with the plain clipped tendon curve); ``degroote_lm``,
``degroote_clip`` and ``degroote_lm_clip`` are De Groote's muscles with the
muscle-length state, with the tendon curve clipped at 0 below slack, and
with both (``bench_ocp_scaling.STAR_MUSCLES``).  The floor is
written for the Millard star in unscaled or variable-scaled form only; the
other variants run without it.

Usage: ``python benchmarks/bench_ocp_many_muscles.py [--muscles 2 4 8]
[--scaling none|nominal|nominal+constraints] [--muscle NAME]
[--start model|static] [--floors MX SX] [--max-iterations N]
[--barrier-update adaptive|probing|monotone|predictor-corrector]
[--ipopt NAME=VALUE ...] [--polish none|active-set]``
(``--ipopt`` adds Ipopt options to both ocp's solve and the floor's, e.g.
``mumps_permuting_scaling=0``; ``--polish active-set`` solves with
``solve(polish='active-set')``, :mod:`ocp.active_set`, without a floor).  Rows are merged into
``benchmarks/results/ocp_many_muscles.json`` (keyed by muscles, scaling,
start, muscle, barrier update, the added Ipopt options and the polish), so
that large counts can be run one at a time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import casadi as ca
import numpy as np

import bench_ocp_scaling
from bench_ocp_scaling import circle_problem
from common import write_json
from ocp.active_set import POLISHES
from ocp.settings import BARRIER_UPDATES, SCALINGS, SolverSettings

INTERVALS = 50
TOLERANCE = 1e-6


def settings(scaling="none", barrier_update="adaptive", ipopt=None):
    return SolverSettings(TOLERANCE, quiet=True, objective_scaling=INTERVALS, scaling=scaling,
                          barrier_update=barrier_update, options={"ipopt": dict(ipopt or {})})


def ipopt_option(text):
    """``NAME=VALUE`` of ``--ipopt``: the value as an int, a float or a string."""
    name, separator, value = text.partition("=")
    if not separator or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def floor_nlp(problem, nominal, symbols=ca.SX):
    """``problem``'s Hermite-Simpson NLP written out by hand in ``symbols``
    (SX: the residual inlined at every point; MX: one mapped call of it), in
    variables ``w / nominal``; returns the nlpsol problem and its numeric
    arguments (bounds and guess from the problem's numbers)."""
    dae = problem.dae
    residual = dae.residual_function()
    nx, nu, n = dae.nx, dae.nu, problem.intervals
    duration = problem.t_final - problem.t_initial
    h = duration / n
    count = 2 * n + 1                       # nodes and midpoints, in time order
    taus = np.arange(count) / (2 * n)
    order = [0] + [j for k in range(n) for j in (2 * k + 1, 2 * k + 2)]   # ocp's order
    scaled = symbols.sym("w", count * (2 * nx + nu))
    w = scaled * ca.DM(nominal)
    x, xdot, u = {}, {}, {}
    offset = 0
    for j in order:
        x[j], xdot[j], u[j] = (w[offset:offset + nx], w[offset + nx:offset + 2 * nx],
                               w[offset + 2 * nx:offset + 2 * nx + nu])
        offset += 2 * nx + nu
    p = ca.DM(problem.parameter_values)
    g = []
    for k in range(n):
        a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
        g += [x[b] - x[a] - h / 6 * (xdot[a] + 4 * xdot[m] + xdot[b]),
              x[m] - (x[a] + x[b]) / 2 - h / 8 * (xdot[a] - xdot[b]), u[m] - (u[a] + u[b]) / 2]
    times = [problem.t_initial + taus[j] * duration for j in order]
    residuals = residual.map(count)(ca.horzcat(*[xdot[j] for j in order]),
                                    ca.horzcat(*[x[j] for j in order]), symbols(0, count),
                                    ca.horzcat(*[u[j] for j in order]), ca.repmat(p, 1, count),
                                    ca.DM(times).T)
    g.append(ca.vec(residuals))
    weights = {j: (h / 6 if j in (0, count - 1) else (4 * h / 6 if j % 2 else 2 * h / 6))
               for j in order}
    f = 0
    for goal in problem.goals:              # tracking goals (mean squared) and the effort
        if hasattr(goal, "variable"):
            i = dae.state_names.index(goal.variable)
            total = sum(weights[j] * (x[j][i] - goal.reference(problem.t_initial + taus[j]
                                                              * duration)) ** 2 for j in order)
            f += goal.weight * total / duration
        else:
            f += goal.weight * sum(weights[j] * ca.sumsqr(u[j]) for j in order)
    arguments = floor_numbers(problem, order, taus, nominal)
    return {"x": scaled, "f": f, "g": ca.vertcat(*g)}, arguments


def floor_numbers(problem, order, taus, nominal):
    """Bounds and guess of the floor's variables, written out: excitations
    in [0, 1] at the model's excitation, the initial position and velocity
    fixed at 0, the other states at the model's initial state."""
    dae = problem.dae
    fixed_at_start = {i for i, name in enumerate(dae.state_names) if name.startswith("mass.")}
    lbw, ubw, w0 = [], [], []
    for j in order:
        lx, ux = np.full(dae.nx, -np.inf), np.full(dae.nx, np.inf)
        if taus[j] == 0:
            for i in fixed_at_start:
                lx[i] = ux[i] = 0.0
        x0 = np.array(dae.x0, dtype=float)
        u0 = np.array([problem.guesses[name][1][0] for name in dae.input_names])
        lbw += [lx, np.full(dae.nx, -np.inf), np.zeros(dae.nu)]
        ubw += [ux, np.full(dae.nx, np.inf), np.ones(dae.nu)]
        w0 += [np.clip(x0, lx, ux), np.zeros(dae.nx), u0]
    lbw, ubw, w0 = (np.concatenate(v) / nominal for v in (lbw, ubw, w0))
    return dict(x0=w0, lbx=lbw, ubx=ubw, lbg=0, ubg=0)


def problem_nominal(problem, scaling):
    """The nominal values ocp uses for this problem's variables."""
    built = problem.build()
    return problem._nominal_values(built["nlp"], built["w0"], built["lbw"], built["ubw"],
                                   scaling)


def fresh_problem(muscles, guess, start="model", muscle="millard"):
    """The circle problem with the model's excitation ``guess`` (its muscle
    lengths in equilibrium there); ``start='static'`` also guesses the
    circle's positions and velocities and, along them, the muscle lengths
    and excitations by static optimization (``guess_from_static_optimization``);
    ``muscle``: the star's material (``bench_ocp_scaling.MUSCLES``)."""
    bench_ocp_scaling.EXCITATION = guess
    problem = circle_problem(muscles, INTERVALS, muscle=muscle)
    if start == "static":
        t = np.linspace(0, 1, 201)
        omega = 2 * np.pi
        circle = {"position.x": 0.01 * np.sin(omega * t),
                  "position.y": 0.01 * (1 - np.cos(omega * t)),
                  "velocity.x": 0.01 * omega * np.cos(omega * t),
                  "velocity.y": 0.01 * omega * np.sin(omega * t),
                  "position.z": 0 * t, "velocity.z": 0 * t}
        for name, values in circle.items():
            problem.set_guess(f"mass.{name}", values, t)
        for name in problem.dae.input_names:
            problem.guesses.pop(name)
        problem.guess_from_static_optimization(motion=[f"mass.{name}" for name in circle])
    return problem


def time_floor(muscles, scaling, guess, symbols, barrier_update="adaptive", ipopt=None):
    """Build + solve of the floor: the model and its DAE (as ocp's time
    includes them) and the hand-written NLP; ocp's nominal values, numbers
    the floor is given, are computed off the clock."""
    start = time.perf_counter()
    problem = fresh_problem(muscles, guess)
    paused = time.perf_counter()
    nominal = problem_nominal(problem, scaling)
    start += time.perf_counter() - paused
    nlp, arguments = floor_nlp(problem, nominal, symbols)
    solver = ca.nlpsol("floor", "ipopt", nlp, settings(barrier_update=barrier_update,
                                                       ipopt=ipopt).nlpsol_options())
    built = time.perf_counter()
    result = solver(**arguments)
    done = time.perf_counter()
    return {"build_s": built - start, "solve_s": done - built, "total_s": done - start,
            "objective": float(result["f"]), "iterations": solver.stats()["iter_count"],
            "status": solver.stats()["return_status"]}


def time_ours(muscles, scaling, guess, start_from="model", muscle="millard",
              max_iterations=3000, barrier_update="adaptive", ipopt=None, polish="none"):
    start = time.perf_counter()
    problem = fresh_problem(muscles, guess, start_from, muscle)
    solution = problem.solve(quiet=True, tolerance=TOLERANCE, scaling=scaling,
                             max_iterations=max_iterations, raise_on_failure=False,
                             barrier_update=barrier_update,
                             options={"ipopt": dict(ipopt or {})}, polish=polish)
    done = time.perf_counter()
    build = solution.stats["build_time"]
    return {"build_s": build, "solve_s": done - start - build, "total_s": done - start,
            "objective": solution.objective, "iterations": solution.iterations,
            "status": solution.stats["return_status"], "success": solution.success,
            "interior_point_iterations": solution.stats.get("interior_point_iterations",
                                                            solution.iterations)}


def row_key(row):
    """A result row's key: muscles, scaling, start, muscle material, barrier
    update, added Ipopt options, polish."""
    return (row["muscles"], row["scaling"], row["start"], row.get("muscle", "millard"),
            row.get("barrier_update", "adaptive"),
            tuple(sorted(row.get("ipopt_options", {}).items())), row.get("polish", "none"))


def median_of(runs, key):
    return statistics.median(run[key] for run in runs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--muscles", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--scaling", choices=SCALINGS, default="none",
                        help="'nominal+constraints': no floor (it scales variables only)")
    parser.add_argument("--muscle", choices=bench_ocp_scaling.MUSCLES, default="millard",
                        help="the star's material (bench_ocp_scaling.STAR_MUSCLES); "
                             "the floor only for 'millard'")
    parser.add_argument("--max-iterations", type=int, default=3000,
                        help="cap (a run stopped there is reported as not converged)")
    parser.add_argument("--barrier-update", choices=BARRIER_UPDATES, default="adaptive",
                        help="Ipopt's barrier strategy (solve(barrier_update=...))")
    parser.add_argument("--guesses", type=float, nargs="+", default=[0.15, 0.2, 0.25],
                        help="excitation guesses (the model's excitation, its muscle lengths "
                             "in equilibrium there)")
    parser.add_argument("--floors", nargs="*", choices=["MX", "SX"], default=["MX", "SX"])
    parser.add_argument("--start", choices=["model", "static"], default="model",
                        help="'static': static-optimization guess along the circle (no floor)")
    parser.add_argument("--ipopt", type=ipopt_option, nargs="*", default=[],
                        metavar="NAME=VALUE", help="Ipopt options added to every solve")
    parser.add_argument("--polish", choices=POLISHES, default="none",
                        help="solve(polish=...); 'active-set': no floor (ocp.active_set)")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "ocp_many_muscles.json"))
    args = parser.parse_args()
    ipopt = dict(args.ipopt)
    rows = {}
    if os.path.exists(args.out):
        with open(args.out) as fh:
            rows = {row_key(r): r for r in json.load(fh)["rows"]}
    floor_applies = args.start == "model" and args.muscle == "millard" and \
        args.scaling in ("none", "nominal") and args.polish == "none"
    floors = args.floors if floor_applies else []
    for muscles in args.muscles:
        runs = []
        for guess in args.guesses:
            run = {"guess": guess, "ocp": time_ours(muscles, args.scaling, guess, args.start,
                                                    args.muscle, args.max_iterations,
                                                    args.barrier_update, ipopt, args.polish)}
            for name in floors:
                run[f"floor_{name}"] = time_floor(muscles, args.scaling, guess,
                                                  getattr(ca, name), args.barrier_update,
                                                  ipopt)
            floor = min((run[f"floor_{name}"]["total_s"] for name in floors), default=None)
            run["ocp_over_floor"] = run["ocp"]["total_s"] / floor if floor else None
            runs.append(run)
            print(f"{muscles:2d} muscles ({args.scaling}, guess {guess}): " + "; ".join(
                f"{name} {r['iterations']} it, {r['total_s']:.2f} s ({r['build_s']:.2f} build), "
                f"{r['objective']:.6g}" for name, r in run.items() if isinstance(r, dict))
                + (f"; ocp / floor {run['ocp_over_floor']:.2f}" if floors else ""), flush=True)
        ocp_runs = [run["ocp"] for run in runs]
        row = {"muscles": muscles, "intervals": INTERVALS, "scaling": args.scaling,
               "start": args.start, "muscle": args.muscle,
               "barrier_update": args.barrier_update, "ipopt_options": ipopt,
               "polish": args.polish,
               "load_average": os.getloadavg(),
               "median_iterations": median_of(ocp_runs, "iterations"),
               "median_total_s": median_of(ocp_runs, "total_s"),
               "median_per_iteration_s": statistics.median(
                   r["total_s"] / max(r["iterations"], 1) for r in ocp_runs),
               "median_ocp_over_floor": median_of(runs, "ocp_over_floor") if floors else None,
               "failures": sum(not run.get("success", True) for run in ocp_runs),
               "runs": runs}
        rows[row_key(row)] = row
        print(f"{muscles:2d} {args.muscle} muscles ({args.scaling}, {args.start}, "
              f"{args.barrier_update}): median "
              f"{row['median_iterations']} "
              f"iterations, {row['median_total_s']:.2f} s, "
              f"{1e3 * row['median_per_iteration_s']:.1f} ms/iteration, "
              f"{row['failures']} of {len(ocp_runs)} not converged"
              + (f", ocp / floor {row['median_ocp_over_floor']:.2f}" if floors else ""),
              flush=True)
    ordered = [rows[key] for key in sorted(rows, key=lambda k: (k[3], k[4], k[1], k[2], k[0]))]
    write_json(args.out, {"tolerance": TOLERANCE, "rows": ordered})


if __name__ == "__main__":
    main()
