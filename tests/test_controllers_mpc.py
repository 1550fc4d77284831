"""Model-predictive controller: the plan obeys the simulator's dynamics, the
generated C matches Python, and the generated C tracks in closed loop."""

import numpy as np
import pytest

from symmuscle.controllers import (ControllerError, MPCController, build_compliant_model,
                                   build_demo_model, figure_eight, make_controller)
from symmuscle.controllers import mpc
from symmuscle.controllers.catalog import line_target
from symmuscle.simulation import Stepper, simulate

import controllers_support as support

RNG = np.random.default_rng(8)


def plan_inputs(controller, t=0.3):
    x = controller.dae.x0.copy()
    x[:2] = RNG.uniform(-0.02, 0.02, 2)
    x[3:5] = RNG.uniform(-0.2, 0.2, 2)
    u_prev = RNG.uniform(0, 0.5, 4)
    controller.reset()
    for muscle, value in zip(controller.muscles, u_prev):
        muscle.set_excitation(value)
    return controller.inputs(x, t, t + controller.h)


def test_the_plan_follows_the_simulators_dynamics():
    controller = make_controller("mpc")
    stepper = Stepper(controller.dae, tol=1e-12)
    p = controller.parameters
    for _ in range(3):
        inputs = plan_inputs(controller)
        x, t = inputs[0], inputs[1]
        u0, u_plan, x_plan, cost, infeasibility, stationarity = (
            np.asarray(v) for v in controller.function(*inputs))
        assert infeasibility.item() < 1e-9 and stationarity.item() < 1e-6   # 10 iterations
        assert np.all(u_plan >= 0) and np.all(u_plan <= 1)
        np.testing.assert_array_equal(u0.ravel(), u_plan[:, 0])
        state = x
        for k in range(controller.horizon):        # replay the plan in the simulator
            state, _ = stepper(state, t + k * controller.h, controller.h, u_plan[:, k], p, p)
            np.testing.assert_allclose(x_plan[:, k], state, atol=1e-9)
        errors = [np.asarray(controller.positions(x_plan[:, k], u_plan[:, k], p, 0)).ravel()
                  - inputs[3][:, k] for k in range(controller.horizon)]
        assert cost.item() >= 0.5 * np.sum(np.square(errors)) / controller.length_scale ** 2


def test_compliant_tendons_are_tracked_too():
    model = build_compliant_model()
    controller = model.add_controller(make_controller("mpc", model))
    result = simulate(model, 0.3, 0.01)
    assert max(entry["infeasibility"] for entry in controller.history) < 1e-6
    assert support.rms_tracking_error(result, line_target) < 2e-4


def test_bad_options_and_failed_solves():
    model = build_demo_model()
    with pytest.raises(ValueError, match="horizon must be an integer in \\[1, inf\\)"):
        MPCController(model, {"mass": figure_eight}, horizon=0)
    with pytest.raises(ValueError, match="is not a point"):
        MPCController(model, {"north": figure_eight})
    controller = MPCController(model, {"mass": figure_eight}, horizon=3)
    plan = (np.full(4, 0.5), np.full((4, 3), 0.5), np.zeros((6, 3)), 1.0, 0.25, 0.0)
    controller.use(lambda *inputs: plan)
    with pytest.raises(ControllerError, match="violates the dynamics by 0.25") as failure:
        controller.apply(0.0, 0.01)
    assert failure.value.result["infeasibility"][0] == 0.25
    assert failure.value.result["u_plan"].size == 12
    with pytest.raises(ValueError, match="solver must be one of \\['condensed', 'sqpmethod'\\]"):
        MPCController(model, {"mass": figure_eight}, solver="ipopt")
    with pytest.raises(ValueError, match="sqp_options apply to solver='sqpmethod' only"):
        MPCController(model, {"mass": figure_eight}, sqp_options={"max_iter": 3})
    with pytest.raises(ValueError, match="optimality_tolerance must be in \\(0, inf\\)"):
        MPCController(model, {"mass": figure_eight}, optimality_tolerance=-1.0)
    strict = MPCController(model, {"mass": figure_eight}, horizon=3, optimality_tolerance=1e-9)
    strict.use(lambda *inputs: plan[:4] + (0.0, 0.125))
    with pytest.raises(ControllerError, match="not optimal: projected gradient 0.125 > "
                                              "optimality_tolerance 1e-09") as failure:
        strict.apply(0.0, 0.01)
    assert failure.value.result["stationarity"][0] == 0.125
    assert strict._guess is None                       # the next solve starts cold


