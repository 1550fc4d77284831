"""Root finding for the muscle-tendon equilibrium of the equilibrium muscles.

Two solvers for the same problem, "find lm in [0, l - T] with G(lm) = 0":

* :func:`find_muscle_length` - the numeric solve used by the stepping path.
  It follows ArtiSynth's ``EquilibriumAxialMuscle.findLm``: fallbacks at the
  ends of the interval, then Brent's method (:func:`brent_root`) on the
  bracket, with ArtiSynth's tolerances (:data:`GTOL` on G, ``1e-8 (T + lo)``
  on the length).  G is any Python callable of lm, normally a compiled
  ``casadi.Function`` wrapped by :class:`CompiledFunction`.
* :func:`symbolic_muscle_length` - the same fallbacks and a fixed number of
  bracketed (safeguarded) Newton steps written as a CasADi expression with
  ``if_else``, so a step can be embedded in a larger CasADi graph and
  generated as C.  Built with :func:`symmuscle.evaluation.guarded_function`
  and the condition :func:`solve_inputs_in_range`, such a solve returns NaN
  for inputs outside their range (:data:`SOLVE_INPUT_RANGES`: h <= 0, an
  excitation outside [0, 1], a negative length, any NaN), where the numeric
  solves raise ``ValueError``.

Brent's method here is the classical algorithm (Brent 1973, "Algorithms for
minimization without derivatives", ch. 4): inverse quadratic or secant
interpolation inside a shrinking bracket, with bisection whenever the
interpolation is out of range or too slow.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np

from ..evaluation import Symbolic, Value, is_symbolic

#: Tolerance on the normalized residual G (ArtiSynth's ``GTOL``).
GTOL = 2.5e-10

#: Length tolerance of the solve, as a fraction of ``T + lo``.
LENGTH_TOLERANCE = 1e-8

#: Relative precision used in Brent's step tolerance (ArtiSynth uses 1e-16).
RELATIVE_PRECISION = 1e-16

#: Iteration limit of Brent's method (bisection alone needs ~60 on [0, 1] at 1e-18).
MAX_BRENT_ITERATIONS = 100


class RootSolveError(RuntimeError):
    """A solve that did not converge.

    Attributes: ``what`` (what was being solved), ``bracket`` (the initial
    interval), ``iterations``, ``last_iterate`` and ``last_value`` (the best
    point reached and the residual there).
    """

    def __init__(self, what, bracket, iterations, last_iterate, last_value):
        self.what = what
        self.bracket = tuple(bracket)
        self.iterations = iterations
        self.last_iterate = last_iterate
        self.last_value = last_value
        super().__init__(
            f"{what}: no convergence after {iterations} iterations on bracket "
            f"[{bracket[0]!r}, {bracket[1]!r}]; last iterate {last_iterate!r} with "
            f"residual {last_value!r}")


# --- Brent's method -------------------------------------------------------------

def _interpolation_step(a, fa, b, fb, c, fc, m):
    """Brent's candidate step from ``b``: secant through (a, b) when ``a == c``,
    else inverse quadratic interpolation through (a, b, c).

    Returns ``(p, q)`` with the step ``p / q`` and ``p >= 0`` (the sign moved to q).
    """
    s = fb / fa
    if a == c:
        p = 2.0 * m * s
        q = 1.0 - s
    else:
        q = fa / fc
        r = fb / fc
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
        q = (q - 1.0) * (r - 1.0) * (s - 1.0)
    if p > 0:
        q = -q
    else:
        p = -p
    return p, q


def brent_root(fn: Callable[[float], float], a: float, fa: float, b: float, fb: float, xtol: float,
               ftol: float, max_iter: int = MAX_BRENT_ITERATIONS, what: str = "root") -> float:
    """A root of ``fn`` in the bracket [a, b] (``fa = fn(a)`` and ``fb = fn(b)``
    of opposite signs, or one of them within ``ftol`` of zero).

    Stops when ``|fn(x)| <= ftol`` or when the bracket around the best point is
    shorter than about ``xtol`` (half-width ``<= 2e-16 |x| + xtol / 2``).
    Raises :class:`RootSolveError` after ``max_iter`` iterations.
    """
    if math.isnan(fa) or math.isnan(fb):
        raise RootSolveError(f"{what} (residual is NaN at an end point)", (a, b), 0, b, fb)
    if abs(fa) <= ftol:
        return a
    if abs(fb) <= ftol:
        return b
    if (fa > 0) == (fb > 0):
        raise RootSolveError(f"{what} (no sign change)", (a, b), 0, b, fb)
    bracket = (a, b)
    c, fc = a, fa
    step = last_step = b - a
    for iteration in range(max_iter):
        if abs(fc) < abs(fb):  # keep b the best point, c on the other side
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * RELATIVE_PRECISION * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or abs(fb) <= ftol:
            return b
        if abs(last_step) < tol or abs(fa) <= abs(fb):
            step = last_step = m
        else:
            p, q = _interpolation_step(a, fa, b, fb, c, fc, m)
            older = last_step
            last_step = step
            if p >= 1.5 * m * q - abs(tol * q) or p >= abs(0.5 * older * q):
                step = last_step = m  # interpolation out of range or too slow
            else:
                step = p / q
        a, fa = b, fb
        b += step if abs(step) > tol else math.copysign(tol, m)
        fb = fn(b)
        if math.isnan(fb):
            raise RootSolveError(f"{what} (residual is NaN)", bracket, iteration + 1, b, fb)
        if (fb > 0) == (fc > 0):  # the root is now between a and b
            c, fc = a, fa
            step = last_step = b - a
    raise RootSolveError(what, bracket, max_iter, b, fb)


# --- the equilibrium solve (ArtiSynth's findLm) ------------------------------------

def find_muscle_length(g: Callable[[float], float], l: float, tendon_slack_length: float,
                       opt_fibre_length: float, what: str = "muscle length") -> float:
    """The muscle length lm in [0, l - T] with G(lm) = 0, as ArtiSynth's ``findLm``.

    * G(0) >= -GTOL: 0 (a root at 0, or a muscle that pushes even at lm = 0);
    * l <= T: 0 (slack tendon);
    * G(l - T) < -GTOL: l - T (the muscle cannot balance even a slack tendon);
    * else Brent on [0, l - T] with length tolerance 1e-8 (T + lo).

    A NaN residual at an end of the interval raises :class:`RootSolveError`
    (NaN compares false, so the fallbacks would otherwise return a length).
    """
    T = tendon_slack_length
    g0 = g(0.0)
    if math.isnan(g0):
        raise RootSolveError(f"{what} (residual is NaN at lm = 0)", (0.0, l - T), 0, 0.0, g0)
    if g0 >= -GTOL or l <= T:
        return 0.0
    top = l - T
    g_top = g(top)
    if math.isnan(g_top):
        raise RootSolveError(f"{what} (residual is NaN at lm = l - T)", (0.0, top), 0, top,
                             g_top)
    if g_top < -GTOL:
        return top
    xtol = LENGTH_TOLERANCE * (T + opt_fibre_length)
    return brent_root(g, 0.0, g0, top, g_top, xtol, GTOL, what=what)


# --- fast numeric calls of a compiled function ----------------------------------------

class CompiledFunction:
    """Call a ``casadi.Function`` with one vector input and one vector output
    on Python floats, through CasADi's preallocated buffers (about 10x less
    overhead than an ordinary call).  Not thread-safe: one buffer per object.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self._input = np.zeros(function.nnz_in(0))
        self._output = np.zeros(function.nnz_out(0))
        try:
            self._buffer, self._trigger = function.buffer()
            self._buffer.set_arg(0, memoryview(self._input))
            self._buffer.set_res(0, memoryview(self._output))
        except AttributeError:  # CasADi without Function.buffer
            self._trigger = None

    def __call__(self, *args):
        """The outputs (a NumPy view, reused by the next call) at ``args``."""
        self._input[:] = args
        if self._trigger is None:
            self._output[:] = np.asarray(self.function(self._input)).ravel()
        else:
            self._trigger()
        return self._output


