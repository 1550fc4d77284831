"""OpenSim's Millard2012 curves: smooth segmented quintic Bezier functions.

OpenSim 4.6 builds the four curves of ``Millard2012EquilibriumMuscle``
(``ActiveForceLengthCurve``, ``FiberForceLengthCurve``,
``TendonForceLengthCurve``, ``ForceVelocityCurve``) and the inverse
force-velocity curve from a few parameters each.  Every curve is a chain of
quintic Bezier segments, each the "corner" joining two points with given
slopes, continued linearly beyond its first and last point.  This module
rebuilds them from the same parameters (defaults are OpenSim 4.6's) as
CasADi expressions, so they accept floats, NumPy arrays, SX and MX and
generate C code.

Evaluating y(x) needs the Bezier parameter u of x(u) = x.  Here that is a
fixed number of Newton steps (all but the last two clamped to [0, 1]) on the
segment selected with ``if_else``, from a polynomial guess (degree
:data:`GUESS_DEGREE`, fitted to the inverse at construction): no
data-dependent branching, and the same graph for every x.  The step count
is chosen per curve at construction: one more than the steps that bring u
within 1e-9 of the root on a dense grid of every segment (typically 4 or 5
in all), so the root is exact to roundoff (|x(u) - x| ~ 1e-16), tighter than OpenSim's own
tolerance of 100 machine epsilons; derivatives by AD through the steps
equal dy/dx = y'(u)/x'(u) once converged.

Curve parameters are plain numbers (the control points are computed once,
at construction); the argument may be symbolic.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..evaluation import Law, Value

#: SimTK's SqrtEps and SignificantReal (eps^(7/8)), as OpenSim uses them.
SQRT_EPS = math.sqrt(2.220446049250313e-16)
SIGNIFICANT_REAL = 2.220446049250313e-16 ** 0.875

#: Degree of the polynomial first guess u(x) fitted on each segment.
GUESS_DEGREE = 5

#: Bounds of the Newton step count chosen per curve (the last two steps are
#: unclamped, so at least 3); the most a curve may need before it is refused.
MIN_ITERATIONS = 3
MAX_ITERATIONS = 30

#: Points per segment on which the step count is chosen, and the distance
#: from the root in u after which one more Newton step reaches roundoff.
CHECK_POINTS = 4001
NEAR_ROOT = 1e-9

_BINOMIAL5 = (1, 5, 10, 10, 5, 1)


def _power_coefficients(points):
    """Monomial coefficients c_0..c_5 of sum_i C(5,i) u^i (1-u)^(5-i) P_i."""
    coefficients = []
    for j in range(6):
        total = 0.0
        for i in range(j + 1):
            total += math.comb(j, i) * (-1) ** (j - i) * points[i]
        coefficients.append(_BINOMIAL5[j] * total)
    return tuple(coefficients)


def _horner(coefficients, u):
    result = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        result = result * u + c
    return result


def _clamp(value, low, high):
    """value limited to [low, high]; the derivative is 1 at the bounds themselves
    (``fmin``/``fmax`` would give 1/2 there)."""
    return ca.if_else(value < low, low, ca.if_else(value > high, high, value))


def _derivative_coefficients(coefficients):
    return tuple(j * c for j, c in enumerate(coefficients) if j > 0)


def _numeric_horner(coefficients, u):
    result = np.full_like(u, coefficients[-1])
    for c in reversed(coefficients[:-1]):
        result = result * u + c
    return result


def _local_coefficients(segment):
    """Coefficients of x(u) - X0 and y(u) - Y0 (relative to the first control point)."""
    return (_power_coefficients([p - segment.xs[0] for p in segment.xs]),
            _power_coefficients([p - segment.ys[0] for p in segment.ys]))


def _guess_coefficients(segment, degree=GUESS_DEGREE):
    """Least-squares polynomial u ~ g(t), t = (x - X0)/(X5 - X0), of the inverse
    of x(u) on one segment (fitted on 200 points of the curve)."""
    cx, _ = _local_coefficients(segment)
    u = np.linspace(0.0, 1.0, 200)
    t = _numeric_horner(cx, u) / (segment.xs[-1] - segment.xs[0])
    return tuple(float(c) for c in np.polynomial.polynomial.polyfit(t, u, degree))


def _newton_steps(cx, guess, width, iterations, t):
    """The iterates u_0..u_iterations of the curve's Newton solve at t (NumPy)."""
    dcx = _derivative_coefficients(cx)
    target = t * width
    u = np.clip(_numeric_horner(guess, t), 0.0, 1.0)
    iterates = [u]
    for step in range(iterations):
        u = u - (_numeric_horner(cx, u) - target) / _numeric_horner(dcx, u)
        if step < iterations - 2:
            u = np.clip(u, 0.0, 1.0)
        iterates.append(u)
    return iterates


