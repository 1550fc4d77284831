"""Optimal control on problems with known solutions, every transcription."""

import csv

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ocp
from symmuscle.dae import ImplicitDAE


def double_integrator():
    x, xdot, u = ca.SX.sym("x", 2), ca.SX.sym("xdot", 2), ca.SX.sym("u")
    return ImplicitDAE(x=x, xdot=xdot, u=u, residual=ca.vertcat(xdot[0] - x[1], xdot[1] - u),
                       state_names=["q", "v"], input_names=["f"],
                       outputs={"energy": 0.5 * x[1] ** 2})


def rest_to_rest(problem, distance=1.0):
    problem.set_initial("q", 0).set_initial("v", 0).set_final("q", distance).set_final("v", 0)
    return problem


@pytest.mark.parametrize("transcription", ["hermite_simpson", "radau"])
def test_minimum_effort_is_exact_for_a_cubic_motion(transcription):
    # min integral f^2, q'' = f, rest to rest over 1 in 1 s: f = 6 - 12 t, cost 12
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 1.0, 10, transcription))
    problem.minimize_effort()
    solution = problem.solve(quiet=True, tolerance=1e-10)
    assert solution.success
    assert solution.objective == pytest.approx(12.0, rel=1e-9)
    assert solution["f"] == pytest.approx(6 - 12 * solution.time_of("f"), abs=1e-7)
    t = solution.time_of("q")
    assert solution["q"] == pytest.approx(3 * t ** 2 - 2 * t ** 3, abs=1e-9)
    assert solution.goals["effort"] == pytest.approx(12.0, rel=1e-9)


def test_trapezoidal_converges_at_second_order():
    errors = []
    for n in (10, 20, 40):
        problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 1.0, n,
                                                         "trapezoidal"))
        problem.minimize_effort()
        errors.append(abs(problem.solve(quiet=True, tolerance=1e-10).objective - 12.0))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(3.5 < r < 4.5 for r in ratios), (errors, ratios)


@pytest.mark.parametrize("transcription", ["trapezoidal", "hermite_simpson", "radau"])
def test_minimum_time_bang_bang(transcription):
    # |f| <= 1, rest to rest over 1: t_f = 2
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0.1, 5.0),
                                                     40, transcription))
    problem.set_bounds("f", -1, 1)
    problem.minimize_final_time()
    solution = problem.solve(quiet=True)
    assert solution.t_final == pytest.approx(2.0, rel=2e-3)
    assert solution.goals["final_time"] == pytest.approx(solution.t_final)
    early = solution.time_of("f") < 0.8
    assert np.all(solution["f"][early] > 0.99)


def test_tracking_an_output_recovers_the_reference():
    # track the energy of the cubic motion; the optimum reproduces it
    t = np.linspace(0, 1, 41)
    v = 6 * t - 6 * t ** 2
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 1.0, 20))
    problem.track("energy", t, 0.5 * v ** 2, weight=100.0)
    problem.minimize_effort(weight=1e-6)
    solution = problem.solve(quiet=True, tolerance=1e-10)
    assert solution["v"] == pytest.approx(6 * solution.time_of("v") * (1 - solution.time_of("v")),
                                          abs=2e-3)
    assert solution.goals["track_energy"] < 1e-6


def test_warm_start_onto_a_finer_mesh_and_another_transcription():
    coarse = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0.1, 5.0),
                                                    10))
    coarse.set_bounds("f", -1, 1)
    coarse.minimize_final_time()
    guess = coarse.solve(quiet=True)
    fine = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0.1, 5.0),
                                                  40, "radau"))
    fine.set_bounds("f", -1, 1)
    fine.minimize_final_time()
    cold = fine.solve(quiet=True)
    warm = fine.solve(initial_guess=guess, quiet=True)
    assert warm.t_final == pytest.approx(cold.t_final, rel=1e-6)
    assert warm.iterations < cold.iterations


