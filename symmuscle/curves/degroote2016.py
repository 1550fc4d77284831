"""DeGrooteFregly2016 curves with OpenSim's constants (for parity with Moco).

All are smooth (no branches), which suits gradient-based optimal control.
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import Value, law

#: (b1, b2, b3, b4) of the three Gaussian-like terms of the active curve.
ACTIVE_FORCE_LENGTH_TERMS = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)
#: Force-velocity constants d1..d4.
FORCE_VELOCITY_D = (-0.3211346127989808, -8.149, -0.374, 0.8825327733249912)
#: Passive curve shape factor and the fibre length where it is zero.
PASSIVE_SHAPE = 4.0
MIN_NORM_FIBRE_LENGTH = 0.2
#: Tendon curve constants c1, c2, c3.
TENDON_C = (0.2, 1.0, 0.2)


@law
def active_force_length(ln: Value, active_force_width_scale: Value = 1.0) -> Value:
    """Sum of three terms b1 exp(-0.5 (x - b2)^2 / (b3 + b4 x)^2), with
    x = (ln - 1)/width_scale + 1 (width scale 1 by default)."""
    x = (ln - 1.0) / active_force_width_scale + 1.0
    total = 0
    for b1, b2, b3, b4 in ACTIVE_FORCE_LENGTH_TERMS:
        total = total + b1 * ca.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2)
    return total


@law
def force_velocity(vn: Value) -> Value:
    """fV = d1 asinh(d2 vn + d3) + d4, with asinh written as log(t + sqrt(t^2 + 1))."""
    d1, d2, d3, d4 = FORCE_VELOCITY_D
    t = d2 * vn + d3
    return d1 * ca.log(t + ca.sqrt(t * t + 1.0)) + d4


@law
def force_velocity_inverse(fv: Value) -> Value:
    """The normalized fibre velocity at which the force-velocity multiplier is ``fv``."""
    d1, d2, d3, d4 = FORCE_VELOCITY_D
    return (ca.sinh((fv - d4) / d1) - d3) / d2


@law
def passive_force_length(ln: Value, passive_fibre_strain: Value = 0.6) -> Value:
    """(exp(kPE (ln - 1)/e0) - offset)/(exp(kPE) - offset), offset =
    exp(kPE (0.2 - 1)/e0): zero at ln = 0.2, kPE = 4."""
    k = PASSIVE_SHAPE
    offset = ca.exp(k * (MIN_NORM_FIBRE_LENGTH - 1.0) / passive_fibre_strain)
    return (ca.exp(k * (ln - 1.0) / passive_fibre_strain) - offset) / (math.exp(k) - offset)


def tendon_shape(tendon_strain: float) -> float:
    """kT = ln((1 + c3)/c1)/(1 + eT - c2): fT(1 + eT) = 1."""
    c1, c2, c3 = TENDON_C
    return math.log((1.0 + c3) / c1) / (1.0 + tendon_strain - c2)


@law
def tendon_force_length(ltn: Value, tendon_strain: float = 0.049) -> Value:
    """fT = c1 exp(kT (ltn - c2)) - c3 (slightly negative at ltn = 1)."""
    c1, c2, c3 = TENDON_C
    return c1 * ca.exp(tendon_shape(tendon_strain) * (ltn - c2)) - c3


@law
def tendon_force_length_inverse(ft: Value, tendon_strain: float = 0.049) -> Value:
    """The normalized tendon length at which the normalized tendon force is ``ft``."""
    c1, c2, c3 = TENDON_C
    return ca.log((ft + c3) / c1) / tendon_shape(tendon_strain) + c2