def _steps_needed(segment, guess):
    """Newton steps from ``guess`` after which u is within :data:`NEAR_ROOT` of
    the root everywhere on the segment (one more step then reaches roundoff,
    Newton's convergence being quadratic), or None if MAX_ITERATIONS do not."""
    cx, _ = _local_coefficients(segment)
    t = np.linspace(0.0, 1.0, CHECK_POINTS)
    iterates = _newton_steps(cx, guess, segment.xs[-1] - segment.xs[0], MAX_ITERATIONS + 8, t)
    final = iterates[-1]
    for k, u in enumerate(iterates[:MAX_ITERATIONS + 1]):
        if np.max(np.abs(u - final)) <= NEAR_ROOT:
            return k
    return None


@dataclass(frozen=True)
class QuinticBezierSegment:
    """Six control points (``xs``, ``ys``) of one segment; x must increase along it."""

    xs: tuple
    ys: tuple


def corner_segment(x0: float, y0: float, k0: float, x1: float, y1: float, k1: float,
                   curviness: float) -> QuinticBezierSegment:
    """The segment from (x0, y0) with slope k0 to (x1, y1) with slope k1.

    Control points (P0, A, A, B, B, P1) with A and B a fraction
    ``c = 0.1 + 0.8 curviness`` of the way from the end points towards the
    intersection C of the two tangents.  ``ValueError`` when the tangents do
    not form a corner between the points (C farther from either point than
    the points are from each other) or when x would not increase.
    """
    if not 0.0 <= curviness <= 1.0:
        raise ValueError(f"curviness must be in [0, 1], got {curviness!r}")
    c = 0.1 + 0.8 * curviness
    if abs(k0 - k1) > SQRT_EPS:
        xc = (y1 - y0 - x1 * k1 + x0 * k0) / (k0 - k1)
    else:
        xc = 0.5 * (x0 + x1)
    yc = y1 + k1 * (xc - x1)
    to_start = (xc - x0) ** 2 + (yc - y0) ** 2
    to_end = (xc - x1) ** 2 + (yc - y1) ** 2
    span = (x1 - x0) ** 2 + (y1 - y0) ** 2
    if not (span > to_start and span > to_end):
        raise ValueError(
            f"no corner joins ({x0!r}, {y0!r}) with slope {k0!r} to ({x1!r}, {y1!r}) with "
            f"slope {k1!r}: the tangents meet at ({xc!r}, {yc!r}), too far away")
    xa, ya = x0 + c * (xc - x0), y0 + c * (yc - y0)
    xb, yb = x1 + c * (xc - x1), y1 + c * (yc - y1)
    xs = (x0, xa, xa, xb, xb, x1)
    if not (xa > x0 and x1 > xb and xb >= xa):
        raise ValueError(f"the corner from x={x0!r} to x={x1!r} is not a graph y(x) "
                         f"(control abscissae {xs})")
    return QuinticBezierSegment(xs, (y0, ya, ya, yb, yb, y1))


