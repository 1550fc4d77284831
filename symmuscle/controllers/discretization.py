"""The backward-Euler discretization of a model's DAE, for the controllers.

The simulator (:class:`symmuscle.simulation.Stepper`) solves each step with
``casadi.rootfinder("newton")``, which CasADi cannot generate as C.  The
controllers need the same step inside code-generable functions, so here it
is solved by CasADi's ``"fast_newton"`` rootfinder (a fixed maximum number
of Newton iterations with a dense QR factorization, code-generable, and
differentiable by the implicit function theorem).

Backward Euler on ``F(xdot, x, z, u, p, t) = 0`` over ``[t0, t0 + h]``:
``F((x1 - x0)/h, x1, [], u, p1, t0 + h) = 0``, the same equations as the
simulator's ``"backward_euler"`` integrator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from ..evaluation import nan_guarded
from ..simulation.integrators import build_step_function
from .base import check_count, check_positive

if TYPE_CHECKING:
    from ..dae import ImplicitDAE

#: Maximum Newton iterations of the generated step.
STEP_ITERATIONS = 20


def backward_euler_residual(dae: ImplicitDAE, x0: ca.SX | ca.MX, x1: ca.SX | ca.MX,
                            u: ca.SX | ca.MX, p: ca.SX | ca.MX, t1: ca.SX | ca.MX | float,
                            h: ca.SX | ca.MX | float) -> ca.SX | ca.MX:
    """The backward-Euler equations of ``dae`` (an ImplicitDAE) from ``x0`` to ``x1``."""
    return dae.residual_function()((x1 - x0) / h, x1, ca.DM.zeros(0), u, p, t1)


def backward_euler_step(dae: ImplicitDAE, tol: float = 1e-10, max_iter: int = STEP_ITERATIONS,
                        name: str | None = None) -> ca.Function:
    """One backward-Euler step of ``dae`` as a code-generable ``casadi.Function``
    with the simulator's signature ``(x0, t0, h, u, p0, p1) -> (x1, residual_norm)``.

    Newton stops when the residual's infinity norm is below ``tol`` or after
    ``max_iter`` iterations; ``residual_norm`` tells which (compare with
    ``tol``).  Quaternions of x1 are normalized as by the simulator.  Both
    outputs are NaN when h <= 0 or an input is NaN.
    """
    check_positive("tol", tol)
    check_count("max_iter", max_iter)
    step = build_step_function(dae.residual_function(), dae.states.size, dae.inputs.size,
                               dae.parameters.size, stages=1, tol=float(tol), max_iter=max_iter,
                               project=dae.projection_function(),
                               name=name or f"{dae.name}_backward_euler_step",
                               rootfinder="fast_newton")
    return nan_guarded(step, valid=lambda inputs: inputs[2] > 0)   # inputs[2] is h
