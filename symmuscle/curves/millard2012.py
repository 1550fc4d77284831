"""Millard2012 default curves as ArtiSynth builds them: cubic Hermite splines.

These are ArtiSynth's cubic approximations of the quintic Bezier curves of
OpenSim's ``Millard2012EquilibriumMuscle``; knot tables as printed by
ArtiSynth's ``Millard2012AxialMuscle.getDefault*Curve()``.  They differ from
OpenSim's curves by up to about 0.06 (force-velocity), and the active curve
reaches 0 at its ends where OpenSim's has a floor of 0.1.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from ..evaluation import Value, law
from .hermite import CubicHermiteSpline1d

#: Active force-length knots (normalized fibre length, force, slope).
ACTIVE_FORCE_LENGTH_KNOTS = (
    (0.4441, 0.0, 0.0),
    (0.73, 0.7673679999999999, 0.8616),
    (1.0, 1.0, 0.0),
    (1.8123, 0.0, 0.0),
)

#: Passive force-length knots; 0 below 1, linear (slope 2.857) above 1.7.
PASSIVE_FORCE_LENGTH_KNOTS = (
    (1.0, 0.0, 0.0),
    (1.0181511604389806, 6.684166233890829e-4, 0.10534249211050925),
    (1.035, 0.00349999999999997, 0.2),
    (1.3848040888589446, 0.2383687475707826, 1.5695245928119066),
    (1.7, 1.0, 2.857142857142857),
)

#: Force-velocity knots (normalized fibre velocity, force multiplier, slope).
FORCE_VELOCITY_KNOTS = (
    (-1.0, 0.0, 0.01),
    (-0.9, 0.012999999999999998, 0.25),
    (-0.3208421052631579, 0.2629717727300709, 0.7948374269005851),
    (0.0, 1.0, 5.0),
    (0.10597938144329894, 1.2062177027423617, 0.4019299987272502),
    (0.9, 1.392, 0.15),
    (1.0, 1.4, 0.01),
)

#: Tendon force-length knots (normalized tendon length); linear (slope 1.375/0.049) above 1.049.
TENDON_FORCE_LENGTH_KNOTS = (
    (1.0, 0.0, 0.0),
    (1.0144772727272726, 0.16666666666666666, 15.48205489092198),
    (1.037121212121212, 0.6666666666666666, 28.06122448979592),
    (1.049, 1.0, 28.06122448979592),
)

active_force_length_curve = CubicHermiteSpline1d(ACTIVE_FORCE_LENGTH_KNOTS, "millard_fl")
passive_force_length_curve = CubicHermiteSpline1d(PASSIVE_FORCE_LENGTH_KNOTS, "millard_fp")
force_velocity_curve = CubicHermiteSpline1d(FORCE_VELOCITY_KNOTS, "millard_fv")
tendon_force_length_curve = CubicHermiteSpline1d(TENDON_FORCE_LENGTH_KNOTS, "millard_ft")


@law
def active_force_length(ln: Value) -> Value:
    """fL(ln): active force-length multiplier at normalized fibre length ``ln``."""
    return active_force_length_curve(ln)


@law
def passive_force_length(ln: Value) -> Value:
    """fP(ln): normalized passive fibre force at normalized fibre length ``ln``."""
    return passive_force_length_curve(ln)


@law
def force_velocity(vn: Value) -> Value:
    """fV(vn): force-velocity multiplier; 0 for ``vn < -1`` (faster shortening
    than the maximum contraction velocity), 1.4 + 0.01 (vn - 1) above 1."""
    return ca.if_else(vn < -1, 0, force_velocity_curve(vn))


@law
def tendon_force_length(ltn: Value) -> Value:
    """fT(ltn): normalized tendon force at normalized tendon length ``ltn``."""
    return tendon_force_length_curve(ltn)


def tendon_force_at_toe_stiffness(stiffness: float) -> float:
    """The normalized tendon force where the tendon curve's slope dfT/dltn first
    reaches ``stiffness``: on the first toe segment, which starts at slack with
    slope 0 (``fT = a2 s^2 + a3 s^3``, ``s = ltn - 1``), the root of
    ``3 a3 s^2 + 2 a2 s = stiffness`` nearest 0.  ``stiffness`` must be in
    (0, the slope at the segment's end]."""
    end_slope = TENDON_FORCE_LENGTH_KNOTS[1][2]
    if not 0 < stiffness <= end_slope:
        raise ValueError(f"stiffness must be in (0, {end_slope!r}], got {stiffness!r}")
    a2, a3 = tendon_force_length_curve.cubic_coefficients(0)
    s = 2 * stiffness / (2 * a2 + math.sqrt(4 * a2 * a2 + 12 * a3 * stiffness))
    return (a3 * s + a2) * s * s


@functools.lru_cache(maxsize=64)
def regularized_tendon_force_length_curve(transition_strain: float) -> CubicHermiteSpline1d:
    """The tendon curve of a model DAE's slack regularization
    (:mod:`symmuscle.materials.equilibrium`, ``e0 = transition_strain``) as one
    increasing spline: linear with slope ``k = fT(1 + e0)/e0`` below slack
    (``fR = k e``, the slack branch while ``l > T``), the cubic Hermite band
    from ``(1, 0, k)`` to ``(1 + e0, fT(1 + e0), fT'(1 + e0))``, then the tendon
    curve itself (its cubic pieces beyond ``1 + e0`` are the same polynomials
    written from the new knot).  ``transition_strain`` in (0, 0.1]."""
    e0 = float(transition_strain)
    if not 0 < e0 <= 0.1:
        raise ValueError(f"transition_strain must be in (0, 0.1], got {transition_strain!r}")
    knee = 1.0 + e0
    force = float(tendon_force_length_curve(knee))
    slope = float(tendon_force_length_curve.slope(knee))
    knots = [(1.0, 0.0, force / e0), (knee, force, slope)]
    knots += [knot for knot in TENDON_FORCE_LENGTH_KNOTS if knot[0] > knee]
    return CubicHermiteSpline1d(knots, "millard_ft_regularized")