class SegmentedQuinticBezierCurve:
    """A chain of quintic Bezier segments with linear extrapolation.

    Below the first point the curve is ``y_start + start_slope (x - x_start)``,
    above the last ``y_end + end_slope (x - x_end)``.  Callable on floats,
    NumPy arrays (elementwise) and CasADi SX/MX; :meth:`slope` is
    y'(u)/x'(u) (what OpenSim's ``calcDerivative(x, 1)`` computes).
    """

    def __init__(self, segments, start_slope, end_slope, name="bezier_curve",
                 iterations=None):
        self.segments = tuple(segments)
        if not self.segments:
            raise ValueError("a segmented curve needs at least one segment")
        for first, second in zip(self.segments, self.segments[1:]):
            if first.xs[-1] != second.xs[0] or first.ys[-1] != second.ys[0]:
                raise ValueError("consecutive segments must share their end points")
        self.start_slope = float(start_slope)
        self.end_slope = float(end_slope)
        self.name = name
        self._guesses = [_guess_coefficients(s) for s in self.segments]
        if iterations is None:
            needed = [_steps_needed(s, g) for s, g in zip(self.segments, self._guesses)]
            if None in needed:
                raise ValueError(f"{name}: the Bezier parameter does not converge in "
                                 f"{MAX_ITERATIONS} Newton steps on every segment")
            iterations = max(max(needed) + 1, MIN_ITERATIONS)
        self.iterations = int(iterations)
        self._value = Law(self._build_value, ["x"], name=name)
        self._slope = Law(self._build_slope, ["x"], name=name + "_slope")

    @property
    def domain(self) -> tuple[float, float]:
        """(x_start, x_end): where the Bezier segments are."""
        return self.segments[0].xs[0], self.segments[-1].xs[-1]

    @property
    def knots(self) -> list[tuple[float, float]]:
        """The segment end points (x, y)."""
        points = [(s.xs[0], s.ys[0]) for s in self.segments]
        return points + [(self.segments[-1].xs[-1], self.segments[-1].ys[-1])]

    def _select(self, x, values):
        """values[i] on segment i (x_start_i <= x), as an if_else chain."""
        if len(values) == 1:
            return values[0] + 0 * x
        result = values[0]
        for segment, value in zip(self.segments[1:], values[1:]):
            result = ca.if_else(x >= segment.xs[0], value, result)
        return result

    def _parameter(self, x):
        """(u, coefficients of x(u) - X0, of y(u) - Y0, X0, Y0) on x's segment.

        The polynomials are written relative to the segment's first control
        point, which keeps their roundoff at the scale of the segment.
        """
        pieces = [(*_local_coefficients(s), guess, s.xs[0], s.ys[0], s.xs[-1] - s.xs[0])
                  for s, guess in zip(self.segments, self._guesses)]
        cx = [self._select(x, [p[0][j] for p in pieces]) for j in range(6)]
        cy = [self._select(x, [p[1][j] for p in pieces]) for j in range(6)]
        guess = [self._select(x, [p[2][j] for p in pieces]) for j in range(len(pieces[0][2]))]
        x0, y0, width = (self._select(x, [p[k] for p in pieces]) for k in (3, 4, 5))
        dcx = _derivative_coefficients(cx)
        target = x - x0
        u = _clamp(_horner(guess, target / width), 0, 1)
        for step in range(self.iterations):
            u = u - (_horner(cx, u) - target) / _horner(dcx, u)
            # The last two steps are not clamped: at the ends of a segment they
            # move u by roundoff only, and they make the first and second
            # derivatives by AD exact, where a clamp would zero them.
            if step < self.iterations - 2:
                u = _clamp(u, 0, 1)
        return u, cx, cy, y0

    def _clamped(self, x):
        return _clamp(x, *self.domain)

    def _linear_parts(self, x):
        x_start, x_end = self.domain
        return (ca.if_else(x < x_start, self.start_slope * (x - x_start), 0)
                + ca.if_else(x > x_end, self.end_slope * (x - x_end), 0))

    def _build_value(self, x):
        u, _, cy, y0 = self._parameter(self._clamped(x))
        return y0 + _horner(cy, u) + self._linear_parts(x)

    def _build_slope(self, x):
        x_start, x_end = self.domain
        inside = self._clamped(x)
        u, cx, cy, _ = self._parameter(inside)
        bezier = _horner(_derivative_coefficients(cy), u) / _horner(_derivative_coefficients(cx), u)
        return ca.if_else(x < x_start, self.start_slope,
                          ca.if_else(x > x_end, self.end_slope, bezier))

    def __call__(self, x):
        """The curve value y(x)."""
        return self._value(x)

    def slope(self, x: Value) -> Value:
        """dy/dx = y'(u)/x'(u) (the end slopes outside the domain)."""
        return self._slope(x)

    def function(self) -> ca.Function:
        """The value as a ``casadi.Function`` of one scalar (cached)."""
        return self._value.function()

    def __repr__(self):
        return f"SegmentedQuinticBezierCurve({self.name!r}, knots={self.knots!r})"


