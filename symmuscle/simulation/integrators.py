"""Fixed-step implicit discretizations of a :class:`~symmuscle.dae.ImplicitDAE`.

Both integrators are Radau IIA collocation methods on the implicit residual
``F(xdot, x, z, u, p, t) = 0``:

* ``"backward_euler"``: 1 stage (order 1), ``F((x1 - x0)/h, x1, u, p1, t1) = 0``,
  ArtiSynth's default.  For an equilibrium muscle this is exactly ArtiSynth's
  update of the muscle length, ``lm_dot = (lm - lm_prev)/h``.
* ``"radau_iia"``: ``s`` stages (default 3, order ``2s - 1``), L-stable and
  stiffly accurate, so stiff parts (a 1e-5 kg junction particle, a muscle
  length whose rate drops out of its equation) are damped exactly as by
  backward Euler while smooth motion is integrated to high order (energy
  drift of an undamped oscillator ~ (omega h)^(2s)).

Stage ``i`` (time ``t0 + c_i h``) has unknown state ``X_i`` and rate
``Xdot_i = sum_j D_ij (X_j - x0) / h`` with ``D = A^-1``; the step ends at
``x1 = X_s``.  Inputs ``u`` are held at their ``t1`` values over the step;
parameters (points moved by Python controllers) are interpolated linearly
between their ``t0`` and ``t1`` values; symbolic prescribed motions are exact.

Each step is one Newton solve (``casadi.rootfinder("newton")``) of the stacked
stage residuals, compiled into a single ``casadi.Function``
``step(x0, t0, h, u, p0, p1) -> (x1, residual_norm)``.
"""

from __future__ import annotations

import math
import os
from typing import Callable

import casadi as ca
import numpy as np

from ..evaluation import Symbolic

INTEGRATORS = {"backward_euler": 1, "radau_iia": 3}
MAX_STAGES = 9


def radau_iia_tableau(stages: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``c`` and Butcher matrix ``A`` of the ``stages``-stage Radau IIA method."""
    c = np.array(ca.collocation_points(stages, "radau"), dtype=float)
    A = np.zeros((stages, stages))
    for j in range(stages):
        others = np.delete(c, j)
        basis = np.poly1d(np.poly(others) / np.prod(c[j] - others))
        integral = np.polyint(basis)
        A[:, j] = integral(c) - integral(0.0)
    return c, A


def check_integrator(integrator: str, stages: int | None = None) -> int:
    """The stage count for ``integrator`` (``ValueError`` for unknown names or counts)."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {sorted(INTEGRATORS)}, got {integrator!r}")
    if stages is None:
        return INTEGRATORS[integrator]
    if integrator == "backward_euler" and stages != 1:
        raise ValueError(f"stages must be 1 for backward_euler, got {stages!r}")
    if not isinstance(stages, int) or not 1 <= stages <= MAX_STAGES:
        raise ValueError(f"stages must be an integer in [1, {MAX_STAGES}], got {stages!r}")
    return stages