def test_infeasible_problem_raises_with_the_last_iterate():
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 0.5, 10))
    problem.set_bounds("f", -1, 1)     # 1 m in 0.5 s needs |f| = 16
    problem.minimize_effort()
    with pytest.raises(ocp.SolveError) as info:
        problem.solve(quiet=True, max_iterations=200)
    error = info.value
    assert "Infeasible" in error.status or "Restoration" in error.status or \
        "Maximum" in error.status
    assert isinstance(error.solution, ocp.Solution)
    assert len(error.solution["q"]) == 21
    assert error.status in str(error)


def test_invalid_arguments_name_the_problem():
    dae = double_integrator()
    with pytest.raises(ValueError, match="intervals"):
        ocp.OptimalControlProblem(dae, 1.0, 0)
    with pytest.raises(ValueError, match="unknown transcription"):
        ocp.OptimalControlProblem(dae, 1.0, 10, "euler")
    with pytest.raises(ValueError, match="t_final"):
        ocp.OptimalControlProblem(dae, -1.0, 10)
    problem = ocp.OptimalControlProblem(dae, 1.0, 10)
    with pytest.raises(ValueError, match="unknown variable 'speed'"):
        problem.set_bounds("speed", 0, 1)
    with pytest.raises(ValueError, match="lower bound 2.0 exceeds upper bound 1.0"):
        problem.set_bounds("q", 2, 1)
    with pytest.raises(ValueError, match="free final time"):
        problem.minimize_final_time()
    with pytest.raises(ValueError, match="FreeTime"):
        ocp.FreeTime(1.0, 0.5)


def test_solution_exports_csv_and_plots(tmp_path):
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 1.0, 8))
    problem.minimize_effort()
    solution = problem.solve(quiet=True)
    path = solution.to_csv(tmp_path / "solution.csv")
    with open(path) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time (s)", "is_node", "q", "v", "f", "energy (J)"]
    assert len(rows) == 1 + 17     # nodes and midpoints
    assert float(rows[-1][2]) == pytest.approx(1.0)
    png = tmp_path / "solution.png"
    solution.plot(png, references={"q": ([0, 1], [0, 1])})
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "Solve_Succeeded" in solution.summary()


@pytest.mark.parametrize("integrator, steps", [("backward_euler", 1), ("radau_iia", 2)])
def test_multiple_shooting_with_the_simulator_step(integrator, steps):
    # piecewise-constant forces: the discrete minimum effort is 12 N^2/(N^2 - 1)
    n = 20
    problem = rest_to_rest(ocp.OptimalControlProblem(
        double_integrator(), 1.0, n, ocp.MultipleShooting(integrator, steps)))
    problem.minimize_effort()
    solution = problem.solve(quiet=True, tolerance=1e-10)
    assert solution.objective == pytest.approx(12 * n ** 2 / (n ** 2 - 1), rel=1e-9)
    # the recovered piecewise-constant forces move the mass exactly rest to rest
    q = v = 0.0
    for f in solution["f"][:-1]:
        q, v = q + v / n + 0.5 * f / n ** 2, v + f / n
    assert (q, v) == (pytest.approx(1.0, abs=1e-9), pytest.approx(0.0, abs=1e-9))


def test_multiple_shooting_rejects_bad_settings():
    with pytest.raises(ValueError, match="steps_per_interval"):
        ocp.MultipleShooting(steps_per_interval=0)
    with pytest.raises(ValueError, match="integrator"):
        ocp.MultipleShooting("rk4")


@settings(max_examples=8, deadline=None)
@given(distance=st.floats(0.1, 3.0), duration=st.floats(0.5, 4.0),
       transcription=st.sampled_from(["hermite_simpson", "radau"]))
def test_minimum_effort_scales_as_the_analytic_optimum(distance, duration, transcription):
    # rest to rest over `distance` in `duration`: f = (6 - 12 t/T) d/T^2, cost 12 d^2 / T^3
    problem = ocp.OptimalControlProblem(double_integrator(), duration, 6, transcription)
    rest_to_rest(problem, distance).minimize_effort()
    solution = problem.solve(quiet=True, tolerance=1e-10)
    assert solution.objective == pytest.approx(12 * distance ** 2 / duration ** 3, rel=1e-8)