# ---------------------------------------------------------------------------
# The curves, from OpenSim's parameters
# ---------------------------------------------------------------------------

def _all_or_defaults(optional: dict, defaults: tuple, curve: str) -> tuple:
    """The optional parameters of a curve, all given or all ``None`` (then
    OpenSim's fitted ``defaults``); a partial set raises ``ValueError``."""
    values = tuple(optional.values())
    if all(v is None for v in values):
        return defaults
    if any(v is None for v in values):
        names = ", ".join(list(optional)[:-1]) + " and " + list(optional)[-1]
        raise ValueError(f"{names} of the {curve} curve must be given all together or not "
                         f"at all, got {values!r}")
    return values


def _require(condition, name, allowed, value):
    if not condition:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")


def _curve_from_knots(knots, curvinesses, name):
    """Corners through ``knots`` (x, y, slope), one curviness per segment."""
    segments = [corner_segment(*a, *b, c) for a, b, c in zip(knots, knots[1:], curvinesses)]
    return SegmentedQuinticBezierCurve(segments, knots[0][2], knots[-1][2], name)


@functools.lru_cache(maxsize=256)
def active_force_length_curve(min_norm_active_fiber_length: float = 0.4441,
                              transition_norm_fiber_length: float = 0.73,
                              max_norm_active_fiber_length: float = 1.8123,
                              shallow_ascending_slope: float = 0.8616,
                              minimum_value: float = 0.1) -> SegmentedQuinticBezierCurve:
    """OpenSim's ActiveForceLengthCurve (x = l/lopt): five corners (curviness 1)
    through a peak of 1 at x = 1, ``minimum_value`` at and beyond both ends."""
    x0, x1 = min_norm_active_fiber_length, transition_norm_fiber_length
    x3, s, ylo = max_norm_active_fiber_length, shallow_ascending_slope, minimum_value
    _require(x0 >= 0, "min_norm_active_fiber_length", "in [0, inf)", x0)
    _require(x1 > x0 + SQRT_EPS, "transition_norm_fiber_length",
             f"greater than min_norm_active_fiber_length = {x0!r}", x1)
    _require(1 > x1 + SQRT_EPS, "transition_norm_fiber_length", "less than 1", x1)
    _require(x3 > 1 + SQRT_EPS, "max_norm_active_fiber_length", "greater than 1", x3)
    _require(ylo >= 0, "minimum_value", "in [0, inf)", ylo)
    _require(0 <= s < (1 - ylo) / (1 - x1), "shallow_ascending_slope",
             f"in [0, (1 - minimum_value)/(1 - transition_norm_fiber_length)) = "
             f"[0, {(1 - ylo) / (1 - x1)!r})", s)
    d = 0.05
    xm = 1 - d
    y1 = 1 - s * (xm - x1)
    knots = [(x0, ylo, 0.0),
             (0.5 * (x0 + x1), 0.5 * y1, 1.25 * y1 / (x1 - x0)),
             (0.5 * (x1 + xm), 0.5 * (1 + y1), s),
             (1.0, 1.0, 0.0),
             (0.5 * (1 + d + x3), 0.5, -1 / (x3 - 1 - 2 * d)),
             (x3, ylo, 0.0)]
    return _curve_from_knots(knots, [1.0] * 5, "opensim_active_force_length")


