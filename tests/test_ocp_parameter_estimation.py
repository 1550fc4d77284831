"""Parameter estimation round trip: simulate the antagonist model of
ocp/excitation_tracking.py with known excitations and Fo = 100 N, then
estimate Fo (and a tendon slack length) from the simulated motion, tendon
forces and excitations (as measured EMG), starting from a wrong guess."""

import casadi as ca
import pytest

from ocp import OptimalControlProblem
from ocp import excitation_tracking as et
from symmuscle.simulation.results import with_unit

TRUE_FO, TRUE_T = 100.0, 0.2


@pytest.fixture(scope="module")
def measured():
    times, data, result = et.measure()
    emg = {name: result[f"{name}.excitation"] for name in ("left", "right")}
    return times, data, emg


def estimation_problem(measured, unknowns, intervals=100):
    """Tracking problem on the model whose properties in ``unknowns``
    ((muscle, property, symbol name, wrong value)) are symbols with wrong values."""
    times, data, emg = measured
    model, guess_model = et.build_model(), et.build_model()
    for muscle, prop, name, wrong in unknowns:
        model.find(muscle).material.set_properties(**{prop: ca.SX.sym(name)})
        model.set_parameter(name, wrong)
        guess_model.find(muscle).material.set_properties(**{prop: wrong})
    problem = OptimalControlProblem(model, t_final=float(times[-1]), intervals=intervals)
    problem.track("mass.position.x", times, data["mass.position.x"], weight=1e4)
    for name in ("left", "right"):
        problem.track(f"{name}.force", times, data[f"{name}.force"])
        problem.track(f"{name}.excitation", times, emg[name], weight=100.0)
        problem.set_guess(f"{name}.excitation", emg[name], times)
    for coordinate in ("y", "z"):
        problem.set_initial(f"mass.position.{coordinate}", 0.0)
        problem.set_initial(f"mass.velocity.{coordinate}", 0.0)
    problem.set_initial("mass.velocity.x", 0.0)
    et.guess_states_from_data(problem, guess_model, times, data)   # with the wrong values
    return problem


@pytest.fixture(scope="module")
def fo_estimate(measured):
    problem = estimation_problem(measured, [("left", "max_iso_force", "Fo_left", 70.0)])
    problem.estimate_parameter("Fo_left", 20.0, 300.0)       # guess: the model's 70 N
    return problem, problem.solve(quiet=True, max_iterations=200)


def test_max_iso_force_is_recovered_within_1e_3(fo_estimate):
    problem, solution = fo_estimate
    assert problem.estimated["Fo_left"] == (20.0, 300.0, 70.0)
    assert solution.success
    assert abs(solution.parameters["Fo_left"] / TRUE_FO - 1) < 1e-3, solution.parameters
    errors = et.excitation_error(solution)
    assert errors["left"] < 1e-3 and errors["right"] < 1e-3, errors
    assert "parameter Fo_left: 100.0" in solution.summary()


def test_csv_is_unaffected(fo_estimate, tmp_path):
    _, solution = fo_estimate
    header = solution.to_csv(tmp_path / "s.csv").read_text().splitlines()[0].split(",")
    assert header == ["time (s)", "is_node"] + [with_unit(name) for name in solution.names()]
    assert "Fo_left" not in header


def test_warm_start_carries_the_estimate(fo_estimate, measured):
    _, solution = fo_estimate
    coarse = estimation_problem(measured, [("left", "max_iso_force", "Fo_left", 70.0)],
                                intervals=50)
    coarse.estimate_parameter("Fo_left", 20.0, 300.0, guess=25.0)
    nlp = coarse.build()
    assert nlp["w0"][-1] == 25.0
    assert coarse._guess_from(solution, nlp)[-1] == solution.parameters["Fo_left"]
    warm = coarse.solve(initial_guess=solution, quiet=True, max_iterations=200)
    assert warm.success
    assert abs(warm.parameters["Fo_left"] / TRUE_FO - 1) < 5e-3     # coarser mesh


def test_force_and_tendon_slack_length_together(measured):
    problem = estimation_problem(measured, [("left", "max_iso_force", "Fo_left", 70.0),
                                            ("right", "tendon_slack_length", "T_right", 0.18)])
    problem.estimate_parameter("Fo_left", 20.0, 300.0)
    problem.estimate_parameter("T_right", 0.1, 0.3)             # guess: the model's 0.18 m
    solution = problem.solve(quiet=True, max_iterations=200)
    assert solution.success
    assert abs(solution.parameters["Fo_left"] / TRUE_FO - 1) < 1e-3, solution.parameters
    assert abs(solution.parameters["T_right"] / TRUE_T - 1) < 1e-3, solution.parameters


def test_bad_parameter_requests_name_the_parameter(measured):
    problem = estimation_problem(measured, [("left", "max_iso_force", "Fo_left", 70.0)],
                                 intervals=5)
    with pytest.raises(ValueError, match="unknown parameter 'Fo_right'"):
        problem.estimate_parameter("Fo_right", 20.0, 300.0)
    with pytest.raises(ValueError, match="parameter 'Fo_left'.*300.0 exceeds upper bound 20.0"):
        problem.estimate_parameter("Fo_left", 300.0, 20.0)
    with pytest.raises(ValueError, match=r"guess 10.0 of parameter 'Fo_left' is outside "
                                         r"\[20.0, 300.0\]"):
        problem.estimate_parameter("Fo_left", 20.0, 300.0, guess=10.0)
    problem.estimate_parameter("Fo_left", 80.0, 90.0)             # 70 N clamped to 80 N
    assert problem.estimated["Fo_left"] == (80.0, 90.0, 80.0)
    assert problem.build()["w0"][-1] == 80.0
