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
    equations = ca.Function("stage_residual", [K, parameters], [ca.vertcat(*rows)])
    row_scale = ca.Function("stage_scale", [parameters], [ca.vertcat(*scales)])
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


class Stepper:
    """One implicit step of ``dae`` as a compiled CasADi function.

    ``Stepper(dae, integrator="backward_euler", stages=None, tol=1e-10, max_iter=50)``;
    ``tol`` bounds the infinity norm of the stacked stage residuals, each row
    divided by its scale (one plus the magnitude of its terms: forces for
    force rows, velocities for kinematic rows, normalized forces for muscle
    rows; see :func:`build_step_function`).
    """

    def __init__(self, dae, integrator="backward_euler", stages=None, tol=1e-10, max_iter=50):
        self.integrator = integrator
        self.stages = check_integrator(integrator, stages)
        if not (isinstance(tol, (int, float)) and tol > 0 and math.isfinite(tol)):
            raise ValueError(f"tol must be in (0, inf), got {tol!r}")
        if not (isinstance(max_iter, int) and max_iter >= 1):
            raise ValueError(f"max_iter must be an integer in [1, inf), got {max_iter!r}")
        self.tol, self.max_iter = float(tol), max_iter
        self.dae = dae
        self.function = self._build()

    def _build(self) -> ca.Function:
        dae = self.dae
        return build_step_function(dae.residual_function(), dae.states.size, dae.inputs.size,
                                   dae.parameters.size, self.stages, self.tol, self.max_iter,
                                   project=dae.projection_function(),
                                   name=f"{dae.name}_{self.integrator}{self.stages}_step")

    def __call__(self, x0, t0, h, u, p0, p1):
        x1, norm = self.function(x0, t0, h, u, p0, p1)
        return np.asarray(x1).reshape(-1), float(norm)