@functools.lru_cache(maxsize=256)
def fiber_force_length_curve(strain_at_zero_force: float = 0.0,
                             strain_at_one_norm_force: float = 0.7,
                             stiffness_at_low_force: float | None = None,
                             stiffness_at_one_norm_force: float | None = None,
                             curviness: float | None = None) -> SegmentedQuinticBezierCurve:
    """OpenSim's FiberForceLengthCurve (passive, x = l/lopt): 0 up to
    1 + strain_at_zero_force, 1 at 1 + strain_at_one_norm_force, linear beyond.
    The last three parameters are all given or all ``None`` (OpenSim's fitted
    curve: stiffnesses 0.2 and 2/(e1 - e0), curviness 0.75)."""
    e0, e1 = strain_at_zero_force, strain_at_one_norm_force
    _require(e1 > e0, "strain_at_one_norm_force",
             f"greater than strain_at_zero_force = {e0!r}", e1)
    k_low, k_iso, cv = _all_or_defaults(
        {"stiffness_at_low_force": stiffness_at_low_force,
         "stiffness_at_one_norm_force": stiffness_at_one_norm_force, "curviness": curviness},
        (0.2, 2.0 / (e1 - e0), 0.75), "fiber force-length")
    _require(k_iso > 1 / (e1 - e0), "stiffness_at_one_norm_force",
             f"greater than 1/(e1 - e0) = {1 / (e1 - e0)!r}", k_iso)
    _require(0 < k_low < 1 / (e1 - e0), "stiffness_at_low_force",
             f"in (0, 1/(e1 - e0)) = (0, {1 / (e1 - e0)!r})", k_low)
    x_zero, x_iso = 1 + e0, 1 + e1
    delta = min(0.1 / k_iso, 0.1 * (x_iso - x_zero))
    x_low = x_zero + delta
    knots = [(x_zero, 0.0, 0.0), (x_low, k_low * delta / 2, k_low), (x_iso, 1.0, k_iso)]
    return _curve_from_knots(knots, [cv, cv], "opensim_fiber_force_length")


@functools.lru_cache(maxsize=256)
def tendon_force_length_curve(strain_at_one_norm_force: float = 0.049,
                              stiffness_at_one_norm_force: float | None = None,
                              norm_force_at_toe_end: float | None = None,
                              curviness: float | None = None) -> SegmentedQuinticBezierCurve:
    """OpenSim's TendonForceLengthCurve (x = lT/T): 0 up to 1, a toe region up
    to ``norm_force_at_toe_end``, linear beyond (1 at 1 + strain_at_one_norm_force).
    The last three parameters are all given or all ``None`` (stiffness
    1.375/e0, toe force 2/3, curviness 0.5)."""
    e0 = strain_at_one_norm_force
    _require(e0 > 0, "strain_at_one_norm_force", "in (0, inf)", e0)
    k_iso, f_toe, cv = _all_or_defaults(
        {"stiffness_at_one_norm_force": stiffness_at_one_norm_force,
         "norm_force_at_toe_end": norm_force_at_toe_end, "curviness": curviness},
        (1.375 / e0, 2.0 / 3.0, 0.5), "tendon force-length")
    _require(0 < f_toe < 1, "norm_force_at_toe_end", "in (0, 1)", f_toe)
    _require(k_iso > 1 / e0, "stiffness_at_one_norm_force",
             f"greater than 1/strain_at_one_norm_force = {1 / e0!r}", k_iso)
    x_iso = 1 + e0
    x_toe = x_iso + (f_toe - 1) / k_iso
    x_foot = 1 + (x_toe - 1) / 10
    x_mid = x_iso + (f_toe / 2 - 1) / k_iso
    k_mid = (f_toe / 2) / (x_mid - x_foot)
    x_corner = 0.5 * (x_foot + x_mid)
    knots = [(1.0, 0.0, 0.0), (x_corner, k_mid * (x_corner - x_foot), k_mid),
             (x_toe, f_toe, k_iso)]
    return _curve_from_knots(knots, [cv, cv], "opensim_tendon_force_length")


