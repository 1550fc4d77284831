"""A code-generable solver of small dense box-constrained convex QPs.

    min_x  1/2 x' H x + g' x    subject to  lo <= x <= hi,   H positive definite,

by a primal active-set method (Nocedal and Wright, Numerical Optimization,
algorithm 16.3, for bounds): the iterate is always feasible; the working set
fixes some variables at a bound.  Each iteration minimizes over the other
variables (the working set's equality-constrained QP, solved exactly); if
that point leaves the box, the iterate moves towards it as far as the
bounds allow and the first blocking bound joins the working set, else the
iterate moves to it and the bound with the most negative multiplier
``+-(H x + g)_i`` leaves the working set; when no multiplier is negative
the iterate is the solution.  The cost decreases monotonically, so even a
truncated solve returns a feasible point better than the start.  The
first working set holds the bounds the start ``x0`` lies on whose
multipliers are positive (a warm start: the previous solution's active set
is found again at once).  Each solve is a dense LDL' factorization of the
Hessian with the working set's rows and columns replaced by the identity (a
fixed amount of work, so each iteration is one SX function).

The solver is a ``casadi.Function`` ``(h, g, lo, hi, x0) -> (x, iterations)``
with ``iterations`` the number of iterations taken; :func:`kkt_residual`
tells how well ``x`` solves the QP.  The iterations are
``casadi.Function.if_else`` switches: once the solution is found, the
remaining ones only copy their input, in Python and in the generated C alike.
"""

from __future__ import annotations

import casadi as ca

from ..evaluation import Value
from .base import check_count

#: Relative size (to the largest diagonal entry of H) below which a negative
#: multiplier counts as zero (rounding).
MULTIPLIER_TOLERANCE = 1e-12
#: Iterations per block of :func:`box_qp`.
BLOCK = 8


