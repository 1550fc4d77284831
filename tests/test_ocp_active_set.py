"""The active-set polish (``solve(polish='active-set')``, ``ocp.active_set``):
its bound bookkeeping on hand-made numbers, its refusals, and on De Groote
stars (``benchmarks/bench_ocp_many_muscles.py``) that the point it returns is
a KKT point of the full problem at the optimum Ipopt reaches by itself."""

import os
import sys

import casadi as ca
import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_many_muscles import fresh_problem  # noqa: E402

from ocp.active_set import (FAILED_ATTEMPTS, NEAR_BOUND, RESTRICTED_ITERATIONS,  # noqa: E402
                            ActiveSetPolish, Bounds, check_polish)
from ocp.settings import SolverSettings  # noqa: E402

INF = np.inf
STAR = {"quiet": True, "tolerance": 1e-6, "scaling": "nominal+constraints",
        "barrier_update": "predictor-corrector",
        "options": {"ipopt": {"mumps_permuting_scaling": 0}}}


def test_bounds_near_restricted_and_corrections():
    bounds = Bounds([0.0, 0.0, -INF, 2.0, 0.0], [5.0, 5.0, 10.0, 2.0, INF])
    assert bounds.near == pytest.approx([5e-4, 5e-4, 1e-3, 0.0, 1e-4])   # range, else max(1, |bound|)
    x = np.array([4e-4, 4.9996, 9.9995, 2.0, 3.0])
    lower, upper = bounds.near_bounds(x)
    assert lower.tolist() == [True, False, False, False, False]        # the fixed entry is neither
    assert upper.tolist() == [False, True, True, False, False]
    lbx, ubx = bounds.restricted(lower, upper)
    assert lbx.tolist() == [0.0, 5.0, 10.0, 2.0, -INF]
    assert ubx.tolist() == [0.0, 5.0, 10.0, 2.0, INF]
    # entry 0 pushed up (a positive multiplier at a lower bound), entry 1 held
    # at its upper bound (positive), entry 2 pulled down (negative: released);
    # the free entry 4 below its bound is to be fixed there
    release, fix_lower, fix_upper = bounds.corrections(
        np.array([0.0, 5.0, 10.0, 2.0, -1e-3]), np.array([1e-3, 1e-3, -1e-3, 7.0, 0.0]),
        lower, upper, 0.0, 1e-6)
    assert release.tolist() == [True, False, True, False, False]
    assert fix_lower.tolist() == [False, False, False, False, True]
    assert not fix_upper.any()


def test_multipliers_within_the_tolerance_are_kept():
    bounds = Bounds([0.0], [1.0])
    lower, upper = bounds.near_bounds(np.array([0.5 * NEAR_BOUND]))
    release, _, _ = bounds.corrections(np.zeros(1), np.array([1e-7]), lower, upper, 0.0, 1e-6)
    assert lower[0] and not release[0]


def test_bad_polish_is_refused_by_name():
    assert check_polish("active-set") == "active-set"
    with pytest.raises(ValueError, match=r"polish must be one of \('none', 'active-set'\), got 'newton'"):
        SolverSettings(polish="newton")
    with pytest.raises(ValueError, match="polish='active-set' needs solver='ipopt', got 'fatrop'"):
        SolverSettings(solver="fatrop", polish="active-set")


def kkt_residuals(problem, settings):
    """Stationarity, bound and sign residuals of the accepted point in the
    solver's (scaled) problem, computed here from the NLP's own functions."""
    nlp = problem._symbolic_nlp()
    polish = nlp.polish(settings)
    result = polish.result
    nlp_problem = nlp._problem(settings.scaling)
    lam_g = nlp.symbols.sym("lam_g", nlp_problem["g"].numel())
    lagrangian = nlp_problem["f"] + ca.dot(lam_g, nlp_problem["g"])
    gradient = ca.Function("gradient", [nlp_problem["x"], nlp_problem["p"], lam_g],
                           [ca.gradient(lagrangian, nlp_problem["x"])])
    x, lam_x = result["x"], result["lam_x"]
    stationarity = np.asarray(gradient(x, polish.parameters, result["lam_g"])).ravel() + lam_x
    bounds = polish.variables
    free = bounds.bounded & (x > bounds.lower) & (x < bounds.upper)
    at_lower = bounds.bounded & (x == bounds.lower)
    return {"stationarity": np.max(np.abs(stationarity)),
            "below": np.max(bounds.lower - x), "above": np.max(x - bounds.upper),
            "free_multiplier": np.max(np.abs(lam_x[free])),
            "lower_multiplier": np.max(lam_x[at_lower]), "fixed_at_lower": int(at_lower.sum())}