# --- the symbolic solve ------------------------------------------------------------

def _newton_iteration(residual: ca.Function, xtol):
    """One safeguarded Newton step as a ``casadi.Function``
    (state, parameters) -> state, with state = [x, lo, hi, last step].

    The bracket is updated with the sign of G(x) (G(lo) < 0 <= G(hi)); the
    Newton step is taken when it stays in the bracket and at least halves the
    previous step (or is already below ``xtol``), else the bracket is bisected.
    """
    state = ca.SX.sym("state", 4)
    parameters = ca.SX.sym("p", residual.nnz_in(1))
    x, lo, hi, last_step = state[0], state[1], state[2], state[3]
    g = residual(x, parameters)
    dg = ca.jacobian(g, x)
    lo = ca.if_else(g < 0, x, lo)
    hi = ca.if_else(g < 0, hi, x)
    step = g / ca.if_else(dg == 0, 1, dg)
    newton = x - step
    in_bracket = ca.logic_and(newton >= lo, newton <= hi)
    fast = ca.logic_or(ca.fabs(step) <= 0.5 * ca.fabs(last_step), ca.fabs(step) <= xtol)
    take_newton = ca.logic_and(ca.logic_and(dg != 0, in_bracket), fast)
    x_next = ca.if_else(take_newton, newton, 0.5 * (lo + hi))
    step_taken = ca.if_else(take_newton, step, 0.5 * (hi - lo))
    return ca.Function("newton_iteration", [state, parameters],
                       [ca.vertcat(x_next, lo, hi, step_taken)])