def ldl_solve(M: ca.SX, b: ca.SX) -> ca.SX:
    """``M^-1 b`` for a dense symmetric positive definite SX matrix ``M`` by
    an LDL' factorization without pivoting (fixed work: n^3/6 products)."""
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        products = [L[j][k] * d[k] for k in range(j)]          # L_jk d_k
        d[j] = M[j, j] - sum((products[k] * L[j][k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - sum((L[i][k] * products[k] for k in range(j)),
                                     ca.SX(0))) / d[j]
    y = [None] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def first_of(candidates: ca.SX) -> ca.SX:
    """Indicator (1/0) of the first nonzero entry of the 1/0 vector ``candidates``."""
    picked, seen = [], ca.SX(0)
    for i in range(candidates.numel()):
        picked.append(ca.logic_and(candidates[i], ca.logic_not(seen)))
        seen = ca.logic_or(seen, candidates[i])
    return ca.vertcat(*picked)


def _iteration(n: int, name: str) -> ca.Function:
    """One iteration ``(H, g, lo, hi, x, at_lo, at_hi, count) -> (x, at_lo, at_hi,
    count + 1, solved)`` of the method (module documentation)."""
    H, g = ca.SX.sym("h", n, n), ca.SX.sym("g", n)
    lo, hi, x = ca.SX.sym("lo", n), ca.SX.sym("hi", n), ca.SX.sym("x", n)
    at_lo, at_hi, count = ca.SX.sym("at_lo", n), ca.SX.sym("at_hi", n), ca.SX.sym("count")
    free = 1 - at_lo - at_hi
    fixed = ca.if_else(at_lo, lo, 0) + ca.if_else(at_hi, hi, 0)
    target = ldl_solve(H * (free @ free.T) + ca.diag(1 - free), free * -(g + H @ fixed)) \
        + fixed
    direction = target - x
    # the ratio test: how far towards the target each free variable may go
    to_lo = ca.logic_and(free, direction < 0)
    to_hi = ca.logic_and(free, direction > 0)
    limits = ca.if_else(to_lo, (lo - x) / ca.if_else(to_lo, direction, 1),
                        ca.if_else(to_hi, (hi - x) / ca.if_else(to_hi, direction, 1), ca.inf))
    step = ca.fmin(1, ca.mmin(limits))
    blocked = step < 1
    blocking = first_of(limits == step) * blocked
    moved = ca.if_else(blocking, ca.if_else(to_lo, lo, hi), x + step * direction)
    # at the target: the working set's multipliers, the most negative one released
    gradient = H @ target + g
    multipliers = ca.if_else(at_lo, gradient, 0) - ca.if_else(at_hi, gradient, 0)
    smallest = ca.mmin(multipliers)
    tolerance = MULTIPLIER_TOLERANCE * ca.mmax(ca.diag(H))
    optimal = ca.logic_and(ca.logic_not(blocked), smallest >= -tolerance)
    released = first_of(multipliers == smallest) * ca.logic_not(blocked) * \
        ca.logic_not(optimal)
    new_lo = ca.logic_and(at_lo, ca.logic_not(released)) + blocking * to_lo
    new_hi = ca.logic_and(at_hi, ca.logic_not(released)) + blocking * to_hi
    return ca.Function(f"{name}_iteration", [H, g, lo, hi, x, at_lo, at_hi, count],
                       [ca.if_else(blocked, moved, target), new_lo, new_hi, count + 1, optimal])


def _repeated(iterate: ca.Function, count: int, name: str) -> ca.Function:
    """``count`` calls of the switch ``iterate`` ``(done, data..., state...) ->
    (state..., done)`` as one function ``(data..., state..., done) -> (state...,
    done)`` (a converged state is copied through the remaining calls)."""
    inputs = iterate.mx_in()
    done, arguments = inputs[0], inputs[1:]
    n_data = len(arguments) - (iterate.n_out() - 1)
    data, state = arguments[:n_data], arguments[n_data:]
    values, flag = list(state), done
    for _ in range(count):
        *values, flag = iterate(flag, *data, *values)
    return ca.Function(name, data + state + [done], values + [flag])


def box_qp(n: int, iterations: int | None = None, name: str = "box_qp") -> ca.Function:
    """The solver of the module documentation for ``n`` variables, with at most
    ``iterations`` iterations (default 4 n).  The iterations run in blocks of
    ``BLOCK`` (each block skipped as a whole once converged), so that a solve
    that converges early copies its result only a few times."""
    n = check_count("n", n)
    iterations = 4 * n if iterations is None else check_count("iterations", iterations)
    step = _iteration(n, name)
    H, g = ca.MX.sym("h", n, n), ca.MX.sym("g", n)
    lo, hi, x0 = ca.MX.sym("lo", n), ca.MX.sym("hi", n), ca.MX.sym("x0", n)
    state = [ca.MX.sym(label, n) for label in ("x", "at_lo", "at_hi")] + [ca.MX.sym("count")]
    keep = ca.Function(f"{name}_done", [H, g, lo, hi] + state, state + [ca.MX(1)])
    iterate = ca.Function.if_else(f"{name}_step", keep, step)
    block = _repeated(iterate, min(BLOCK, iterations), f"{name}_block")
    done = ca.MX.sym("done")
    keep_block = ca.Function(f"{name}_block_done", [H, g, lo, hi] + state + [done],
                             state + [done])
    iterate_block = ca.Function.if_else(f"{name}_block_step", keep_block, block)

    x = ca.fmin(ca.fmax(x0, lo), hi)
    gradient = H @ x + g
    values = [x, ca.logic_and(x == lo, gradient > 0), ca.logic_and(x == hi, gradient < 0),
              ca.MX(0)]
    done = ca.MX(0)
    blocks, rest = divmod(iterations, BLOCK)
    for _ in range(blocks):
        *values, done = iterate_block(done, H, g, lo, hi, *values, done)
    for _ in range(rest):
        *values, done = iterate(done, H, g, lo, hi, *values)
    return ca.Function(name, [H, g, lo, hi, x0], [values[0], values[3]],
                       ["h", "g", "lo", "hi", "x0"], ["x", "iterations"])


def projected_gradient(x: Value, gradient: Value, lo: Value, hi: Value) -> Value:
    """The infinity norm of ``x - clip(x - gradient, lo, hi)`` (NumPy or CasADi
    values): 0 exactly where ``x`` in [lo, hi] is stationary for a function
    with that gradient."""
    return ca.norm_inf(x - ca.fmin(ca.fmax(x - gradient, lo), hi))


def kkt_residual(H: Value, g: Value, lo: Value, hi: Value, x: Value) -> Value:
    """:func:`projected_gradient` of the QP at ``x``: 0 exactly at its solution."""
    return projected_gradient(x, H @ x + g, lo, hi)
