"""Tracking controller: the QP solution against an independent solve, the
prediction against the simulator's step, the generated C against Python,
and closed-loop tracking driven by the generated C."""

import itertools

import numpy as np
import pytest

from symmuscle.controllers import (ControllerError, TrackingController, build_demo_model,
                                   figure_eight, make_controller)
from symmuscle.simulation import Stepper

import controllers_support as support

RNG = np.random.default_rng(5)


def random_state(controller):
    x = controller.dae.x0.copy()
    x[:2] = RNG.uniform(-0.03, 0.03, 2)
    x[3:5] = RNG.uniform(-0.3, 0.3, 2)
    return x


def box_qp(H, g):
    """argmin 1/2 u'Hu + g'u on [0, 1]^n (convex) by enumerating active sets."""
    n = len(g)
    best, best_cost = None, np.inf
    for pattern in itertools.product((None, 0.0, 1.0), repeat=n):
        u = np.array([0.0 if v is None else v for v in pattern])
        free = [i for i, v in enumerate(pattern) if v is None]
        if free:
            fixed = [i for i in range(n) if i not in free]
            rhs = -(g[free] + H[np.ix_(free, fixed)] @ u[fixed])
            u[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
        if np.all(u >= -1e-12) and np.all(u <= 1 + 1e-12):
            cost = 0.5 * u @ H @ u + g @ u
            if cost < best_cost:
                best, best_cost = u, cost
    return best


def independent_solution(controller, x, t, u_prev, target):
    """The controller's QP built from finite differences of the simulator's step."""
    dae = controller.dae
    stepper = Stepper(dae, tol=1e-12)
    p = controller.parameters

    def position(u):
        x1, _ = stepper(x, t, controller.h, u, p, p)
        return np.asarray(controller.positions(x1, u, p, t + controller.h)).ravel()

    p0 = position(u_prev)
    delta = 1e-6
    J = np.column_stack([(position(u_prev + delta * e) - position(u_prev - delta * e))
                         / (2 * delta) for e in np.eye(len(u_prev))])
    W = np.repeat(controller.weights, 3) / controller.length_scale ** 2
    mu, lam = controller.smoothing, controller.regularization
    H = J.T @ (W[:, None] * J) + (lam + mu) * np.eye(len(u_prev))
    g = J.T @ (W * (p0 - J @ u_prev - target)) - mu * u_prev
    return box_qp(H, g), position


def test_qp_solution_matches_an_independent_solve():
    controller = TrackingController(build_demo_model(), {"mass": figure_eight},
                                    smoothing=0.01)
    bounds_hit = 0
    for k in range(6):
        x, u_prev = random_state(controller), RNG.uniform(0, 1, 4)
        target = np.asarray(controller.positions(x, u_prev, controller.parameters, 0)).ravel() \
            + RNG.uniform(-0.004, 0.004, 3) * (k + 1) / 2
        u, predicted, residual = (np.asarray(v).ravel() for v in
                                  controller.function(x, 0.1, u_prev, target))
        expected, position = independent_solution(controller, x, 0.1, u_prev, target)
        np.testing.assert_allclose(u, expected, atol=1e-6)
        assert residual[0] < 1e-10
        bounds_hit += np.sum((u == 0) | (u == 1))
        # the linear prediction is the simulator's step up to second order in u - u_prev
        np.testing.assert_allclose(predicted, position(u),
                                   atol=1e-3 * np.sum((u - u_prev) ** 2) + 1e-12)
    assert bounds_hit > 0          # the box constraints were active somewhere


def test_bad_options_are_rejected():
    model = build_demo_model()
    with pytest.raises(ValueError, match="is not a point of model"):
        TrackingController(model, {"nowhere": figure_eight})
    with pytest.raises(ValueError, match="regularization \\+ smoothing must be in"):
        TrackingController(model, {"mass": figure_eight}, regularization=0.0)
    with pytest.raises(ValueError, match="h must be in \\(0, inf\\)"):
        TrackingController(model, {"mass": figure_eight}, h=-1)
    controller = TrackingController(model, {"mass": figure_eight}, h=0.01)
    with pytest.raises(ValueError, match="step t1 - t0 must equal it"):
        controller.apply(0.0, 0.02)


def test_a_failed_solve_raises_with_what_it_had():
    model = build_demo_model()
    controller = TrackingController(model, {"mass": figure_eight})
    controller.use(lambda *inputs: (np.full(4, 0.5), np.zeros(3), 0.3))
    with pytest.raises(ControllerError, match="did not converge") as failure:
        controller.apply(0.0, 0.01)
    assert failure.value.result["qp_residual"][0] == 0.3
    np.testing.assert_array_equal(failure.value.result["excitation"], np.full(4, 0.5))


@support.needs_toolchain
def test_generated_tracking_matches_python():
    generated = support.generated()
    functions = generated.functions["tracking"]
    compiled = generated.compiled("tracking")
    tracking = next(f for name, f in functions.items() if name.endswith("_tracking"))
    controller = make_controller("tracking")
    for _ in range(10):
        x, u_prev = random_state(controller), RNG.uniform(0, 1, 4)
        target = figure_eight(RNG.uniform(0, 2)) + RNG.uniform(-0.01, 0.01, 3)
        expected = [np.asarray(v).ravel() for v in tracking(x, 0.2, u_prev, target)]
        got = [np.asarray(v).ravel() for v in compiled[tracking.name()](x, 0.2, u_prev, target)]
        for e, g in zip(expected, got):
            np.testing.assert_array_equal(np.asarray(g).ravel(), np.asarray(e).ravel())


@support.needs_toolchain
def test_generated_controller_tracks_in_closed_loop_like_python():
    loops = support.compare_closed_loops("tracking", 2.0)
    assert len(loops.c_controller.history) == 200
    assert loops.rms_c < 1e-4                          # the figure eight spans 8 cm x 4 cm
    assert loops.rms_c == loops.rms_python                   # README: identical
    np.testing.assert_array_equal(loops.c.inputs, loops.python.inputs)
    assert np.ptp(loops.c.inputs[1:], axis=0).max() > 0.05   # the muscles really work
