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

:meth:`CubicHermiteSpline1d.inverse` is x(y) of an increasing spline: on the
segment of ``y`` (selected by the knot values), a fixed number of Newton
steps on ``phi(s) = r`` with ``r = y - y_k`` (``phi(s) = y(s) - y_k``); where
a segment starts with slope 0, ``y - y_k = s^2 (a2 + a3 s)`` and the steps
solve ``s sqrt(a2 + a3 s) = sqrt(y - y_k)`` instead, which is regular at the
knot (the inverse itself has a vertical tangent there).  The start is the
cubic Hermite interpolant of s(r) between the segment's ends (their values
and the slopes 1/phi'); all but the last two steps are clamped to [0, h],
and AD through the unclamped last ones gives dx/dy = 1/y'(x).  The step
count is chosen per spline, at the first use of the inverse: one more than
the steps that bring s within :data:`NEAR_ROOT` h of the root on a dense grid
of every segment (quadratic convergence then reaches roundoff; 4 for
ArtiSynth's tendon curve, 7 with a slack band of strain 1e-4 before it,
whose next segment starts 60 times flatter than it ends).
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from ..evaluation import Law, Value

#: Bounds of the Newton step count of :meth:`CubicHermiteSpline1d.inverse` (the
#: last two steps unclamped, so at least 3); a spline needing more is refused.
MIN_INVERSE_STEPS = 3
MAX_INVERSE_STEPS = 30

#: Grid points per segment on which the step count is chosen, and the distance
#: from the root (in units of the segment's width) after which one more
#: Newton step reaches roundoff.
CHECK_POINTS = 2001
NEAR_ROOT = 1e-9


