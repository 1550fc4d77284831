"""Variable scaling from nominal values (``solve(scaling='nominal')``,
``set_nominal``) and constraint scaling (``scaling='nominal+constraints'``):
the nominal values follow their documented rule, the optimum does not
change, and bad input is refused."""

import os
import sys

import casadi as ca
import numpy as np
import pytest

from ocp.reference_problems import hanging_muscle_problem
from ocp.scaling import constraint_nominal_values, residual_rows
from ocp.settings import SolverSettings

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_scaling import circle_problem  # noqa: E402


def nominal(problem):
    built = problem.build()
    return problem._nominal_values(built["nlp"], built["w0"], built["lbw"], built["ubw"],
                                   "nominal")


def first_point(problem, values):
    """The nominal values of the first point: x, xdot, u of the hand-written DAE."""
    n = problem.dae.nx
    return values[:n], values[n:2 * n], values[2 * n:2 * n + problem.dae.nu]


def test_nominal_values_follow_the_rule():
    problem = hanging_muscle_problem()
    x, xdot, u = first_point(problem, nominal(problem))
    duration = 0.525                        # the FreeTime guess: (0.05 + 1) / 2
    # height: guessed from 0.15 to 0.14; speed: guessed 0, bounded only by the
    # 0 at both ends, so 1; activation: the model's 0.5; tendon force: the
    # model's initial state (static equilibrium at activation 0.5)
    force = problem.dae.x0[3]
    assert 0.5 < force < 0.51
    assert x == pytest.approx([0.15, 1.0, 0.5, force], rel=1e-15)
    # the height's guess falls by 0.01 m over the horizon; the others are
    # constant: nominal / duration
    assert xdot == pytest.approx([0.01 / duration, 1 / duration, 0.5 / duration,
                                  force / duration], rel=1e-12)
    assert u == pytest.approx([0.505], rel=1e-15)     # the mid-range guess of [0.01, 1]
    assert nominal(problem)[-1] == 1.0                 # the free final time: not scaled


def test_set_nominal_overrides_and_rebuilds_nothing():
    problem = hanging_muscle_problem()
    problem.set_nominal("height.value", 0.01, rate=0.2).set_nominal("muscle.excitation", 0.1)
    x, xdot, u = first_point(problem, nominal(problem))
    assert (x[0], xdot[0], u[0]) == (0.01, 0.2, 0.1)
    first = problem.solve(quiet=True, tolerance=1e-6, scaling="nominal")
    nlp = problem.build()["nlp"]
    solvers = dict(nlp._solvers)
    problem.set_nominal("height.value", 0.1)
    again = problem.solve(quiet=True, tolerance=1e-6, scaling="nominal")
    assert problem.build()["nlp"] is nlp and nlp._solvers == solvers   # nothing rebuilt
    assert again.t_final == pytest.approx(first.t_final, rel=1e-5)


def test_scaling_keeps_the_optimum():
    """The hanging muscle's converged optimum, 0.06619170 s (README), with
    and without scaling."""
    unscaled = hanging_muscle_problem().solve(quiet=True, tolerance=1e-8)
    scaled = hanging_muscle_problem().solve(quiet=True, tolerance=1e-8,
                                                            scaling="nominal")
    assert scaled.success and unscaled.success
    assert scaled.t_final == pytest.approx(unscaled.t_final, rel=1e-7)
    assert scaled.t_final == pytest.approx(0.06619170, rel=2e-7)
    assert scaled.objective == pytest.approx(unscaled.objective, rel=1e-7)
    # the solution is read in the model's units
    assert scaled["height.value"][0] == pytest.approx(0.15, abs=1e-9)
    assert scaled["height.value"][-1] == pytest.approx(0.14, abs=1e-9)
    assert np.max(np.abs(scaled["muscle.excitation"] - unscaled["muscle.excitation"])) < 1e-4


def test_scaled_warm_start_on_another_mesh():
    coarse = hanging_muscle_problem(10).solve(quiet=True, tolerance=1e-8,
                                                               scaling="nominal")
    fine = hanging_muscle_problem(25)
    warm = fine.solve(initial_guess=coarse, quiet=True, tolerance=1e-8, scaling="nominal")
    assert warm.t_final == pytest.approx(0.06619170, rel=2e-7)


@pytest.mark.parametrize("value", [0, -1.0, float("inf"), float("nan"), "big"])
def test_bad_nominal_values_are_refused(value):
    problem = hanging_muscle_problem()
    with pytest.raises(ValueError, match=r"nominal value of 'height.value' must be .*\(0, inf\)"):
        problem.set_nominal("height.value", value)
    with pytest.raises(ValueError, match=r"nominal value of 'rate of height.value' must be"):
        problem.set_nominal("height.value", 1.0, rate=value)
    assert problem.nominals == {}           # nothing was kept from the refused calls


def test_nominal_names_are_checked():
    problem = hanging_muscle_problem()
    with pytest.raises(ValueError, match="'muscle.excitation' is not a state"):
        problem.set_nominal("muscle.excitation", 1.0, rate=1.0)
    with pytest.raises(ValueError, match="unknown variable 'no_such_variable'"):
        problem.set_nominal("no_such_variable", 1.0)


def test_bad_scaling_is_refused():
    with pytest.raises(ValueError, match=r"scaling must be one of \('none', 'nominal', "
                                         r"'nominal\+constraints'\)"):
        SolverSettings(scaling="gradient")
    with pytest.raises(ValueError, match="scaling must be one of"):
        hanging_muscle_problem().solve(quiet=True, scaling=None)