def residual_scale_terms(residual: ca.Function, x: ca.SX, z: ca.SX, u: ca.SX, p: ca.SX,
                         t: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The magnitudes behind each residual row's scale (see
    :func:`build_step_function`): ``|F(0, x)|``, the row without its rate
    terms (the forces, the velocities), and ``|dF/dxdot(0, x)|``."""
    rate = ca.SX.sym("rate", x.shape)
    with_rate = residual(rate, x, z, u, p, t)
    at_rest = ca.substitute(with_rate, rate, ca.DM.zeros(x.shape))
    rate_jacobian = ca.substitute(ca.jacobian(with_rate, rate), rate, ca.DM.zeros(x.shape))
    return ca.fabs(at_rest), ca.fabs(rate_jacobian)


def finite_norm(values: Symbolic) -> Symbolic:
    """``norm_inf(values)``, but NaN when any entry is NaN or infinite
    (``casadi.norm_inf`` skips NaN, which would let a NaN residual pass)."""
    return ca.if_else(ca.sumsqr(values) < math.inf, ca.norm_inf(values), ca.DM.nan())


def stage_functions(residual: ca.Function, n: int, nu: int, npar: int, stages: int
                    ) -> tuple[ca.Function, ca.Function]:
    """The stacked stage residuals of one ``stages``-stage Radau IIA step and
    their row scales (see :func:`build_step_function`):
    ``stage_residual(K, parameters)`` and ``stage_scale(parameters)``, with
    ``K`` the stage states stacked and ``parameters = (x0, t0, h, u, p0, p1)``."""
    c, A = radau_iia_tableau(stages)
    D = np.linalg.inv(A)
    x0, t0, h = ca.SX.sym("x0", n), ca.SX.sym("t0"), ca.SX.sym("h")
    u, p0, p1 = ca.SX.sym("u", nu), ca.SX.sym("p0", npar), ca.SX.sym("p1", npar)
    K = ca.SX.sym("K", n * stages)
    X = [K[i * n:(i + 1) * n] for i in range(stages)]
    z = ca.SX.zeros(0)
    rows, scales = [], []
    forces, rate_weights = residual_scale_terms(residual, x0, z, u, p1, t0 + h)
    rate_terms = ca.mtimes(rate_weights, 2 * ca.fabs(x0) / h)
    for i in range(stages):
        rate = sum(float(D[i, j]) * (X[j] - x0) for j in range(stages)) / h
        p = p0 + float(c[i]) * (p1 - p0)
        rows.append(residual(rate, X[i], z, u, p, t0 + float(c[i]) * h))
        scales.append(1 + forces + float(np.abs(D[i]).sum()) * rate_terms)
    parameters = ca.vertcat(x0, t0, h, u, p0, p1)
    return (ca.Function("stage_residual", [K, parameters], [ca.vertcat(*rows)]),
            ca.Function("stage_scale", [parameters], [ca.vertcat(*scales)]))


def point_jacobian_function(residual: ca.Function, n: int, nu: int, npar: int) -> ca.Function:
    """``point_jacobian(xdot, x, u, p, t) -> (dF/dxdot, dF/dx)`` of the
    residual (no algebraics)."""
    xdot, x = ca.SX.sym("xdot", n), ca.SX.sym("x", n)
    u, p, t = ca.SX.sym("u", nu), ca.SX.sym("p", npar), ca.SX.sym("t")
    F = residual(xdot, x, ca.SX.zeros(0), u, p, t)
    return ca.Function("point_jacobian", [xdot, x, u, p, t],
                       [ca.jacobian(F, xdot), ca.jacobian(F, x)],
                       ["xdot", "x", "u", "p", "t"], ["dF_dxdot", "dF_dx"])


def build_step_function(residual: ca.Function, n: int, nu: int, npar: int, stages: int = 1,
                        tol: float = 1e-10, max_iter: int = 50,
                        project: Callable[[ca.SX], ca.SX] | None = None,
                        name: str = "implicit_step", rootfinder: str = "newton") -> ca.Function:
    """One ``stages``-stage Radau IIA step (backward Euler for 1 stage) of the
    implicit residual ``residual(xdot, x, z, u, p, t)`` (no algebraics), solved
    by ``casadi.rootfinder(rootfinder)``: ``step(x0, t0, h, u, p0, p1) -> (x1,
    residual_norm)``.  ``project`` (a function of x) is applied to x1.

    The tolerance is relative to each row's scale, taken at the start state
    ``x0`` with the end-of-step inputs (one residual evaluation per step):
    row ``i`` of stage ``k`` is divided by
    ``s_i = 1 + |F_i(0, x0)| + sum_j |dF_i/dxdot_j| 2 |x0_j| w_k / h``
    with ``w_k = sum_m |D_km|`` (the Radau differentiation weights), i.e. one
    plus the magnitude of the row's rate-free terms (forces, velocities) plus
    that of its rate terms as floating point sees them (the operands of the
    difference quotient).  Rows of unit scale keep the absolute tolerance;
    a 1000 N force row may be off by 1000 tol N; at small ``h`` the rate
    terms' rounding (eps |x| / h) is covered.  Newton itself (with its line
    search) runs on the unscaled residual and stops at ``tol`` on it or when
    its step falls below 1e-14; ``residual_norm`` is the infinity norm of the
    scaled residual at the result, NaN if any residual entry is NaN or
    infinite: compare it with ``tol``.

    ``rootfinder="newton"`` (the simulator's) stops at the tolerance;
    ``"fast_newton"`` runs at most ``max_iter`` iterations and, unlike
    ``"newton"``, can be generated as C (the controllers use it)."""
    equations, row_scale = stage_functions(residual, n, nu, npar, stages)
    x0, t0, h = ca.SX.sym("x0", n), ca.SX.sym("t0"), ca.SX.sym("h")
    u, p0, p1 = ca.SX.sym("u", nu), ca.SX.sym("p0", npar), ca.SX.sym("p1", npar)
    options = {"abstol": tol, "abstolStep": 1e-14, "max_iter": max_iter}
    if rootfinder == "newton":
        options["error_on_fail"] = False
    solver = ca.rootfinder(f"{name}_newton", rootfinder, equations, options)
    names = ["x0", "t0", "h", "u", "p0", "p1"]
    mx = [ca.MX.sym(label, v.shape) for label, v in zip(names, (x0, t0, h, u, p0, p1))]
    mx_parameters = ca.vertcat(*mx)
    solution = solver(ca.repmat(mx[0], stages, 1), mx_parameters)
    # (a short-circuit if_else skipping the scales when the plain norm is within
    # tol would cost more than the scales: they are one residual evaluation)
    norm = finite_norm(equations(solution, mx_parameters) / row_scale(mx_parameters))
    x1 = solution[(stages - 1) * n:]
    if project is not None:
        x1 = project(x1)
    return ca.Function(name, mx, [x1, norm], names, ["x1", "residual_norm"])


#: Newton variants of :class:`Stepper` (see there)
NEWTON_METHODS = ("exact", "simplified")


class SimplifiedNewton:
    """Newton iterations on the stacked stage residuals of a Radau IIA step
    with the iteration matrix kept over iterations and steps: the stage
    Jacobian ``dF_i/dK_j = D_ij / h dF/dxdot(stage i) + delta_ij dF/dx(stage i)``
    is taken from the residual's Jacobian at each stage of the iterate where
    it is refreshed, and kept; it is refreshed when an iteration contracts the
    correction by less than :attr:`CONTRACTION` (or diverges, the iterate then
    being set back), and rebuilt from the kept Jacobians when ``h`` changes;
    not when the scaled residual (see :func:`build_step_function`) is already
    within ``tol``: a correction that no longer contracts there is rounding,
    and the step ends.  Each step starts from the previous step's collocation
    polynomial extrapolated to the new stage times (from ``x0`` at the first
    step).  The result is decided by the residual alone: the iterations stop,
    as CasADi's ``newton`` does, when the unscaled residual's infinity norm is
    within ``tol`` or the correction below ``1e-14``, at most ``max_iter``
    iterations per step.

    ``equations(K, parameters)`` and ``row_scale(parameters)`` are
    :func:`stage_functions`'; ``jacobian`` is :func:`point_jacobian_function`'s;
    ``project`` (a function of x, or ``None``) is applied to the result.
    :attr:`counts` holds the iterations and the residual (stacked stages)
    and Jacobian (one stage) evaluations.
    """

    #: the contraction factor |dK_k| / |dK_k-1| above which the Jacobian is refreshed
    CONTRACTION = 0.25

    def __init__(self, equations: ca.Function, row_scale: ca.Function, jacobian: ca.Function,
                 n: int, stages: int, tol: float, max_iter: int,
                 project: Callable | None = None):
        self.c, A = radau_iia_tableau(stages)
        self.D = np.linalg.inv(A)
        self.equations, self.row_scale, self.jacobian = equations, row_scale, jacobian
        self.n, self.stages, self.tol, self.max_iter = n, stages, tol, max_iter
        self.project = project
        self.reset()

    def reset(self) -> None:
        """Forget the kept Jacobian and zero :attr:`counts`."""
        self._blocks = None             # [(dF/dxdot, dF/dx) per stage] at the last refresh
        self._inverse, self._h = None, None
        self._last = None               # (t1, h, x0, K) of the last converged step
        self.counts = {"iterations": 0, "residuals": 0, "jacobians": 0}

    def _residual(self, K, parameters):
        self.counts["residuals"] += 1
        return np.asarray(self.equations(K, parameters)).reshape(-1)

    def _refresh(self, K, x0, t0, h, u, p0, p1):
        """The residual's Jacobians at the stages of ``K``."""
        X = K.reshape(self.stages, self.n)
        self._blocks = []
        for i, c in enumerate(self.c):
            rate = self.D[i] @ (X - x0) / h
            dxdot, dx = self.jacobian(rate, X[i], u, p0 + c * (p1 - p0), t0 + c * h)
            self._blocks.append((np.asarray(ca.densify(dxdot)), np.asarray(ca.densify(dx))))
        self.counts["jacobians"] += self.stages
        self._h = None

    def _iteration_matrix_inverse(self, h):
        if self._h != h:
            n = self.n
            matrix = np.zeros((n * self.stages, n * self.stages))
            for i, (dxdot, dx) in enumerate(self._blocks):
                rows = slice(i * n, (i + 1) * n)
                matrix[rows] = np.kron(self.D[i:i + 1] / h, dxdot)
                matrix[rows, rows] += dx
            self._inverse, self._h = np.linalg.inv(matrix), h
        return self._inverse

    def _guess(self, x0, t0, h):
        """The stage states' start: the last step's collocation polynomial
        (through its ``x0`` and stages) at this step's stage times, shifted to
        start at ``x0``; ``x0`` at every stage when this step does not follow it."""
        if self._last is None or abs(self._last[0] - t0) > 1e-9 * h:
            return np.tile(x0, self.stages)
        _, h_last, x_last, K_last = self._last
        nodes = np.concatenate([[0.0], self.c])
        values = np.vstack([x_last, K_last.reshape(self.stages, self.n)])
        targets = 1.0 + self.c * h / h_last
        weights = np.array([[np.prod([(tau - nodes[l]) / (nodes[m] - nodes[l])
                                      for l in range(len(nodes)) if l != m])
                             for m in range(len(nodes))] for tau in targets])
        guess = weights @ values
        return (guess + (x0 - values[-1])).reshape(-1)

    def __call__(self, x0, t0, h, u, p0, p1) -> tuple[np.ndarray, float]:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        t0, h = float(t0), float(h)
        parameters = np.concatenate([x0, [t0, h], np.ravel(u), np.ravel(p0), np.ravel(p1)])
        scale = np.asarray(self.row_scale(parameters)).reshape(-1)
        K = self._guess(x0, t0, h)
        F = self._residual(K, parameters)
        last_size = None                # |dK| of the last iteration
        fresh = False                   # the Jacobian was taken in this step
        for _ in range(self.max_iter):
            if not np.max(np.abs(F)) > self.tol:          # converged (NaN goes on)
                break
            if self._blocks is None:
                self._refresh(K, x0, t0, h, u, p0, p1)
                fresh = True
            try:
                dK = -self._iteration_matrix_inverse(h) @ F
            except np.linalg.LinAlgError:               # singular: the step fails
                break
            self.counts["iterations"] += 1
            size = np.max(np.abs(dK))
            candidate = K + dK
            F_candidate = self._residual(candidate, parameters)
            theta = size / last_size if last_size else 0.0
            diverged = not np.all(np.isfinite(F_candidate)) or theta >= 1
            if diverged and not fresh:
                self._refresh(K, x0, t0, h, u, p0, p1)     # set back, new Jacobian
                fresh, last_size = True, None
                continue
            last_size = size
            K, F = candidate, F_candidate
            if size <= 1e-14:
                break
            if theta > self.CONTRACTION:
                if np.max(np.abs(F / scale)) <= self.tol:        # rounding-limited
                    break
                self._refresh(K, x0, t0, h, u, p0, p1)
                fresh, last_size = True, None
        norm = float(finite_norm(ca.DM(F / scale)))
        self._last = (t0 + h, h, x0, K) if norm <= self.tol else None
        x1 = K[(self.stages - 1) * self.n:]
        if self.project is not None:
            x1 = np.asarray(self.project(x1)).reshape(-1)
        return x1, norm


class Stepper:
    """One implicit step of ``dae``.

    ``Stepper(dae, integrator="backward_euler", stages=None, tol=1e-10,
    max_iter=50, newton="exact", compiled=False, cache_dir=None)``; ``tol``
    bounds the infinity norm of the stacked stage residuals, each row
    divided by its scale (one plus the magnitude of its terms: forces for
    force rows, velocities for kinematic rows, normalized forces for muscle
    rows; see :func:`build_step_function`).

    ``newton="exact"``: each step is one CasADi function (:attr:`function`,
    CasADi's ``newton`` rootfinder, the stage Jacobian at every iteration),
    batched into ``mapaccum`` calls by the simulator.  ``newton="simplified"``:
    :class:`SimplifiedNewton`, in Python, on the stage residuals and the
    residual's Jacobians at the stages, kept over iterations and steps (:attr:`function` is
    ``None``); for models whose Jacobian costs many residual evaluations.
    ``compiled=True`` (simplified Newton only) generates those functions as
    C, compiled and cached by :func:`symmuscle.compiled.compiled_functions`
    in ``cache_dir`` (default ``$SYMMUSCLE_CACHE_DIR``, see
    :func:`symmuscle.compiled.default_cache_dir`): the first build of a model
    compiles (minutes for a large one), later ones load the library.
    """

    def __init__(self, dae, integrator="backward_euler", stages=None, tol=1e-10, max_iter=50,
                 newton="exact", compiled=False, cache_dir=None):
        self.integrator = integrator
        self.stages = check_integrator(integrator, stages)
        if not (isinstance(tol, (int, float)) and tol > 0 and math.isfinite(tol)):
            raise ValueError(f"tol must be in (0, inf), got {tol!r}")
        if not (isinstance(max_iter, int) and max_iter >= 1):
            raise ValueError(f"max_iter must be an integer in [1, inf), got {max_iter!r}")
        if newton not in NEWTON_METHODS:
            raise ValueError(f"newton must be one of {list(NEWTON_METHODS)}, got {newton!r}")
        if not isinstance(compiled, bool):
            raise ValueError(f"compiled must be True or False, got {compiled!r}")
        if compiled and newton == "exact":
            raise ValueError("compiled=True needs newton='simplified' (CasADi's newton "
                             "rootfinder of newton='exact' cannot be generated as C)")
        if cache_dir is not None and not isinstance(cache_dir, (str, os.PathLike)):
            raise ValueError(f"cache_dir must be a directory path or None, got {cache_dir!r}")
        self.tol, self.max_iter = float(tol), max_iter
        self.newton, self.compiled, self.dae = newton, compiled, dae
        self.function, self._simplified = None, None
        self.rescued_steps = 0
        if newton == "exact":
            self.function = self._build()
        else:
            self._simplified = self._build_simplified(cache_dir)

    def _build(self) -> ca.Function:
        dae = self.dae
        return build_step_function(dae.residual_function(), dae.states.size, dae.inputs.size,
                                   dae.parameters.size, self.stages, self.tol, self.max_iter,
                                   project=dae.projection_function(),
                                   name=f"{dae.name}_{self.integrator}{self.stages}_step")

    def _build_simplified(self, cache_dir) -> SimplifiedNewton:
        dae = self.dae
        n, nu, npar = dae.states.size, dae.inputs.size, dae.parameters.size
        residual = dae.residual_function()
        equations, row_scale = stage_functions(residual, n, nu, npar, self.stages)
        jacobian = point_jacobian_function(residual, n, nu, npar)
        if self.compiled:
            equations, row_scale, jacobian = self._compile(
                (equations, row_scale, jacobian), cache_dir)
        return SimplifiedNewton(equations, row_scale, jacobian, n, self.stages, self.tol,
                                self.max_iter, dae.projection_function())

    def _compile(self, functions, cache_dir):
        """``functions`` as compiled C, checked at the model's initial state."""
        from ..compiled import compiled_functions

        dae = self.dae
        x0, u, p = dae.x0, dae.read_inputs(), dae.read_parameters()
        h = 1e-3
        parameters = np.concatenate([x0, [0.0, h], u, p, p])
        points = [[np.tile(x0, self.stages), parameters], [parameters],
                  [np.zeros(x0.size), x0, u, p, h]]
        key = "\n".join(function.serialize() for function in functions)
        return compiled_functions([f.name() for f in functions], lambda: functions, key,
                                  cache_dir=cache_dir, prefix=f"{dae.name}_step",
                                  check_points=points)

    def reset(self) -> None:
        """Forget what the simplified Newton kept (its Jacobian), for a new run."""
        if self._simplified is not None:
            self._simplified.reset()
        self.rescued_steps = 0

    @property
    def counts(self) -> dict:
        """The simplified Newton's iteration and evaluation counts (exact Newton:
        the steps it did not converge in and the simplified Newton solved,
        ``rescued_steps``)."""
        if self.newton == "exact":
            return {"rescued_steps": self.rescued_steps}
        return dict(self._simplified.counts)

    def rescue(self, x0: np.ndarray, t0: float, h: float, u: np.ndarray, p0: np.ndarray,
               p1: np.ndarray) -> tuple[np.ndarray, float]:
        """The step again, by the simplified Newton, after exact Newton did not
        converge in it (``newton="exact"`` only; built on first use).

        Exact Newton can cycle where the residual has a kink: a path over a
        wrap surface without a quadrant changes sides where its straight line
        crosses the axis, and its moment arm jumps there.  A Jacobian kept
        over the iterations contracts through such a point instead."""
        if self.newton != "exact":
            raise RuntimeError("rescue is for newton='exact' steps")
        if self._simplified is None:
            self._simplified = self._build_simplified(None)
        self.rescued_steps += 1
        return self._simplified(x0, t0, h, u, p0, p1)

    def __call__(self, x0, t0, h, u, p0, p1):
        if self.newton == "simplified":
            return self._simplified(x0, t0, h, u, p0, p1)
        x1, norm = self.function(x0, t0, h, u, p0, p1)
        return np.asarray(x1).reshape(-1), float(norm)

    def converged(self, x1: np.ndarray, norm: float) -> bool:
        """Whether a step ended within the tolerance at a finite state."""
        return math.isfinite(norm) and norm <= self.tol and bool(np.all(np.isfinite(x1)))