class CubicHermiteSpline1d:
    """A 1-D cubic Hermite spline, callable on floats, arrays and CasADi symbols.

    Parameters
    ----------
    knots : sequence of (x, y, dy)
        Knot abscissae (strictly increasing), values and slopes.
    name : str
        Used for the cached ``casadi.Function``.
    inverse_steps : int, optional
        Newton steps of :meth:`inverse` (default: chosen at its first use).
    """

    def __init__(self, knots: Sequence[Sequence[float]], name: str = "spline",
                 inverse_steps: int | None = None):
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
        if inverse_steps is not None and (isinstance(inverse_steps, bool) or
                                          not isinstance(inverse_steps, int) or
                                          inverse_steps < 1):
            raise ValueError(f"inverse_steps must be a positive integer or None, "
                             f"got {inverse_steps!r}")
        self._inverse_steps = inverse_steps
        self._inverse = Law(lambda y: self._build_inverse(y, self.inverse_steps), ["y"],
                            name=name + "_inverse")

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

    # -- the inverse x(y) of an increasing spline -----------------------------
    def _check_increasing(self):
        """``ValueError`` unless the spline strictly increases on every segment,
        with positive knot slopes except possibly the first (0 there)."""
        for k, (knot, next_knot) in enumerate(zip(self.knots, self.knots[1:])):
            slope = knot[2]
            if next_knot[1] <= knot[1] or next_knot[2] <= 0 or slope < 0 or \
                    (slope == 0 and k > 0):
                raise ValueError(f"{self.name}: the inverse needs an increasing spline with "
                                 f"positive knot slopes (0 allowed at the first knot), got "
                                 f"knots {knot} and {next_knot}")
            a2, a3 = self._coefficients[k]
            h = next_knot[0] - knot[0]
            # y'(s) = 3 a3 s^2 + 2 a2 s + slope: positive at both ends; its
            # interior minimum (a3 > 0) must be positive too
            if a3 > 0 and 0 < -a2 / (3 * a3) < h and slope - a2 * a2 / (3 * a3) <= 0:
                raise ValueError(f"{self.name}: the segment from x = {knot[0]!r} to "
                                 f"{next_knot[0]!r} is not increasing; no inverse")

    def _segment_inverse(self, y, knot, next_knot, coefficients, steps):
        """x(y) on one segment (``y`` in its range) after ``steps`` Newton steps."""
        x0, y0, slope0 = knot
        h = next_knot[0] - x0
        a2, a3 = coefficients
        rise = y - y0
        if slope0 == 0:
            # phi(s) = s sqrt(a2 + a3 s) = sqrt(y - y0); a2 + a3 s > 0 on (0, h]
            # because y - y0 = s^2 (a2 + a3 s) > 0 there
            positive = rise > 0
            target = ca.sqrt(ca.if_else(positive, rise, 1)) * ca.if_else(positive, 1, 0)
            phi = lambda s: s * ca.sqrt(a2 + a3 * s)  # noqa: E731
            dphi = lambda s: (a2 + 1.5 * a3 * s) / ca.sqrt(a2 + a3 * s)  # noqa: E731
            end, start_slope, end_slope = (next_knot[1] - y0) ** 0.5, a2 ** 0.5, \
                (a2 + 1.5 * a3 * h) / (a2 + a3 * h) ** 0.5
        else:
            target = rise
            phi = lambda s: ((a3 * s + a2) * s + slope0) * s  # noqa: E731
            dphi = lambda s: (3 * a3 * s + 2 * a2) * s + slope0  # noqa: E731
            end, start_slope, end_slope = next_knot[1] - y0, slope0, next_knot[2]
        # start: cubic Hermite of s(r) from (0, 0, 1/phi'(0)) to (end, h, 1/phi'(h))
        t = target / end
        start = h * t * t * (3 - 2 * t) + end * (t * (1 - t) ** 2 / start_slope
                                                 + t * t * (t - 1) / end_slope)
        s = ca.fmin(ca.fmax(start, 0), h)
        for step in range(steps):
            s = s - (phi(s) - target) / dphi(s)
            if step < steps - 2:
                s = ca.if_else(s < 0, 0, ca.if_else(s > h, h, s))
        return x0 + s

    def _build_inverse(self, y, steps):
        self._check_increasing()
        x0, y0, slope0 = self.knots[0]
        below = x0 + (y - y0) / slope0 if slope0 > 0 else x0 + 0 * y
        result = below
        for knot, next_knot, coefficients in zip(self.knots, self.knots[1:],
                                                 self._coefficients):
            result = ca.if_else(y >= knot[1], self._segment_inverse(
                y, knot, next_knot, coefficients, steps), result)
        xn, yn, slope_n = self.knots[-1]
        return ca.if_else(y >= yn, xn + (y - yn) / slope_n, result)

    @property
    def inverse_steps(self) -> int:
        """The Newton step count of :meth:`inverse` (given, or chosen at first use;
        see the module documentation)."""
        if self._inverse_steps is None:
            self._inverse_steps = self._choose_inverse_steps()
        return self._inverse_steps

    def _choose_inverse_steps(self) -> int:
        self._check_increasing()
        y = ca.SX.sym("y")
        grid = []
        for knot, next_knot in zip(self.knots, self.knots[1:]):
            rise = next_knot[1] - knot[1]
            grid += [knot[1] + rise * t for t in
                     [i / (CHECK_POINTS - 1) for i in range(CHECK_POINTS)]
                     + [10.0 ** -e for e in range(3, 16)]]
        widths = np.repeat([next_knot[0] - knot[0] for knot, next_knot
                            in zip(self.knots, self.knots[1:])], CHECK_POINTS + 13)
        points = ca.DM(grid).T
        final = ca.Function("x", [y], [self._build_inverse(y, MAX_INVERSE_STEPS + 8)]).map(
            len(grid))(points)
        for steps in range(1, MAX_INVERSE_STEPS + 1):
            iterate = ca.Function("x", [y], [self._build_inverse(y, steps)]).map(
                len(grid))(points)
            gaps = np.abs(np.asarray(iterate - final).ravel()) / widths
            if gaps.max() <= NEAR_ROOT:
                return max(steps + 1, MIN_INVERSE_STEPS)
        raise ValueError(f"{self.name}: the inverse does not converge in {MAX_INVERSE_STEPS} "
                         "Newton steps on every segment")

    def inverse(self, y: Value) -> Value:
        """x(y) of an increasing spline (see the module documentation): exact
        to roundoff; linear beyond the last knot; below the first knot linear
        too, or the first knot's x where its slope is 0 (no inverse there).
        ``ValueError`` for a spline that is not increasing."""
        return self._inverse(y)

    def __call__(self, x):
        """The curve value y(x)."""
        return self._value(x)

    def slope(self, x: Value) -> Value:
        """dy/dx from the spline formula (for checks; models use AD)."""
        return self._slope(x)

    def cubic_coefficients(self, k: int) -> tuple[float, float]:
        """(a2, a3) of segment ``k`` (from knot k to knot k + 1; see the module
        documentation)."""
        if not 0 <= k < len(self.knots) - 1:
            raise ValueError(f"segment index must be in [0, {len(self.knots) - 2}], got {k!r}")
        return self._coefficients[k]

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