@pytest.mark.parametrize("derivatives", ["automatic", "pointwise"])
def test_scaling_keeps_the_radau_optimum(derivatives):
    """Radau's blocks (an initial point with a state only) scale too.  With
    pointwise derivatives and scaled constraint rows, tolerance 1e-8 is at the
    rounding floor of this NLP's dual infeasibility (Ipopt stalls at 2e-8 on
    the optimum), so that case is solved to 1e-7."""
    def solved(scaling):
        tolerance = 1e-7 if (derivatives, scaling) == ("pointwise", "nominal+constraints") \
            else 1e-8
        return hanging_muscle_problem(transcription="radau").solve(
            quiet=True, tolerance=tolerance, scaling=scaling, derivatives=derivatives)

    solutions = [solved(scaling) for scaling in ("none", "nominal", "nominal+constraints")]
    for scaled in solutions[1:]:
        assert scaled.t_final == pytest.approx(solutions[0].t_final, rel=1e-7)


# -- constraint scaling --------------------------------------------------------

def test_constraint_nominals_follow_the_rule():
    """Row nominal min(max_j |J_ij| D_j, 1); the residual's rows share one
    nominal per equation over the points; a row with no entries gets 1."""
    jacobian = ca.DM.zeros(8, 3)
    jacobian[0, 0], jacobian[0, 2] = 2.0, -0.05          # a defect: 2 * 0.1, 0.05 * 4
    for row, value in ((1, 0.03), (2, 0.0), (3, -0.01), (4, 0.05)):   # residual, 2 points
        jacobian[row, 1] = value
    jacobian[5, 1] = 0.07                                 # a user constraint after it
    jacobian[6, 0] = 30.0                                 # a big row: 3, capped at 1
    jacobian = ca.sparsify(jacobian)
    nominal = np.array([0.1, 10.0, 4.0])
    rows = constraint_nominal_values(jacobian, nominal, residual=(1, 2, 2))
    # residual equation 0 at the points: rows 1 and 3 (0.3, 0.1); equation 1:
    # rows 2 and 4 (0, 0.5), the zero at the guess lifted to the equation's 0.5
    assert rows == pytest.approx([0.2, 0.3, 0.5, 0.3, 0.5, 0.7, 1.0, 1.0], rel=1e-15)


def test_residual_rows_locate_the_dae_residual():
    problem = hanging_muscle_problem()
    built = problem.build()
    nlp, dae = built["nlp"], problem.dae
    first, points, equations = residual_rows(nlp.disc, dae.nx + dae.nz)
    assert (points, equations) == (2 * problem.intervals + 1, dae.nx)
    g = np.asarray(ca.Function("g", [nlp.w, nlp.P], [nlp.g])(built["w0"], built["p"])).ravel()
    n = dae.nx
    x, xdot, u = built["w0"][:n], built["w0"][n:2 * n], built["w0"][2 * n:2 * n + dae.nu]
    at_start = dae.residual_function()(xdot, x, np.zeros(dae.nz), u, problem.parameter_values,
                                       problem.t_initial)
    assert g[first:first + equations] == pytest.approx(np.asarray(at_start).ravel(), abs=1e-12)


def test_constraint_scaling_keeps_the_optimum():
    """The hanging muscle's optimum, 0.06619170 s, with the constraints
    scaled; the violation is checked on the unscaled rows."""
    unscaled = hanging_muscle_problem().solve(quiet=True, tolerance=1e-8)
    scaled = hanging_muscle_problem().solve(quiet=True, tolerance=1e-8,
                                                            scaling="nominal+constraints")
    assert scaled.success and unscaled.success
    assert scaled.t_final == pytest.approx(0.06619170, rel=2e-7)
    assert scaled.objective == pytest.approx(unscaled.objective, rel=1e-7)
    assert np.max(np.abs(scaled["muscle.excitation"] - unscaled["muscle.excitation"])) < 1e-4


def test_constraint_scaling_reports_the_unscaled_violation():
    """Stopped at the guess, the reported violation is that of the
    constraints in their units, not of the scaled rows: the star's guess
    satisfies its equations (to 1e-8), and a final constraint of a small
    row, 1e-3 (x + 1 m) in [1.1e-3, 2e-3] (x >= 10 cm; row nominal 1e-3 x
    1 m), is violated by 1e-4 at x = 0 (scaled: by 0.1)."""
    problem = circle_problem(3, 10, muscle="degroote")
    problem.add_final_constraint(lambda values: 1e-3 * (values["mass.position.x"] + 1.0),
                                 lower=1.1e-3, upper=2e-3)
    stopped = problem.solve(quiet=True, max_iterations=0, raise_on_failure=False,
                            scaling="nominal+constraints")
    assert stopped.stats["constraint_violation"] == pytest.approx(1e-4, rel=1e-3)


def test_constraint_scaling_keeps_the_star_optimum():
    """Three De Groote muscles of the star (tendon-force states), 10
    intervals: the same optimum with the constraints scaled as without any
    scaling.  (The Millard star on this coarse mesh has several local optima,
    and the two solves end in different ones.)"""
    solutions = [circle_problem(3, 10, muscle="degroote").solve(quiet=True, tolerance=1e-8,
                                                                scaling=scaling)
                 for scaling in ("none", "nominal+constraints")]
    assert all(solution.success for solution in solutions)
    # tolerance 1e-8 on the gradient of the objective scaled by the 10 intervals
    assert solutions[1].objective == pytest.approx(solutions[0].objective, rel=1e-5)
    assert solutions[0].objective == pytest.approx(3.2122e-5, rel=1e-4)
    for name in ("mass.position.x", "mass.position.y"):
        assert np.max(np.abs(solutions[1][name] - solutions[0][name])) < 1e-7
    for i in range(3):
        excitation = f"m{i}.excitation"
        assert np.max(np.abs(solutions[1][excitation] - solutions[0][excitation])) < 1e-4