def symbolic_muscle_length(residual: ca.Function, parameters: Symbolic, l: Symbolic,
                           tendon_slack_length: Value, opt_fibre_length: Value, guess: Symbolic,
                           iterations: int) -> tuple[Symbolic, Symbolic]:
    """The muscle length lm in [0, l - T] with G(lm) = 0, as a CasADi expression.

    ``residual`` is a ``casadi.Function`` (lm, p) -> G; ``parameters`` the value
    of p, and ``l``, ``guess`` expressions (MX or SX).  The fallbacks are those
    of :func:`find_muscle_length`; the root itself comes from ``iterations``
    safeguarded Newton steps started at ``guess`` clamped to [0, l - T] (no
    data-dependent loop, so the result is code-generable).  Returns
    ``(lm, G(lm))``.
    """
    T = tendon_slack_length
    iterate = _newton_iteration(residual, 1e-14 * (T + opt_fibre_length))
    top = l - T
    width = ca.fmax(top, 0)
    g0 = residual(0, parameters)
    g_top = residual(top, parameters)
    state = ca.vertcat(ca.fmin(ca.fmax(guess, 0), width), 0, width, width)
    for _ in range(iterations):
        state = iterate(state, parameters)
    root = ca.if_else(ca.fabs(g_top) <= GTOL, top, state[0])  # Brent's end-point test
    lm = ca.if_else(ca.logic_or(g0 >= -GTOL, l <= T), 0,
                    ca.if_else(g_top < -GTOL, top, root))
    return lm, residual(lm, parameters)


#: Allowed values of the inputs of the symbolic solves, by input name:
#: (low, high, low end open).
SOLVE_INPUT_RANGES = {
    "l": (0.0, math.inf, False),
    "lm_prev": (0.0, math.inf, False),
    "h": (0.0, math.inf, True),
    "excitation": (0.0, 1.0, False),
}


def solve_inputs_in_range(inputs: Sequence[Symbolic]) -> Symbolic:
    """The condition "every input is inside its range" for the named symbolic
    ``inputs`` (MX or SX symbols named as in :data:`SOLVE_INPUT_RANGES`; a NaN
    is in no range): a symbolic solve given h = 0 or an excitation of 2
    returns NaN, never a plausible force."""
    condition = ca.DM(1)
    for symbol in inputs:
        low, high, low_open = SOLVE_INPUT_RANGES.get(symbol.name(), (-math.inf, math.inf, False))
        above = symbol > low if low_open else symbol >= low
        condition = ca.logic_and(condition, ca.logic_and(above, symbol <= high))
    return condition


def check_scalar(name: str, value: Any, low: float = -math.inf, high: float = math.inf) -> float:
    """``value`` as a float, or ``ValueError`` naming ``name`` and the allowed range."""
    if is_symbolic(value):
        raise TypeError(f"{name} must be a number here, not a CasADi symbol")
    if isinstance(value, (float, int)):
        number = float(value)
    else:
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number, got {value!r}") from None
        if array.size != 1:
            raise ValueError(f"{name} must be a single number (the compliant-tendon solve "
                             f"is scalar), got shape {array.shape}")
        number = float(array.reshape(()))
    if not (math.isfinite(number) and low <= number <= high):
        left = "(-inf" if low == -math.inf else f"[{low:g}"
        right = "inf)" if high == math.inf else f"{high:g}]"
        raise ValueError(f"{name} must be a finite number in {left}, {right}, got {number!r}")
    return number
