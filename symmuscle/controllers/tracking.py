"""Tracking controller: each step, the excitations in [0, 1] that best make
target points follow their trajectories (in the spirit of ArtiSynth's
``TrackingController``).

At the start of a step ``[t, t + h]`` the controller linearizes the model's
one-step map (the backward-Euler step,
:func:`~symmuscle.controllers.discretization.backward_euler_step`) about
the previous excitations ``u_prev`` by automatic differentiation,

    p(u) ~ p0 + J (u - u_prev),    p0 = p(u_prev),  J = dp/du,

where ``p`` stacks the positions of the target points at ``t + h``, and
solves the small convex QP

    min_u  1/2 sum_i w_i |p_i(u) - r_i(t + h)|^2 / s^2
           + 1/2 lambda |u|^2 + 1/2 mu |u - u_prev|^2,    0 <= u <= 1,

with CasADi's code-generable active-set solver ``qrqp``.  ``s`` (``length_scale``)
sets the unit of the tracking error, ``lambda`` (``regularization``) keeps
redundant muscles from co-contracting, ``mu`` (``smoothing``) damps changes.

Everything is one ``casadi.Function``
``tracking(x, t, u_prev, target) -> (excitation, predicted, qp_residual)``:
``target`` stacks the 3-vectors r_i(t + h); ``predicted`` is p0 + J(u - u_prev);
``qp_residual`` is the infinity norm of the projected-gradient residual
``u - clip(u - (H u + g), 0, 1)`` of the QP at the returned ``u`` (0 at its
solution), which the Python controller checks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..evaluation import guarded_function
from .base import (ControllerError, ModelController, check_finite, check_nonnegative,
                   check_positive)
from .discretization import backward_euler_step

if TYPE_CHECKING:
    from ..dae import ImplicitDAE

#: Options of qrqp (quiet, and no exception: the residual output reports failure).
QRQP_OPTIONS = {"print_iter": False, "print_header": False, "print_info": False,
                "error_on_fail": False}


def target_positions(dae: ImplicitDAE, names: list[str]) -> ca.Function:
    """``(x, u, p, t) -> positions``: the stacked positions of the points
    ``names`` (ValueError naming the model's points if one is unknown)."""
    expressions = dae.outputs
    points = sorted(k[:-len(".position")] for k in expressions if k.endswith(".position"))
    for name in names:
        if name not in points:
            raise ValueError(f"target {name!r} is not a point of model {dae.name!r}; points "
                             f"are {points}")
    positions = ca.vertcat(*[expressions[f"{name}.position"] for name in names])
    return ca.Function("target_positions", [dae.x, dae.u, dae.p, dae.t], [positions],
                       ["x", "u", "p", "t"], ["positions"])


class TargetController(ModelController):
    """Base of :class:`TrackingController` and the MPC controller: target points
    with trajectories, their weights, the scales of the tracking cost, and the
    model's code-generable backward-Euler step :attr:`step`.

    ``targets`` maps point names (particles, frame markers) to trajectories,
    functions of time returning 3 numbers; ``weights`` maps the same names to
    weights (default 1); ``length_scale`` is the unit of the tracking error;
    ``regularization`` and ``smoothing`` weigh |u|^2 and |u - u_prev|^2.
    """

    def __init__(self, model, targets, h, weights, length_scale, regularization, smoothing,
                 name):
        super().__init__(model, h, name)
        if not targets:
            raise ValueError("targets must name at least one point")
        self.targets = dict(targets)
        self.target_names = list(self.targets)
        self.positions = target_positions(self.dae, self.target_names)
        weights = dict(weights or {})
        unknown = set(weights) - set(self.target_names)
        if unknown:
            raise ValueError(f"weights name points that are not targets: {sorted(unknown)}")
        self.weights = np.array([check_nonnegative(f"weights[{n!r}]", weights.get(n, 1.0))
                                 for n in self.target_names])
        self.length_scale = check_positive("length_scale", length_scale)
        self.regularization = check_nonnegative("regularization", regularization)
        self.smoothing = check_nonnegative("smoothing", smoothing)
        if self.regularization + self.smoothing == 0:
            raise ValueError("regularization + smoothing must be in (0, inf) so that the QP is "
                             "strictly convex")
        self.step = backward_euler_step(self.dae)

    def target(self, t: float) -> np.ndarray:
        """The stacked target positions at time ``t``."""
        return check_finite(f"targets {self.target_names} at t = {t!r}", np.concatenate(
            [np.asarray(self.targets[n](t), dtype=float).reshape(3) for n in self.target_names]))

    def previous_excitations(self) -> np.ndarray:
        """The muscles' current excitations (the last step's output)."""
        return np.array([float(m.get_excitation()) for m in self.muscles])


class TrackingController(TargetController):
    """One-step QP tracking of target points (see the module documentation).

    ``TrackingController(model, targets, h=0.01, weights=None,
    length_scale=0.01, regularization=1e-3, smoothing=0.0, tolerance=1e-8)``
    (the options as in :class:`TargetController`).  :meth:`apply` raises
    :class:`ControllerError` when the QP residual exceeds ``tolerance``.
    :attr:`step` is the backward-Euler step the controller linearizes.
    """

    def __init__(self, model, targets, h=0.01, weights=None, length_scale=0.01,
                 regularization=1e-3, smoothing=0.0, tolerance=1e-8, name=None):
        super().__init__(model, targets, h, weights, length_scale, regularization, smoothing,
                         name or "tracking")
        self.tolerance = check_positive("tolerance", tolerance)
        self.function = self._build()
        self.evaluator = self.function

    def _predictions(self):
        """Function (x, t, u) -> (p, dp/du): target positions at t + h after one step."""
        dae, step = self.dae, self.step
        x, t, u = ca.MX.sym("x", dae.states.size), ca.MX.sym("t"), ca.MX.sym("u",
                                                                              dae.inputs.size)
        p = ca.DM(self.parameters)
        x1 = step(x, t, self.h, u, p, p)[0]
        positions = self.positions(x1, u, p, t + self.h)
        return ca.Function("predictions", [x, t, u], [positions, ca.jacobian(positions, u)])

    def _build(self) -> ca.Function:
        dae = self.dae
        nu, nt = dae.inputs.size, 3 * len(self.target_names)
        x, t = ca.MX.sym("x", dae.states.size), ca.MX.sym("t")
        u_prev, target = ca.MX.sym("u_prev", nu), ca.MX.sym("target", nt)
        p0, J = self._predictions()(x, t, u_prev)
        w = ca.DM(np.repeat(self.weights, 3)) / self.length_scale ** 2
        WJ = ca.diag(w) @ J
        H = ca.densify(J.T @ WJ + (self.regularization + self.smoothing) * ca.DM.eye(nu))
        g = WJ.T @ (p0 - J @ u_prev - target) - self.smoothing * u_prev
        qp = ca.conic("tracking_qp", "qrqp", {"h": ca.Sparsity.dense(nu, nu),
                                             "a": ca.Sparsity(0, nu)}, QRQP_OPTIONS)
        solution = qp(h=H, g=g, lbx=0, ubx=1, x0=ca.fmin(ca.fmax(u_prev, 0), 1))
        u = ca.fmin(ca.fmax(solution["x"], 0), 1)
        residual = ca.norm_inf(u - ca.fmin(ca.fmax(u - (H @ u + g), 0), 1))
        predicted = p0 + J @ (u - u_prev)
        return guarded_function(f"{dae.name}_tracking", [x, t, u_prev, target],
                                [u, predicted, residual], ["x", "t", "u_prev", "target"],
                                ["excitation", "predicted", "qp_residual"])

    def inputs(self, x: np.ndarray, t0: float, t1: float) -> list:
        """``[x, t0, previous excitations, targets at t1]``."""
        return [x, t0, self.previous_excitations(), self.target(t1)]

    def check(self, t0: float, outputs: list) -> None:
        """Raise :class:`ControllerError` when the QP's projected-gradient residual is
        not finite or exceeds the tolerance."""
        residual = float(outputs[2][0])
        if not (np.isfinite(residual) and residual <= self.tolerance):
            raise ControllerError(
                f"tracking QP at t = {t0:.6g} did not converge: projected-gradient residual "
                f"{residual:.3g} > tolerance {self.tolerance:.3g}", t0, self.output_dict(outputs))

    def record(self, t1: float, outputs: list) -> dict:
        """The predicted and target positions at ``t1``."""
        return {"predicted": outputs[1].copy(), "target": self.target(t1)}