@pytest.mark.parametrize("muscles, guess", [(8, 0.2), (8, 0.25)])
def test_polished_star_is_a_kkt_point_at_ipopts_optimum(muscles, guess):
    plain = fresh_problem(muscles, guess, muscle="degroote").solve(**STAR)
    problem = fresh_problem(muscles, guess, muscle="degroote")
    polished = problem.solve(polish="active-set", **STAR)
    report = polished.stats["polish"]
    assert polished.success and report["accepted"] and report["attempts"][-1]["accepted"]
    assert polished.stats["return_status"] == "Solve_Succeeded (active-set polish)"
    # Ipopt stopped early, and the iterations count its and the restricted ones
    assert polished.stats["interior_point_iterations"] < plain.iterations
    assert polished.iterations == polished.stats["interior_point_iterations"] + report["iterations"]
    assert polished.objective == pytest.approx(plain.objective, rel=2e-5)
    settings = SolverSettings(1e-6, None, 3000, "ipopt", True, False, STAR["options"],
                              objective_scaling=problem.intervals, scaling=STAR["scaling"],
                              barrier_update=STAR["barrier_update"], polish="active-set")
    kkt = kkt_residuals(problem, settings)
    tolerance = 1e-6 / problem.intervals           # Ipopt's, in the unscaled objective
    assert kkt["stationarity"] < tolerance
    assert kkt["below"] <= 0 and kkt["above"] <= 0
    assert kkt["free_multiplier"] == 0.0           # no bound held a free variable
    assert kkt["lower_multiplier"] <= tolerance    # each fixed bound pushes the right way
    assert kkt["fixed_at_lower"] > muscles * problem.intervals // 4
    excitations = np.concatenate([polished[f"m{i}.excitation"] for i in range(muscles)])
    assert np.min(excitations) >= 0.0 and np.count_nonzero(excitations == 0.0) > 0


def test_no_attempt_before_the_first_attempt_iteration_changes_nothing():
    plain = fresh_problem(2, 0.2, muscle="degroote").solve(**STAR)
    polished = fresh_problem(2, 0.2, muscle="degroote").solve(polish="active-set", **STAR)
    assert plain.iterations < 20 and polished.stats["polish"]["attempts"] == []
    assert polished.iterations == plain.iterations
    assert polished.objective == plain.objective
    assert polished.stats["return_status"] == plain.stats["return_status"]


class FailingSolver:
    """A restricted solver whose every solve fails after its cap."""

    def __init__(self):
        self.calls = 0

    def __call__(self, **arguments):
        self.calls += 1
        return {name: arguments["x0"] if name == "x" else arguments.get("lam_x0")
                for name in ("x", "lam_x")}

    def stats(self):
        return {"success": False, "iter_count": RESTRICTED_ITERATIONS}


def test_attempts_wait_for_a_settled_set_and_stop_after_the_failed_ones():
    solver = FailingSolver()
    polish = ActiveSetPolish(solver, (3, 0, 0), 1e-6, 1e-6, 50.0)
    polish.prepare(np.zeros(0), np.zeros(3), np.ones(3), np.zeros(0), np.zeros(0))
    def iterate(x):
        return {"x": np.array(x), "g": np.zeros(0), "lam_x": np.zeros(3), "lam_g": np.zeros(0)}
    # the near-bound count alternates 0, 2, 0, 2 until iteration 29, then stays
    # at 1: settled over 5 iterations from iteration 35 on
    for k in range(60):
        x = [0.0, 0.5, 0.5] if k >= 30 else [[0.5, 0.5, 0.5], [0.0, 1.0, 0.5]][k % 2]
        assert polish.consider(iterate(x)) is False
    assert [a.iteration for a in polish.attempts] == [35, 40, 45][:FAILED_ATTEMPTS]
    assert solver.calls == FAILED_ATTEMPTS and polish.result is None
    assert polish.iterations == FAILED_ATTEMPTS * RESTRICTED_ITERATIONS