def _force_velocity_knots(kC, kNC, kIso, kE, kNE, fE, concentric_curviness,
                          eccentric_curviness):
    """Knots and curvinesses of OpenSim's force-velocity curve (checked)."""
    _require(fE > 1, "max_eccentric_velocity_force_multiplier", "greater than 1", fE)
    _require(0 <= kC < 1, "concentric_slope_at_vmax", "in [0, 1)", kC)
    _require(kC < kNC <= 1, "concentric_slope_near_vmax",
             f"in (concentric_slope_at_vmax, 1] = ({kC!r}, 1]", kNC)
    _require(kIso > 1, "isometric_slope", "greater than 1", kIso)
    _require(0 <= kE < fE - 1, "eccentric_slope_at_vmax",
             f"in [0, max_eccentric_velocity_force_multiplier - 1) = [0, {fE - 1!r})", kE)
    _require(kE <= kNE < fE - 1, "eccentric_slope_near_vmax",
             f"in [eccentric_slope_at_vmax, max_eccentric_velocity_force_multiplier - 1) = "
             f"[{kE!r}, {fE - 1!r})", kNE)
    _require(0 <= concentric_curviness <= 1, "concentric_curviness", "in [0, 1]",
             concentric_curviness)
    _require(0 <= eccentric_curviness <= 1, "eccentric_curviness", "in [0, 1]",
             eccentric_curviness)
    knots = [(-1.0, 0.0, kC), (-0.9, 0.05 * (kC + kNC), kNC), (0.0, 1.0, kIso),
             (0.9, fE - 0.05 * (kE + kNE), kNE), (1.0, fE, kE)]
    curvinesses = [concentric_curviness] * 2 + [eccentric_curviness] * 2
    return knots, curvinesses


@functools.lru_cache(maxsize=256)
def force_velocity_curve(concentric_slope_at_vmax: float = 0.0,
                         concentric_slope_near_vmax: float = 0.25, isometric_slope: float = 5.0,
                         eccentric_slope_at_vmax: float = 0.0,
                         eccentric_slope_near_vmax: float = 0.15,
                         max_eccentric_velocity_force_multiplier: float = 1.4,
                         concentric_curviness: float = 0.6,
                         eccentric_curviness: float = 0.9) -> SegmentedQuinticBezierCurve:
    """OpenSim's ForceVelocityCurve (x = v/(lopt vmax), negative = shortening):
    0 at -1, 1 at 0, the eccentric multiplier at 1, linear beyond +-1."""
    knots, curvinesses = _force_velocity_knots(
        concentric_slope_at_vmax, concentric_slope_near_vmax, isometric_slope,
        eccentric_slope_at_vmax, eccentric_slope_near_vmax,
        max_eccentric_velocity_force_multiplier, concentric_curviness, eccentric_curviness)
    return _curve_from_knots(knots, curvinesses, "opensim_force_velocity")


@functools.lru_cache(maxsize=256)
def force_velocity_inverse_curve(concentric_slope_at_vmax: float = 0.1,
                                 concentric_slope_near_vmax: float = 0.25,
                                 isometric_slope: float = 5.0,
                                 eccentric_slope_at_vmax: float = 0.1,
                                 eccentric_slope_near_vmax: float = 0.15,
                                 max_eccentric_velocity_force_multiplier: float = 1.4,
                                 concentric_curviness: float = 0.6,
                                 eccentric_curviness: float = 0.9) -> SegmentedQuinticBezierCurve:
    """OpenSim's ForceVelocityInverseCurve: the force-velocity curve of the same
    parameters with x and y swapped (x = force multiplier, y = velocity).
    The end slopes must be positive (defaults 0.1, as OpenSim's)."""
    kC, kE = concentric_slope_at_vmax, eccentric_slope_at_vmax
    _require(kC > SIGNIFICANT_REAL, "concentric_slope_at_vmax", "positive", kC)
    _require(kE > SIGNIFICANT_REAL, "eccentric_slope_at_vmax", "positive", kE)
    _require(concentric_slope_near_vmax < 1, "concentric_slope_near_vmax", "less than 1",
             concentric_slope_near_vmax)
    forward = force_velocity_curve(
        kC, concentric_slope_near_vmax, isometric_slope, kE, eccentric_slope_near_vmax,
        max_eccentric_velocity_force_multiplier, concentric_curviness, eccentric_curviness)
    swapped = [QuinticBezierSegment(s.ys, s.xs) for s in forward.segments]
    return SegmentedQuinticBezierCurve(swapped, 1 / kC, 1 / kE,
                                       "opensim_force_velocity_inverse")
