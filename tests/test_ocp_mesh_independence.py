"""Refining the mesh does not change the answer: the hanging muscle at 1000
intervals reaches the 200-interval optimum (it once stopped, "successfully",
at t_f = 0.204 s instead of 0.066 s, because Ipopt's absolute stopping test
loosens the pointwise optimality conditions by the number of intervals)."""

import pytest

from ocp.reference_problems import hanging_muscle_problem
from ocp.settings import SolverSettings

#: Moco's example settings
OPTIONS = dict(quiet=True, tolerance=1e-4, constraint_tolerance=1e-4)


@pytest.fixture(scope="module")
def optimum_at_200():
    return hanging_muscle_problem(200).solve(**OPTIONS)


def test_the_objective_is_scaled_by_the_mesh():
    assert SolverSettings(objective_scaling=1000).nlpsol_options()["ipopt"][
        "obj_scaling_factor"] == 1000.0
    problem = hanging_muscle_problem(40)
    solution = problem.solve(**OPTIONS)
    assert solution.objective == pytest.approx(
        solution.t_final + 0.001 * solution.goals["initial_velocity_equilibrium"], rel=1e-12)


def test_1000_intervals_reach_the_200_interval_optimum(optimum_at_200):
    assert optimum_at_200.t_final == pytest.approx(0.06598, rel=1e-3)
    fine = hanging_muscle_problem(1000).solve(**OPTIONS)
    assert fine.success
    assert fine.t_final == pytest.approx(optimum_at_200.t_final, rel=1e-2)
    # the optimal control: a short burst, then the lower bound while the mass
    # coasts up (in the last fifth, excitation barely acts before t_f and is
    # left loosely determined at this tolerance)
    excitation, t = fine["muscle.excitation"], fine.time_of("muscle.excitation") / fine.t_final
    assert excitation[0] > 0.5
    assert excitation[(t > 0.1) & (t < 0.8)] == pytest.approx(0.01, abs=2e-3)
