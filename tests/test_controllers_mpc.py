"""Model-predictive controller: the plan obeys the simulator's dynamics, the
generated C matches Python, and the generated C tracks in closed loop."""

import numpy as np
import pytest

from symmuscle.controllers import (ControllerError, MPCController, build_compliant_model,
                                   build_demo_model, figure_eight, make_controller)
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
        u0, u_plan, x_plan, cost, infeasibility = (np.asarray(v) for v in
                                                   controller.function(*inputs))
        assert infeasibility.item() < 1e-9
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
    plan = (np.full(4, 0.5), np.full((4, 3), 0.5), np.zeros((6, 3)), 1.0, 0.25)
    controller.use(lambda *inputs: plan)
    with pytest.raises(ControllerError, match="violates the dynamics by 0.25") as failure:
        controller.apply(0.0, 0.01)
    assert failure.value.result["infeasibility"][0] == 0.25
    assert failure.value.result["u_plan"].size == 12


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
