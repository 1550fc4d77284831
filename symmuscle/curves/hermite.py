"""Piecewise cubic Hermite spline with linear extrapolation (ArtiSynth's
``maspack.interpolation.CubicHermiteSpline1d``).

Each knot holds ``(x, y, dy/dx)``.  On ``[x_k, x_{k+1})``, with ``h = x_{k+1} - x_k``
and ``s = x - x_k``::

    y = ((a3 s + a2) s + y'_k) s + y_k
    a2 = (-3 y_k/h - 2 y'_k + 3 y_{k+1}/h - y'_{k+1}) / h
    a3 = ( 2 y_k/h +   y'_k - 2 y_{k+1}/h + y'_{k+1}) / h^2

A point exactly on a knot uses the segment starting there.  Below the first
knot and above the last, the curve continues linearly with that knot's slope.
The coefficients and the evaluation order are those of ArtiSynth, so numeric
results agree with it to the last bit.
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca

from ..evaluation import Law, Value


class CubicHermiteSpline1d:
    """A 1-D cubic Hermite spline, callable on floats, arrays and CasADi symbols.

    Parameters
    ----------
    knots : sequence of (x, y, dy)
        Knot abscissae (strictly increasing), values and slopes.
    name : str
        Used for the cached ``casadi.Function``.
    """

    def __init__(self, knots: Sequence[Sequence[float]], name: str = "spline"):
        knots = [tuple(float(v) for v in k) for k in knots]
        if not knots:
            raise ValueError("CubicHermiteSpline1d needs at least one knot")
        if any(len(k) != 3 for k in knots):
            raise ValueError("each knot must be (x, y, dy)")
        xs = [k[0] for k in knots]
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ValueError(f"knot x values must be strictly increasing, got {xs}")
        self.knots = knots
        self.name = name
        self._coefficients = [self._segment_coefficients(k, n) for k, n in zip(knots, knots[1:])]
        self._coefficients.append((0.0, 0.0))  # last knot: linear continuation
        self._value = Law(self._build_value, ["x"], name=name)
        self._slope = Law(self._build_slope, ["x"], name=name + "_slope")

    @staticmethod
    def _segment_coefficients(knot, next_knot):
        x0, y0, dy0 = knot
        x1, y1, dy1 = next_knot
        h = x1 - x0
        y0s = y0 / h
        y1s = y1 / h
        a2 = (-3 * y0s - 2 * dy0 + 3 * y1s - dy1) / h
        a3 = (2 * y0s + dy0 - 2 * y1s + dy1) / (h * h)
        return a2, a3

    def _select(self, x, first, segment):
        """Piecewise selection: ``first`` below the first knot, else the
        segment of the last knot with ``x_k <= x``."""
        result = first
        for k, (knot, coeffs) in enumerate(zip(self.knots, self._coefficients)):
            result = ca.if_else(x >= knot[0], segment(x - knot[0], knot, coeffs), result)
        return result

    def _build_value(self, x):
        x0, y0, dy0 = self.knots[0]
        return self._select(
            x, y0 + dy0 * (x - x0),
            lambda s, knot, c: ((c[1] * s + c[0]) * s + knot[2]) * s + knot[1])

    def _build_slope(self, x):
        return self._select(
            x, self.knots[0][2] + 0 * x,
            lambda s, knot, c: (3 * c[1] * s + 2 * c[0]) * s + knot[2])

    def __call__(self, x):
        """The curve value y(x)."""
        return self._value(x)

    def slope(self, x: Value) -> Value:
        """dy/dx from the spline formula (for checks; models use AD)."""
        return self._slope(x)

    @property
    def first_knot(self) -> tuple[float, float, float]:
        """(x, y, dy/dx) of the first knot."""
        return self.knots[0]

    @property
    def last_knot(self) -> tuple[float, float, float]:
        """(x, y, dy/dx) of the last knot."""
        return self.knots[-1]

    def __repr__(self):
        return f"CubicHermiteSpline1d({self.knots!r}, name={self.name!r})"
