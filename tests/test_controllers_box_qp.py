"""The MPC's building blocks: the dense box-QP solver against enumeration of
all active sets, and the condensing against finite differences of the
simulated plan."""

import itertools

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from symmuscle.controllers import make_controller
from symmuscle.controllers.box_qp import box_qp, kkt_residual, ldl_solve
from symmuscle.simulation import Stepper

SOLVER_4 = box_qp(4)


def random_qp(seed, n, scale=10.0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n + 2, n))
    H = A.T @ A * rng.uniform(0.1, scale) + 1e-3 * np.eye(n)
    g = rng.normal(size=n) * rng.uniform(1, 3 * scale)
    lo = -rng.uniform(0, 1, n)
    return H, g, lo, lo + rng.uniform(0.1, 2, n), rng.uniform(-1, 1, n)


def enumerated_solution(H, g, lo, hi):
    """The QP's solution by trying every active set (3^n): the one point whose
    free part solves the reduced equations within the bounds and whose bound
    multipliers have the right signs."""
    n = len(g)
    for pattern in itertools.product((-1, 0, 1), repeat=n):
        pattern = np.array(pattern)
        x = np.where(pattern < 0, lo, np.where(pattern > 0, hi, 0.0))
        free = pattern == 0
        if free.any():
            x[free] = np.linalg.solve(H[np.ix_(free, free)], -(g[free] + H[free][:, ~free]
                                                               @ x[~free]))
        gradient = H @ x + g
        if (np.all(x[free] >= lo[free] - 1e-12) and np.all(x[free] <= hi[free] + 1e-12)
                and np.all(gradient[pattern < 0] >= -1e-12)
                and np.all(gradient[pattern > 0] <= 1e-12)):
            return x
    raise AssertionError("no active set satisfies the optimality conditions")


def test_ldl_solve_matches_numpy():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(7, 7))
    M, b = A @ A.T + 0.1 * np.eye(7), rng.normal(size=7)
    Ms, bs = ca.SX.sym("M", 7, 7), ca.SX.sym("b", 7)
    solve = ca.Function("solve", [Ms, bs], [ldl_solve(Ms, bs)])
    np.testing.assert_allclose(np.asarray(solve(M, b)).ravel(), np.linalg.solve(M, b),
                               rtol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_box_qp_finds_the_enumerated_solution(seed):
    H, g, lo, hi, x0 = random_qp(seed, 4)
    x, iterations = (np.asarray(v).ravel() for v in SOLVER_4(H, g, lo, hi, x0))
    np.testing.assert_allclose(x, enumerated_solution(H, g, lo, hi), atol=1e-9)
    assert np.all(x >= lo) and np.all(x <= hi)
    assert float(kkt_residual(H, g, lo, hi, x)) < 1e-9
    assert 1 <= iterations.item() <= 16


def test_box_qp_warm_start_and_truncation():
    """From its own solution the solver needs one iteration (the working set is
    found again); truncated after one iteration it returns a feasible point no
    worse than the (clipped) start."""
    solver = box_qp(12)
    truncated = box_qp(12, iterations=1)
    for seed in range(20):
        H, g, lo, hi, x0 = random_qp(seed, 12)
        x, count = (np.asarray(v).ravel() for v in solver(H, g, lo, hi, x0))
        assert float(kkt_residual(H, g, lo, hi, x)) < 1e-9
        again, count = (np.asarray(v).ravel() for v in solver(H, g, lo, hi, x))
        assert count.item() == 1
        np.testing.assert_array_equal(again, x)
        first = np.asarray(truncated(H, g, lo, hi, x0)[0]).ravel()
        start = np.clip(x0, lo, hi)
        cost = lambda v: 0.5 * v @ H @ v + g @ v                          # noqa: E731
        assert np.all(first >= lo) and np.all(first <= hi)
        assert cost(first) <= cost(start) + 1e-12


def test_box_qp_rejects_bad_sizes():
    with pytest.raises(ValueError, match="n must be an integer in \\[1, inf\\)"):
        box_qp(0)
    with pytest.raises(ValueError, match="iterations must be an integer in \\[1, inf\\)"):
        box_qp(3, iterations=0)


def simulated_plan(controller, stepper, x0, t, U):
    """The states of the plan U simulated with the simulator's Newton step."""
    p, states, x = controller.parameters, [], x0
    for k in range(U.shape[1]):
        x, _ = stepper(x, t + k * controller.h, controller.h, U[:, k], p, p)
        states.append(np.asarray(x).ravel())
    return np.column_stack(states)


def test_condensing_gives_the_sensitivities_of_the_simulated_plan():
    """At a plan that obeys the dynamics: a = 0, S = dX/dU and grad = d cost/dU
    (central differences of the simulated plan, which the condensing must
    reproduce through the implicit-function theorem)."""
    controller = make_controller("mpc", horizon=4)
    stepper = Stepper(controller.dae, tol=1e-13)
    rng = np.random.default_rng(5)
    x0 = controller.dae.x0.copy()
    x0[:2], x0[3:5] = rng.uniform(-0.02, 0.02, 2), rng.uniform(-0.2, 0.2, 2)
    t, u_prev, N = 0.4, rng.uniform(0.1, 0.5, 4), 4
    target = controller.horizon_targets(t)
    U = rng.uniform(0.2, 0.8, (4, N))
    X = simulated_plan(controller, stepper, x0, t, U)
    linearization = controller._linearization()
    a, S, H, grad, cost, infeasibility, _ = (np.asarray(ca.densify(v)) for v in
                                             linearization(U, X, x0, t, u_prev, target))
    assert infeasibility.item() < 1e-12
    np.testing.assert_allclose(a, 0, atol=1e-12)

    def plan_cost(Uv):
        Xv = simulated_plan(controller, stepper, x0, t, Uv)
        return np.asarray(linearization(Uv, Xv, x0, t, u_prev, target)[4]).item(), Xv

    delta = 1e-6
    for j in range(4 * N):
        step = np.zeros(4 * N)
        step[j] = delta
        up, X_up = plan_cost(U + step.reshape(4, N, order="F"))
        down, X_down = plan_cost(U - step.reshape(4, N, order="F"))
        np.testing.assert_allclose(S[:, j], ((X_up - X_down) / (2 * delta)).ravel(order="F"),
                                   atol=1e-6 * np.abs(S).max())
        assert grad.ravel()[j] == pytest.approx((up - down) / (2 * delta),
                                                abs=1e-6 * np.abs(grad).max())
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12 * np.abs(H).max())
    assert np.linalg.eigvalsh(H).min() >= 0.9 * controller.regularization