def test_condensed_and_sqpmethod_solve_the_same_problem():
    """Both solvers converge to the same plan, optimal by the projected gradient
    of the condensed problem, from cold and from warm starts (30 iterations:
    from these cold starts 10 are not always enough for either)."""
    condensed = make_controller("mpc", iterations=30)
    sqpmethod = make_controller("mpc", iterations=30, solver="sqpmethod")
    for t in (0.0, 0.7, 1.3):
        inputs = plan_inputs(condensed, t)
        new = [np.asarray(v) for v in condensed.function(*inputs)]
        old = [np.asarray(v) for v in sqpmethod.function(*inputs)]
        np.testing.assert_allclose(new[1], old[1], atol=1e-7)          # excitations
        np.testing.assert_allclose(new[2], old[2], atol=1e-8)          # states
        np.testing.assert_allclose(new[3], old[3], rtol=1e-9)          # cost
        assert new[4].item() < 1e-10 and new[5].item() < 1e-10
        assert old[4].item() < 1e-10 and old[5].item() < 1e-9
        shifted = mpc.shifted_plan(new[1], new[2])                    # a warm start
        warm = [np.asarray(v) for v in condensed.function(*inputs[:4], *shifted)]
        assert warm[4].item() < 1e-10 and warm[5].item() < 1e-10


def test_one_iteration_returns_a_measured_unconverged_plan():
    """With one SQP iteration from a cold start the plan is not converged, and
    the outputs say so (measured at the returned plan)."""
    controller = make_controller("mpc", iterations=1, tolerance=None)
    inputs = plan_inputs(controller, 0.0)
    _, u_plan, x_plan, cost, infeasibility, stationarity = (
        np.asarray(v) for v in controller.function(*inputs))
    linearization = controller._linearization()
    measured = [np.asarray(v).item() for v in
                linearization(u_plan, x_plan, *inputs[:4])[4:]]
    assert measured == [cost.item(), infeasibility.item(), stationarity.item()]
    assert infeasibility.item() > 1e-6 and stationarity.item() > 1e-6


def test_closed_loop_error_is_the_sqpmethods():
    """The README's claim: the condensed solver tracks the figure eight with
    the same RMS error as sqpmethod (1 s here, relative difference < 1e-6)."""
    errors = {}
    for solver in mpc.SOLVERS:
        model = build_demo_model()
        controller = model.add_controller(make_controller("mpc", model, solver=solver))
        result = simulate(model, 1.0, 0.01)
        errors[solver] = support.rms_tracking_error(result, figure_eight)
        assert max(entry["stationarity"] for entry in controller.history) < 1e-9
    assert errors["condensed"] == pytest.approx(errors["sqpmethod"], rel=1e-6)
    assert errors["condensed"] == pytest.approx(3.4447e-6, rel=1e-4)


@support.needs_toolchain
def test_generated_mpc_matches_python():
    generated = support.generated()
    (name, mpc), = generated.functions["mpc"].items()
    compiled = generated.compiled("mpc")[name]
    controller = make_controller("mpc")
    for _ in range(4):
        inputs = plan_inputs(controller, RNG.uniform(0, 2))
        expected = [np.asarray(v) for v in mpc(*inputs)]
        got = compiled(*inputs)
        for e, g in zip(expected, got):
            np.testing.assert_array_equal(np.asarray(g).ravel(), np.asarray(e).ravel())


@support.needs_toolchain
def test_generated_mpc_tracks_in_closed_loop_like_python():
    loops = support.compare_closed_loops("mpc", 1.0)
    assert len(loops.c_controller.history) == 100
    assert max(entry["infeasibility"] for entry in loops.c_controller.history) < 1e-8
    assert loops.rms_c < 1e-5
    assert loops.rms_c == loops.rms_python                   # README: identical
    np.testing.assert_array_equal(loops.c.inputs, loops.python.inputs)
    tracking, _ = support.closed_loop("tracking", 1.0, support.generated().compiled("tracking"))
    assert loops.rms_c < support.rms_tracking_error(tracking, figure_eight)  # looking ahead pays
