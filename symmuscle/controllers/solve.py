"""Code-generable scalar solves for the controllers.

Everything here builds CasADi expressions with a fixed amount of work (no
data-dependent loops), so that the result can be embedded in a larger
``casadi.Function`` and generated as C.

* :func:`is_linear_in` decides symbolically whether an expression is affine
  in a variable (its second derivative is structurally zero).
* :func:`bracketed_newton` finds the root of a nondecreasing scalar function
  on an interval with a fixed number of safeguarded Newton steps: the
  bracket shrinks with the sign of the residual, and an iterate that would
  leave the bracket is replaced by bisection.  Roots outside the interval are
  clamped to its ends.
"""

from __future__ import annotations

import casadi as ca

from .base import check_count

#: Default number of safeguarded Newton steps (bisection alone reaches a
#: relative width of 2^-40 ~ 1e-12 in 40 steps; Newton converges far sooner).
ITERATIONS = 40


def is_linear_in(expression: ca.SX, variable: ca.SX) -> bool:
    """True when ``expression`` (SX) is affine in the scalar ``variable``: the
    second derivative is structurally zero or the constant 0 (a NaN guard
    such as ``if_else(a <= inf, f, nan)`` keeps a structural entry whose
    expression is 0)."""
    if not isinstance(expression, ca.SX) or not isinstance(variable, ca.SX):
        raise ValueError("is_linear_in needs SX expressions")
    second = ca.jacobian(ca.jacobian(expression, variable), variable)
    return second.nnz() == 0 or second.is_zero()


def _iteration(g: ca.Function) -> ca.Function:
    """One safeguarded Newton step as a Function (state, p) -> state with
    state = [x, lo, hi]; ``g(x, p)`` is nondecreasing in x on [lo, hi]."""
    state = ca.SX.sym("state", 3)
    p = ca.SX.sym("p", g.sparsity_in(1))
    x, lo, hi = state[0], state[1], state[2]
    value = g(x, p)
    slope = ca.jacobian(value, x)
    lo = ca.if_else(value < 0, x, lo)
    hi = ca.if_else(value < 0, hi, x)
    newton = x - value / ca.if_else(slope > 0, slope, 1)
    take_newton = ca.logic_and(slope > 0, ca.logic_and(newton >= lo, newton <= hi))
    x_next = ca.if_else(value == 0, x, ca.if_else(take_newton, newton, 0.5 * (lo + hi)))
    return ca.Function("safeguarded_newton_step", [state, p], [ca.vertcat(x_next, lo, hi)])


def bracketed_newton(g: ca.Function, p: ca.SX | ca.MX, lo: ca.SX | ca.MX | float,
                     hi: ca.SX | ca.MX | float, guess: ca.SX | ca.MX | float | None = None,
                     iterations: int = ITERATIONS) -> tuple:
    """The root of ``g(x, p)`` in [lo, hi] as an expression, and ``g`` there.

    ``g`` is a ``casadi.Function`` (x, p) -> scalar, nondecreasing in x;
    ``p``, ``lo``, ``hi`` and ``guess`` are expressions (SX or MX) or numbers.
    If g(lo) >= 0 the result is ``lo``; if g(hi) <= 0 it is ``hi``; otherwise
    ``iterations`` safeguarded Newton steps from ``guess`` (default the
    midpoint; clamped to the interval).  Returns ``(x, g(x, p))``.
    """
    iterations = check_count("iterations", iterations)
    step = _iteration(g)
    guess = 0.5 * (lo + hi) if guess is None else ca.fmin(ca.fmax(guess, lo), hi)
    state = ca.vertcat(guess, lo, hi)
    for _ in range(iterations):
        state = step(state, p)
    x = ca.if_else(g(lo, p) >= 0, lo, ca.if_else(g(hi, p) <= 0, hi, state[0]))
    return x, g(x, p)
