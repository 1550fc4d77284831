"""Variable scaling from nominal values (``solve(scaling='nominal')``,
``set_nominal``): the nominal values follow their documented rule, the
optimum does not change, and bad input is refused."""

import numpy as np
import pytest

from ocp.reference_problems import hanging_muscle_problem
from ocp.settings import SolverSettings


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
    with pytest.raises(ValueError, match=r"scaling must be one of \('none', 'nominal'\)"):
        SolverSettings(scaling="gradient")
    with pytest.raises(ValueError, match="scaling must be one of"):
        hanging_muscle_problem().solve(quiet=True, scaling=None)


def test_scaling_keeps_the_radau_optimum():
    """Radau's blocks (an initial point with a state only) scale too."""
    solutions = [hanging_muscle_problem(transcription="radau").solve(
        quiet=True, tolerance=1e-8, scaling=scaling) for scaling in ("none", "nominal")]
    assert solutions[1].t_final == pytest.approx(solutions[0].t_final, rel=1e-7)
