"""Model-predictive controller: a short-horizon tracking problem solved by SQP.

Over ``N`` backward-Euler steps of length ``h`` from the current state
``x0`` at time ``t``, find excitations ``u_0 .. u_{N-1}`` in [0, 1] and states
``x_1 .. x_N`` that minimize

    1/2 sum_k sum_i w_i |p_i(x_k) - r_i(t + k h)|^2 / s^2
    + 1/2 lambda sum_k |u_k|^2 + 1/2 mu sum_k |u_k - u_{k-1}|^2

subject to the model's backward-Euler equations
(:func:`~symmuscle.controllers.discretization.backward_euler_residual`)
between consecutive states (direct transcription: the states are decision
variables, so no Newton solve sits inside the problem).  ``p_i`` are the
target points' positions, ``u_{-1}`` the excitations applied last.  The first
excitation ``u_0`` is applied.

Both solvers run the same SQP: a Gauss-Newton Hessian (the Hessian of the
objective, which is convex; the curvature of the dynamics is left out), full
steps (no line search: warm-started from the previous plan, shifted by one
step, the iteration starts close to the solution, and the merit-function line
search was seen to stall on the strongly curved muscle force-length curves)
and at most ``iterations`` iterations; they differ in how the QP of each
iteration is solved.

* ``solver="condensed"`` (default): the states are eliminated from each QP by
  the linearized dynamics (:mod:`~symmuscle.controllers.condensing`), which
  leaves a dense QP in the N n_u excitations with box bounds, solved by a
  primal active-set method (:mod:`~symmuscle.controllers.box_qp`) warm-started
  from the current excitations.  The iteration stops when the dynamics are
  violated by at most ``TOL_PR`` and the projected gradient of the condensed
  objective is at most ``TOL_DU``.  Every part is SX code with a fixed amount
  of work, and the iterations are ``casadi.Function.if_else`` switches, so
  that a converged solve skips the remaining ones, in Python and in C.
* ``solver="sqpmethod"``: CasADi's ``sqpmethod`` with the code-generable
  sparse QP solver ``qrqp`` on the full transcription (the same QPs with the
  states kept; the same tolerance values on its own measures), which takes
  about 14 times as many machine instructions per solve of the demo model's
  MPC (``benchmarks/bench_controllers.py``).

The solve is one ``casadi.Function`` ``mpc(x, t, u_prev, target, u_guess,
x_guess) -> (excitation, u_plan, x_plan, cost, infeasibility, stationarity)``
with ``target`` the 3 n_targets x N matrix of r_i(t + k h), k = 1..N, the
guesses and the plans (n_u x N and n_x x N; :func:`shifted_plan` turns a plan
into the next step's guess), ``infeasibility`` the largest violation of the
dynamics and ``stationarity`` the infinity norm of the projected gradient of
the condensed objective in the excitations (0 at a first-order optimal plan),
both at the returned plan (what the Python controller checks).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..evaluation import guarded_function
from .base import ControllerError, check_count, check_positive
from .box_qp import box_qp, projected_gradient
from .condensing import condense
from .discretization import backward_euler_residual
from .tracking import QRQP_OPTIONS, TargetController

#: Default horizon (steps) and SQP iteration limit.
HORIZON, ITERATIONS = 8, 10
#: The SQP's convergence tolerances: the largest violation of the dynamics
#: and (condensed solver) the projected gradient in the excitations.
TOL_PR, TOL_DU = 1e-10, 1e-10
#: The solvers of the NLP: the SQP on condensed box QPs, or CasADi's sqpmethod.
SOLVERS = ("condensed", "sqpmethod")


def shifted_plan(u_plan: np.ndarray, x_plan: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The warm start of the next step from a plan: shifted by one step, the
    last excitation repeated and the last state extrapolated linearly (so the
    new last step is nearly consistent with the dynamics)."""
    u_next = np.column_stack([u_plan[:, 1:], u_plan[:, -1:]])
    if x_plan.shape[1] == 1:
        return u_next, x_plan.copy()
    last = 2 * x_plan[:, -1:] - x_plan[:, -2:-1]
    return u_next, np.column_stack([x_plan[:, 1:], last])


