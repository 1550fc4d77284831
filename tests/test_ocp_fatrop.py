"""``solve(solver='fatrop')``: ocp's Hermite-Simpson NLP in stage form
(:mod:`ocp.stagewise`) reaches Ipopt's optimum of the same NLP, and what the
stage form cannot take is refused naming the parameter."""

import os
import sys

import numpy as np
import pytest

from ocp import FreeTime, OptimalControlProblem, SolveError
from ocp.reference_problems import HANGING_MUSCLE_NAMES, hanging_muscle_problem
from ocp.transcriptions import HermiteSimpson

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_scaling import circle_problem  # noqa: E402

EXCITATION = HANGING_MUSCLE_NAMES["excitation"]


def both_solvers(make, **options):
    """Ipopt's and fatrop's solutions of the problem ``make()`` builds."""
    return [make().solve(quiet=True, solver=solver, **options) for solver in ("ipopt", "fatrop")]


@pytest.mark.parametrize("scaling", ["none", "nominal", "nominal+constraints"])
def test_hanging_muscle_reaches_the_ipopt_optimum(scaling):
    """Moco's hanging muscle, free final time (a stage-constant state):
    t_f = 0.06619170 s as with Ipopt, in every scaling."""
    ipopt, fatrop = both_solvers(hanging_muscle_problem, tolerance=1e-8, scaling=scaling)
    assert ipopt.success and fatrop.success
    assert fatrop.t_final == pytest.approx(0.06619170, rel=2e-7)
    assert fatrop.t_final == pytest.approx(ipopt.t_final, rel=1e-6)
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)
    assert np.max(np.abs(fatrop[EXCITATION] - ipopt[EXCITATION])) < 1e-3
    assert fatrop.stats["constraint_violation"] <= 1e-8


def test_stage_sizes_follow_the_stage_form():
    """Per stage: states x, xdot, u and t_f; controls the midpoint's x,
    xdot, u and the next rate (no algebraics); the last stage holds the
    final node.  Path rows: the residual at node and midpoint, the Hermite
    defect, the added constraints where they apply."""
    problem = hanging_muscle_problem(5)
    solution = problem.solve(quiet=True, solver="fatrop", tolerance=1e-8)
    nx, nu = problem.dae.nx, problem.dae.nu
    assert solution.stats["N"] == 5
    assert solution.stats["nx"] == [2 * nx + nu + 1] * 6
    assert solution.stats["nu"] == [3 * nx + nu] * 5 + [0]
    # residual at node and midpoint, Hermite defect; the initial constraint at stage 0
    assert solution.stats["ng"] == [3 * nx + 1] + [3 * nx] * 4 + [nx]


def test_without_interpolated_midpoint_controls():
    """Midpoint controls free (``interpolate_control_midpoints=False``):
    controls are no states; the same optimum as Ipopt's."""
    make = lambda: hanging_muscle_problem(  # noqa: E731
        transcription=HermiteSimpson(interpolate_control_midpoints=False))
    ipopt, fatrop = both_solvers(make, tolerance=1e-8, scaling="nominal")
    assert ipopt.success and fatrop.success
    assert fatrop.t_final == pytest.approx(ipopt.t_final, rel=1e-6)
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)


def test_small_star_reaches_the_ipopt_optimum():
    """Three De Groote muscles of the star, 10 intervals, fixed final time:
    Ipopt's objective to 1e-6.  Tolerance 1e-10: the objective is 3.2e-5,
    and at 1e-8 both solvers stop within 1e-4 of it, each in its way."""
    make = lambda: circle_problem(3, 10, muscle="degroote")  # noqa: E731
    ipopt, fatrop = both_solvers(make, tolerance=1e-10, scaling="nominal+constraints")
    assert ipopt.success and fatrop.success
    assert fatrop.objective == pytest.approx(3.2121855e-5, rel=1e-6)
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)
    for name in ("m0.excitation", "mass.position.x"):
        assert np.max(np.abs(fatrop[name] - ipopt[name])) < 1e-4


def test_other_transcriptions_are_refused():
    problem = hanging_muscle_problem(5, transcription="trapezoidal")
    with pytest.raises(ValueError, match="transcription='hermite_simpson'"):
        problem.solve(quiet=True, solver="fatrop")


def test_estimated_parameters_are_refused():
    problem = circle_problem(2, 5, muscle="degroote")
    problem.estimate_parameter("holder.position.x", -1.0, 1.0)
    with pytest.raises(ValueError, match="estimate_parameter"):
        problem.solve(quiet=True, solver="fatrop")


def test_pointwise_derivatives_are_refused():
    with pytest.raises(ValueError, match="derivatives='pointwise' needs solver='ipopt'"):
        hanging_muscle_problem(5).solve(quiet=True, solver="fatrop", derivatives="pointwise")


def test_an_objective_coupling_stages_is_refused():
    """A tracking goal averaged over a free duration divides the whole
    integral by the last stage's t_f: not a sum of stage terms."""
    problem = OptimalControlProblem(hanging_muscle_problem(5).dae, t_final=FreeTime(0.05, 1.0),
                                    intervals=5)
    problem.track(HANGING_MUSCLE_NAMES["height"], [0.0, 1.0], [0.15, 0.14])
    with pytest.raises(ValueError, match="objective that is a sum of terms of one stage"):
        problem.solve(quiet=True, solver="fatrop")


def test_a_failed_solve_hands_back_its_iterate():
    """Stopped after 2 iterations: SolveError with fatrop's status and the
    last iterate on ocp's variables."""
    with pytest.raises(SolveError, match="fatrop return flag") as error:
        hanging_muscle_problem(5).solve(quiet=True, solver="fatrop", max_iterations=2)
    solution = error.value.solution
    assert solution.iterations == 2
    assert solution["height.value"][0] == pytest.approx(0.15)


def test_warm_start_and_reuse():
    """From Ipopt's solution (interpolated onto the same mesh) fatrop ends at
    the same optimum, and a second solve of the same problem reuses the
    stage form and its solver.  (An interior point warm start restarts the
    barrier: 17 iterations instead of 18, no real saving.)"""
    problem = hanging_muscle_problem(10)
    ipopt = problem.solve(quiet=True, tolerance=1e-8)
    problem.solve(quiet=True, solver="fatrop", tolerance=1e-8)
    stages = problem._nlp.cached("stage_form", lambda: None)
    warm = problem.solve(quiet=True, solver="fatrop", tolerance=1e-8, initial_guess=ipopt)
    assert problem._nlp.cached("stage_form", lambda: None) is stages
    assert len(stages._solvers) == 1
    assert warm.success
    assert warm.t_final == pytest.approx(ipopt.t_final, rel=1e-6)
