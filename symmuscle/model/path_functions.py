"""Functions of one coordinate value, as OpenSim's ``Constant``,
``LinearFunction``, ``PolynomialFunction``, ``SimmSpline`` (and its alias
``NaturalCubicSpline``), ``PiecewiseLinearFunction`` and ``MultiplierFunction``.

They give the local coordinates of a :class:`~symmuscle.model.paths.MovingPathPoint`
and the axis values of a :class:`~symmuscle.model.joints.CustomJoint`.  Each is
a callable ``f(x)`` that accepts a float, a NumPy array (elementwise) or a
CasADi SX/MX and returns the same kind, so a path length stays one symbolic
expression; ``f.derivative(x)`` is the exact first derivative.  Piecewise
functions select their piece with ``casadi.if_else`` (NumPy: ``numpy.where``),
so they stay symbolic, differentiable and code-generable.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from ..evaluation import Value, is_symbolic

from .points import finite_number


class PathFunction:
    """Base class: a scalar function of one coordinate value."""

    def __call__(self, x):
        raise NotImplementedError

    def derivative(self, x: Value) -> Value:
        """The derivative with respect to the coordinate value at ``x``."""
        raise NotImplementedError


class PolynomialFunction(PathFunction):
    """``PolynomialFunction(coefficients)``: sum of c_k x^(n-k), highest power first
    (OpenSim's order: ``[1, 2, 3]`` is x^2 + 2x + 3), evaluated by Horner's rule."""

    def __init__(self, coefficients):
        coefficients = [coefficients] if np.ndim(coefficients) == 0 else list(coefficients)
        if not coefficients:
            raise ValueError("PolynomialFunction.coefficients must hold at least one number")
        self.coefficients = tuple(finite_number(c, "PolynomialFunction.coefficients entry")
                                  for c in coefficients)

    def __call__(self, x):
        value = 0.0 * x + self.coefficients[0]
        for c in self.coefficients[1:]:
            value = value * x + c
        return value

    def derivative(self, x: Value) -> Value:
        """The derivative of the polynomial at ``x``."""
        degree = len(self.coefficients) - 1
        value = 0.0 * x
        for k, c in enumerate(self.coefficients[:-1]):
            value = value * x + (degree - k) * c
        return value

    def __repr__(self):
        return f"PolynomialFunction({list(self.coefficients)!r})"


class LinearFunction(PolynomialFunction):
    """``LinearFunction(slope=1, intercept=0)``: slope * x + intercept (OpenSim's
    ``coefficients = "slope intercept"``)."""

    def __init__(self, slope=1.0, intercept=0.0):
        super().__init__([finite_number(slope, "LinearFunction.slope"),
                          finite_number(intercept, "LinearFunction.intercept")])

    @property
    def slope(self) -> float:
        """The slope ``a`` of ``a x + b``."""
        return self.coefficients[0]

    @property
    def intercept(self) -> float:
        """The intercept ``b`` of ``a x + b``."""
        return self.coefficients[1]

    def __repr__(self):
        return f"LinearFunction({self.slope!r}, {self.intercept!r})"


class Constant(PolynomialFunction):
    """``Constant(value=0)``: the same value for every x."""

    def __init__(self, value=0.0):
        super().__init__([finite_number(value, "Constant.value")])

    @property
    def value(self) -> float:
        """The constant."""
        return self.coefficients[0]

    def __repr__(self):
        return f"Constant({self.value!r})"


def as_path_function(f: float | Callable[[Value], Value], name: str
                     ) -> PathFunction | Callable[[Value], Value]:
    """A number becomes a :class:`Constant`; a callable is used as given."""
    if isinstance(f, (int, float, np.floating, np.integer)):
        return Constant(f)
    if not callable(f):
        raise ValueError(f"{name} must be a number or a function of the coordinate value, "
                         f"got {f!r}")
    return f


# -- piecewise cubic functions (SimmSpline, PiecewiseLinearFunction) -----------------

MIN_GAP = 1e-7          # OpenSim's lower bound on a knot gap in slopes and spline equations
END_SNAP = 2e-13        # SimmSpline returns the end value within this distance of an end knot


def _select(condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false`` (CasADi or NumPy)."""
    if any(is_symbolic(v) for v in (condition, if_true, if_false)):
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def _as_float(x, value):
    """A NumPy 0-d result as a float when the argument was a plain number."""
    return float(value) if not is_symbolic(x) and np.ndim(value) == 0 else value


def _knots(x, y, kind, minimum):
    try:
        x = np.asarray(x, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{kind}.x and {kind}.y must be sequences of numbers") from None
    if x.size != y.size:
        raise ValueError(f"{kind}.x and {kind}.y must have the same length, got {x.size} and "
                         f"{y.size}")
    if x.size < minimum:
        raise ValueError(f"{kind}.x must hold at least {minimum} knots, got {x.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{kind}.x and {kind}.y must be finite")
    if np.any(np.diff(x) <= 0):
        k = int(np.argmax(np.diff(x) <= 0))
        raise ValueError(f"{kind}.x must be strictly increasing, got x[{k}] = {x[k]!r} >= "
                         f"x[{k + 1}] = {x[k + 1]!r}")
    return x, y


class PiecewiseCubic(PathFunction):
    """A function made of cubic pieces ``y_k + t (b_k + t (c_k + t d_k))``,
    ``t = x - x_k``, piece k on ``[x_k, x_k+1)``, extended linearly with the
    end slopes ``b_0`` (left) and ``b_n-1`` (right) outside the knots.  (At an
    inner knot of a piecewise linear function, where the slope jumps,
    OpenSim's binary search returns the slope of either side; here the right
    one.)
    Subclasses compute the coefficients.

    As OpenSim, a numeric argument within :data:`END_SNAP` inside the end
    knots gets the end value and the end slope exactly.  A symbolic argument
    uses the pieces there (they differ from the end values by at most 2e-13
    times the end slope), so that its AD derivative stays the slope at an end
    knot itself.
    """

    def __init__(self, x, y, b, c, d):
        self.x, self.y = x, y
        self.b, self.c, self.d = b, c, d

    def _piece_coefficients(self):
        """Start, value and the three polynomial coefficients of every piece:
        the left extension, the cubics, the right extension (straight lines
        with the end slopes)."""
        x, y, b, c, d = self.x, self.y, self.b, self.c, self.d
        inner = len(x) - 1
        starts = np.concatenate([[x[0]], x[:-1], [x[-1]]])
        values = np.concatenate([[y[0]], y[:-1], [y[-1]]])
        slopes = np.concatenate([[b[0]], b[:inner], [b[-1]]])
        quadratic = np.concatenate([[0.0], c[:inner], [0.0]])
        cubic = np.concatenate([[0.0], d[:inner], [0.0]])
        return starts, values, slopes, quadratic, cubic

    def _pieces(self, x, derivative):
        """The function (or its derivative) at ``x``: the piece's constant
        coefficients are selected first and one polynomial is evaluated, so
        that a symbolic argument's derivatives go through one cubic, not
        through every piece."""
        x0, xn = self.x[0], self.x[-1]
        # conditions[k]: x lies in piece k or beyond (piece 0: the left extension)
        conditions = [x >= knot for knot in self.x[:-1]] + [x > xn]

        def select(per_piece):
            result = per_piece[0]
            for condition, value in zip(conditions, per_piece[1:]):
                result = _select(condition, value, result)
            return result

        start, value, slope, quadratic, cubic = (select(column)
                                                 for column in self._piece_coefficients())
        t = x - start
        if derivative:
            result = slope + t * (2 * quadratic + 3 * t * cubic)
        else:
            result = value + t * (slope + t * (quadratic + t * cubic))
        if not is_symbolic(x):
            start, end = (self.b[0], self.b[-1]) if derivative else (self.y[0], self.y[-1])
            result = _select((x >= x0) & (x - x0 <= END_SNAP), start, result)
            result = _select((x <= xn) & (xn - x <= END_SNAP), end, result)
        return _as_float(x, result)

    def __call__(self, x):
        return self._pieces(x, False)

    def derivative(self, x: Value) -> Value:
        """The derivative of the piecewise cubic at ``x`` (its pieces' slopes)."""
        return self._pieces(x, True)

    def __repr__(self):
        return f"{type(self).__name__}(x={self.x.tolist()!r}, y={self.y.tolist()!r})"


class PiecewiseLinearFunction(PiecewiseCubic):
    """``PiecewiseLinearFunction(x, y)`` (OpenSim's): straight pieces between
    the knots (slopes with gaps bounded below by 1e-7), extended with the
    first slope on the left and the last one on the right; at least 2 knots,
    ``x`` strictly increasing."""

    def __init__(self, x, y):
        x, y = _knots(x, y, "PiecewiseLinearFunction", 2)
        b = np.diff(y) / np.maximum(MIN_GAP, np.diff(x))
        b = np.append(b, b[-1])
        zeros = np.zeros_like(b)
        super().__init__(x, y, b, zeros, zeros)


class SimmSpline(PiecewiseCubic):
    """``SimmSpline(x, y)``: OpenSim's interpolating cubic spline (at least 2
    knots, ``x`` strictly increasing).

    Two knots give a straight line, three the parabola through them; with
    four or more, the third derivative at each end equals that of the cubic
    through the four end knots (so a cubic is reproduced exactly).  Outside
    the knots it continues linearly with the end slopes.  OpenSim's
    ``NaturalCubicSpline`` is read as this spline (OpenSim does the same):
    see :data:`NaturalCubicSpline`.
    """

    def __init__(self, x, y):
        x, y = _knots(x, y, "SimmSpline", 2)
        n = x.size
        h = np.maximum(MIN_GAP, np.diff(x))
        D = np.diff(y) / h
        if n == 2:
            b = np.array([D[0], D[0]])
            super().__init__(x, y, b, np.zeros(2), np.zeros(2))
            return
        s = np.linalg.solve(*self._system(x, h, D))
        b = np.empty(n)
        b[:-1] = D - h * (s[1:] + 2 * s[:-1])
        b[-1] = D[-1] + h[-1] * (s[-2] + 2 * s[-1])
        c = 3 * s
        d = np.empty(n)
        d[:-1] = np.diff(s) / h
        d[-1] = d[-2]
        super().__init__(x, y, b, c, d)

    @staticmethod
    def _system(x, h, D):
        """The linear equations of ``s_i`` (a sixth of the second derivatives)."""
        n = x.size
        A, rhs = np.zeros((n, n)), np.zeros(n)
        for i in range(1, n - 1):
            A[i, i - 1:i + 2] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
            rhs[i] = D[i] - D[i - 1]
        A[0, :2] = -h[0], h[0]
        A[-1, -2:] = h[-1], -h[-1]
        if n >= 4:
            def gap(i, j):
                return max(MIN_GAP, x[j] - x[i])

            rhs[0] = h[0] ** 2 * ((D[2] - D[1]) / gap(1, 3) - (D[1] - D[0]) / gap(0, 2)) \
                / gap(0, 3)
            rhs[-1] = -h[-1] ** 2 * ((D[-1] - D[-2]) / gap(n - 3, n - 1)
                                     - (D[-2] - D[-3]) / gap(n - 4, n - 2)) / gap(n - 4, n - 1)
        return A, rhs


NaturalCubicSpline = SimmSpline
"""OpenSim 4.x reads a ``NaturalCubicSpline`` element as a :class:`SimmSpline`."""


class MultiplierFunction(PathFunction):
    """``MultiplierFunction(function, scale=1)``: ``scale * function(x)``."""

    def __init__(self, function, scale=1.0):
        if not callable(function) or not callable(getattr(function, "derivative", None)):
            raise ValueError(f"MultiplierFunction.function must be a PathFunction (callable with "
                             f"a derivative), got {function!r}")
        self.function = function
        self.scale = finite_number(scale, "MultiplierFunction.scale")

    def __call__(self, x):
        return self.scale * self.function(x)

    def derivative(self, x: Value) -> Value:
        """``scale`` times the derivative of the wrapped function at ``x``."""
        return self.scale * self.function.derivative(x)

    def __repr__(self):
        return f"MultiplierFunction({self.function!r}, {self.scale!r})"