class MPCController(TargetController):
    """Short-horizon model-predictive tracking of target points (module doc).

    ``MPCController(model, targets, h=0.01, horizon=8, iterations=10,
    weights=None, length_scale=0.01, regularization=1e-3, smoothing=0.0,
    tolerance=1e-6, sqp_options=None, name=None, solver="condensed",
    optimality_tolerance=None)``: ``targets``, ``weights`` and the scales as in
    :class:`~symmuscle.controllers.tracking.TargetController`; ``solver`` one of
    :data:`SOLVERS` (module documentation).  :meth:`apply` raises
    :class:`ControllerError` when the returned plan violates the dynamics by
    more than ``tolerance``, or its stationarity exceeds
    ``optimality_tolerance`` (``None``: never).  The
    first solve (and the first after :meth:`reset`) starts from
    :meth:`initial_guess`, the others from the previous plan shifted by one
    step.  ``sqp_options`` are passed on to ``sqpmethod`` (they override the
    defaults described above; ``solver="sqpmethod"`` only).
    """

    def __init__(self, model, targets, h=0.01, horizon=HORIZON, iterations=ITERATIONS,
                 weights=None, length_scale=0.01, regularization=1e-3, smoothing=0.0,
                 tolerance=1e-6, sqp_options=None, name=None, solver="condensed",
                 optimality_tolerance=None):
        horizon = check_count("horizon", horizon)
        iterations = check_count("iterations", iterations)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {list(SOLVERS)}, got {solver!r}")
        if sqp_options and solver != "sqpmethod":
            raise ValueError(f"sqp_options apply to solver='sqpmethod' only, got "
                             f"solver={solver!r}")
        super().__init__(model, targets, h, weights, length_scale, regularization, smoothing,
                         name or "mpc")
        self.horizon, self.iterations, self.solver = horizon, iterations, solver
        self.sqp_options = dict(sqp_options or {})
        self.tolerance = None if tolerance is None else check_positive("tolerance", tolerance)
        self.optimality_tolerance = None if optimality_tolerance is None else check_positive(
            "optimality_tolerance", optimality_tolerance)
        self._stages = self._stage_functions()
        self.function = self._build()
        self.evaluator = self.function
        self._guess = None

    # -- the NLP -------------------------------------------------------------------
    def _stage_functions(self):
        """One step of the horizon as SX functions (called N times through ``map``):
        the dynamics ``(x_prev, x, u, t1) -> (rows, d rows/d x_prev, d rows/d x,
        d rows/d u)`` (explicit Jacobians generate much less C than AD through
        the map), the least-squares residual ``(x, u, u_prev, target, t1) -> r``
        whose squared norm / 2 is the step's cost, and the residual with its
        Jacobians in x, u and u_prev."""
        dae, h = self.dae, self.h
        n, nu, nt = dae.states.size, dae.inputs.size, 3 * len(self.target_names)
        x_prev, x, u = ca.SX.sym("x_prev", n), ca.SX.sym("x", n), ca.SX.sym("u", nu)
        u_prev, target, t1 = ca.SX.sym("u_prev", nu), ca.SX.sym("target", nt), ca.SX.sym("t1")
        p = ca.DM(self.parameters)
        rows = backward_euler_residual(dae, x_prev, x, u, p, t1, h)
        dynamics = ca.Function("mpc_dynamics", [x_prev, x, u, t1], [
            rows, ca.jacobian(rows, x_prev), ca.jacobian(rows, x), ca.jacobian(rows, u)])
        sqrt_w = ca.DM(np.sqrt(np.repeat(self.weights, 3))) / self.length_scale
        error = self.positions(x, u, p, t1) - target
        r = ca.vertcat(sqrt_w * error, np.sqrt(self.regularization) * u,
                       np.sqrt(self.smoothing) * (u - u_prev))
        stage_in = [x, u, u_prev, target, t1]
        residual = ca.Function("mpc_residual", stage_in, [r])
        linearized = ca.Function("mpc_residual_linearized", stage_in, [
            r, ca.jacobian(r, x), ca.jacobian(r, u), ca.jacobian(r, u_prev)])
        return dynamics, residual, linearized

    def _symbols(self):
        """MX symbols of the plan (U n_u x N, X n x N) and of the problem data
        (x0, t, u_prev, target 3 n_targets x N)."""
        dae, N = self.dae, self.horizon
        n, nu, nt = dae.states.size, dae.inputs.size, 3 * len(self.target_names)
        plan = [ca.MX.sym("U", nu, N), ca.MX.sym("X", n, N)]
        data = [ca.MX.sym("x", n), ca.MX.sym("t"), ca.MX.sym("u_prev", nu),
                ca.MX.sym("target", nt, N)]
        return plan, data

    def _stage_arguments(self, U, X, x0, t, u_prev):
        """The stages' previous states, previous excitations and end times."""
        N, h = self.horizon, self.h
        return (ca.horzcat(x0, X[:, :N - 1]), ca.horzcat(u_prev, U[:, :N - 1]),
                t + h * ca.DM(np.arange(1, N + 1)).T)

    def _transcription(self):
        """The NLP in MX: decision variables w (interleaved u_0, x_1, u_1, x_2,
        ...), parameters P = (x0, t, u_prev, vec(target)), the least-squares
        residuals r, the dynamics constraints g and their Jacobian dg/dw."""
        dae, N = self.dae, self.horizon
        n, nu, nt = dae.states.size, dae.inputs.size, 3 * len(self.target_names)
        dynamics, residual, _ = self._stages
        w = ca.MX.sym("w", (nu + n) * N)
        P = ca.MX.sym("P", n + 1 + nu + nt * N)
        plan = ca.reshape(w, nu + n, N)
        U, X = plan[:nu, :], plan[nu:, :]
        x0, t, u_prev = P[:n], P[n], P[n + 1:n + 1 + nu]
        target = ca.reshape(P[n + 1 + nu:], nt, N)
        X_prev, U_prev, T1 = self._stage_arguments(U, X, x0, t, u_prev)
        rows, d_prev, d_x, d_u = dynamics.map(N)(X_prev, X, U, T1)
        r = ca.vec(residual.map(N)(X, U, U_prev, target, T1))
        # dg/dw from the stage Jacobians: the Jacobian of sum_k D_k v_k in a dummy v
        v = ca.MX.sym("v", w.shape)
        v_plan = ca.reshape(v, nu + n, N)
        linear = []
        for k in range(N):
            block = ca.mtimes(d_x[:, k * n:(k + 1) * n], v_plan[nu:, k]) + ca.mtimes(
                d_u[:, k * nu:(k + 1) * nu], v_plan[:nu, k])
            if k > 0:
                block += ca.mtimes(d_prev[:, k * n:(k + 1) * n], v_plan[nu:, k - 1])
            linear.append(block)
        jac_g = ca.jacobian(ca.vertcat(*linear), v)
        return w, P, r, ca.vec(rows), jac_g

    def _linearization(self) -> ca.Function:
        """``(U, X, x, t, u_prev, target) -> (a, S, H, grad, cost, infeasibility,
        stationarity)``: the condensed Gauss-Newton QP at the plan
        (:func:`~symmuscle.controllers.condensing.condense`), the cost, the
        largest violation of the dynamics and the infinity norm of the projected
        gradient ``U - clip(U - grad, 0, 1)`` (0 at a stationary point)."""
        dae, N = self.dae, self.horizon
        n, nu = dae.states.size, dae.inputs.size
        dynamics, _, residual = (f.map(N) for f in self._stages)
        (U, X), data = self._symbols()
        X_prev, U_prev, T1 = self._stage_arguments(U, X, *data[:3])
        c, A, B, C = dynamics(X_prev, X, U, T1)
        r, Rx, Ru, Rp = residual(X, U, U_prev, data[3], T1)
        condensing = condense([dynamics.sparsity_out(i) for i in range(4)],
                              [residual.sparsity_out(i) for i in range(4)], n, nu, N)
        a, S, H, grad = condensing(c, A, B, C, r, Rx, Ru, Rp)
        stationarity = projected_gradient(ca.vec(U), grad, 0, 1)
        return ca.Function("mpc_linearization", [U, X] + data,
                           [a, S, H, grad, 0.5 * ca.sumsqr(r), ca.norm_inf(c), stationarity])

    def _build(self) -> ca.Function:
        (U, X), data = self._symbols()
        u_guess, x_guess = ca.MX.sym("u_guess", U.shape), ca.MX.sym("x_guess", X.shape)
        start = [ca.fmin(ca.fmax(u_guess, 0), 1), x_guess]
        linearization = self._linearization()
        if self.solver == "sqpmethod":
            U, X, cost, infeasibility = self._sqpmethod(*start, *data)
            stationarity = linearization(U, X, *data)[6]
        else:
            U, X, cost, infeasibility, stationarity = self._condensed_sqp(
                linearization, *start, *data)
        u_plan = ca.fmin(ca.fmax(U, 0), 1)
        return guarded_function(
            f"{self.dae.name}_mpc", data + [u_guess, x_guess],
            [u_plan[:, 0], u_plan, X, cost, infeasibility, stationarity],
            ["x", "t", "u_prev", "target", "u_guess", "x_guess"],
            ["excitation", "u_plan", "x_plan", "cost", "infeasibility", "stationarity"])

    def _qp_step(self, linearization: ca.Function) -> ca.Function:
        """``(converged, U, X, a, S, H, grad) -> (U, X)``: the plan after the
        condensed QP's step (the box QP warm-started from U, the states by the
        linearized dynamics), or the plan itself when ``converged``."""
        n, N = self.dae.states.size, self.horizon
        (U, X), _ = self._symbols()
        a, S = ca.MX.sym("a", n, N), ca.MX.sym("S", linearization.sparsity_out(1))
        H, grad = ca.MX.sym("H", linearization.sparsity_out(2)), ca.MX.sym("grad", U.numel())
        qp = box_qp(U.numel(), name="mpc_box_qp")
        u = ca.vec(U)
        u_next = qp(H, grad - H @ u, 0, 1, u)[0]
        X_next = X + a + ca.reshape(S @ (u_next - u), n, N)
        step_in = [U, X, a, S, H, grad]
        step = ca.Function("mpc_qp_step", step_in, [ca.reshape(u_next, U.shape), X_next])
        keep = ca.Function("mpc_keep_plan", step_in, [U, X])
        return ca.Function.if_else("mpc_step_unless_converged", keep, step)

    def _condensed_sqp(self, linearization, U, X, *data):
        """The SQP on the condensed QPs (module documentation) from the plan
        (U, X): returns the plan, its cost, infeasibility and stationarity.
        The iterations carry (U, X, done, cost, infeasibility, stationarity)."""
        (U_s, X_s), data_s = self._symbols()
        a, S, H, grad, cost, infeasibility, stationarity = linearization(U_s, X_s, *data_s)
        converged = ca.logic_and(infeasibility <= TOL_PR, stationarity <= TOL_DU)
        plan = list(self._qp_step(linearization)(converged, U_s, X_s, a, S, H, grad))
        measures = [ca.MX.sym(label) for label in ("cost", "infeasibility", "stationarity")]
        state = [U_s, X_s, ca.MX.sym("done")] + measures
        iteration = ca.Function("mpc_sqp_iteration", state + data_s,
                                plan + [converged, cost, infeasibility, stationarity])
        keep = ca.Function("mpc_converged", state + data_s, state)
        iterate = ca.Function.if_else("mpc_sqp_step", keep, iteration)
        # after the last iteration: measure the plan unless the last iteration converged
        measure = ca.Function("mpc_measure", state + data_s,
                              linearization(U_s, X_s, *data_s)[4:])
        keep_measures = ca.Function("mpc_keep_measures", state + data_s, measures)
        final = ca.Function.if_else("mpc_final_measures", keep_measures, measure)

        values = [U, X, ca.MX(0), ca.MX(0), ca.MX(0), ca.MX(0)]
        for _ in range(self.iterations):
            values = iterate(values[2], *values, *data)
        return (values[0], values[1], *final(values[2], *values, *data))

    def _sqpmethod(self, U, X, x0, t, u_prev, target):
        """CasADi's ``sqpmethod`` with ``qrqp`` on the direct transcription (the
        module documentation) from the plan (U, X): the plan, its cost and
        infeasibility."""
        dae, N = self.dae, self.horizon
        n, nu = dae.states.size, dae.inputs.size
        w, P, r, g, jac_g = self._transcription()
        f = 0.5 * ca.sumsqr(r)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        Jr = ca.jacobian(r, w)
        gauss_newton = ca.Function("mpc_gauss_newton", [w, P, lam_f, lam_g],
                                   [lam_f * (Jr.T @ Jr)], ["x", "p", "lam_f", "lam_g"],
                                   ["hess_gamma_x_x"])
        jac_fg = ca.Function("mpc_jac_fg", [w, P], [f, ca.densify(Jr.T @ r), g, jac_g],
                             ["x", "p"], ["f", "grad_f_x", "g", "jac_g_x"])
        options = {
            "qpsol": "qrqp", "qpsol_options": QRQP_OPTIONS, "hess_lag": gauss_newton,
            "jac_fg": jac_fg, "calc_lam_p": False, "max_iter_ls": 0,
            "max_iter": self.iterations, "tol_pr": TOL_PR, "tol_du": TOL_DU,
            "print_header": False, "print_iteration": False, "print_status": False,
            "print_time": False, "error_on_fail": False}
        options.update(self.sqp_options)
        if options.get("hess_lag") is None:
            options.pop("hess_lag")
        solver = ca.nlpsol("mpc_sqp", "sqpmethod", {"x": w, "p": P, "f": f, "g": g}, options)
        is_u = np.tile(np.r_[np.ones(nu), np.zeros(n)] > 0, N)
        solution = solver(x0=ca.vec(ca.vertcat(U, X)),
                          p=ca.vertcat(x0, t, u_prev, ca.vec(target)),
                          lbx=np.where(is_u, 0.0, -np.inf), ubx=np.where(is_u, 1.0, np.inf),
                          lbg=0, ubg=0)
        plan = ca.reshape(solution["x"], nu + n, N)
        return plan[:nu, :], plan[nu:, :], solution["f"], ca.norm_inf(solution["g"])

    # -- the controller protocol ---------------------------------------------------------
    def horizon_targets(self, t: float) -> np.ndarray:
        """The (3 n_targets, N) matrix of target positions at t + k h, k = 1..N."""
        return np.column_stack([self.target(t + k * self.h)
                                for k in range(1, self.horizon + 1)])

    def initial_guess(self, x: np.ndarray, t: float, u_prev: np.ndarray) -> tuple:
        """A cold start: the plan that holds ``u_prev``, simulated with
        :attr:`step` (the code-generable backward-Euler step)."""
        u_guess = np.tile(np.asarray(u_prev, dtype=float)[:, None], (1, self.horizon))
        states, state = [], np.asarray(x, dtype=float)
        for k in range(self.horizon):
            state = np.asarray(self.step(state, t + k * self.h, self.h, u_prev,
                                         self.parameters, self.parameters)[0]).ravel()
            states.append(state)
        return u_guess, np.column_stack(states)

    def reset(self) -> None:
        """Forget the warm start (the next solve starts from the current state)."""
        self._guess = None

    def inputs(self, x: np.ndarray, t0: float, t1: float) -> list:
        """``[x, t0, previous excitations, horizon targets, excitation and state
        guesses]`` (the shifted last plan, or a fresh guess)."""
        u_prev = self.previous_excitations()
        u_guess, x_guess = self.initial_guess(x, t0, u_prev) if self._guess is None \
            else self._guess
        return [x, t0, u_prev, self.horizon_targets(t0), u_guess, x_guess]

    def check(self, t0: float, outputs: list) -> None:
        """Raise :class:`ControllerError` (and drop the warm start) when the plan
        violates the dynamics or is not optimal beyond the tolerances."""
        infeasibility, stationarity = float(outputs[4][0]), float(outputs[5][0])
        problem = None
        if self.tolerance is not None and not (np.isfinite(infeasibility)
                                               and infeasibility <= self.tolerance):
            problem = (f"the plan violates the dynamics by {infeasibility:.3g} > tolerance "
                       f"{self.tolerance:.3g}")
        elif self.optimality_tolerance is not None and not (
                np.isfinite(stationarity) and stationarity <= self.optimality_tolerance):
            problem = (f"the plan is not optimal: projected gradient {stationarity:.3g} > "
                       f"optimality_tolerance {self.optimality_tolerance:.3g}")
        if problem is not None:
            self._guess = None
            raise ControllerError(f"MPC at t = {t0:.6g}: {problem} after at most "
                                  f"{self.iterations} SQP iterations", t0,
                                  self.output_dict(outputs))

    def record(self, t1: float, outputs: list) -> dict:
        """Keep the shifted plan as the next warm start; record cost,
        infeasibility and stationarity."""
        nu, n, N = self.dae.inputs.size, self.dae.states.size, self.horizon
        u_plan, x_plan = np.reshape(outputs[1], (nu, N)), np.reshape(outputs[2], (n, N))
        self._guess = shifted_plan(u_plan, x_plan)   # warm start of the next step
        return {"cost": float(outputs[3][0]), "infeasibility": float(outputs[4][0]),
                "stationarity": float(outputs[5][0])}
