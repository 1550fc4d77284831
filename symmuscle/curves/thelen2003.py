"""Thelen2003 curves as coded in ArtiSynth's ``Thelen2003AxialMuscle``.

Differences from the guide's text and from OpenSim are deliberate and follow
ArtiSynth: the passive curve's denominator is ``exp(kPE) - 1``, the
force-velocity ``beta`` uses ``1 + 1/Af`` (OpenSim: ``2 + 2/Af``, see
:func:`opensim_force_velocity`), and the
linear extrapolation of the force-velocity curve starts where fV reaches
``flen * fv_linear_extrap_threshold`` (default 0.99).
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import Value, law

TOE_FORCE = 0.33
TOE_SHAPE = 3.0


def tendon_toe_strain(fmax_tendon_strain: float) -> float:
    """eToe = 99 e0T e^3 / (166 e^3 - 67): strain where the tendon turns linear."""
    exp3 = math.exp(3.0)
    return (99.0 * fmax_tendon_strain * exp3) / (166.0 * exp3 - 67.0)


def tendon_linear_stiffness(fmax_tendon_strain: float) -> float:
    """kLin = 0.67 / (e0T - eToe): normalized stiffness of the linear region."""
    return 0.67 / (fmax_tendon_strain - tendon_toe_strain(fmax_tendon_strain))


@law
def active_force_length(ln: Value, k_shape_active: Value = 0.45) -> Value:
    """fL = exp(-(ln - 1)^2 / gamma), with no cut-off."""
    return ca.exp(-(ln - 1.0) ** 2 / k_shape_active)


@law
def passive_force_length(ln: Value, k_shape_passive: Value = 5.0,
                         fmax_muscle_strain: Value = 0.6) -> Value:
    """fP = (exp(kPE (ln - 1)/e0M) - 1) / (exp(kPE) - 1) for ln >= 1, else 0
    (exponential throughout: no linear extension)."""
    value = (ca.exp(k_shape_passive * (ln - 1.0) / fmax_muscle_strain) - 1.0) / (
        ca.exp(k_shape_passive) - 1.0)
    return ca.if_else(ln >= 1.0, value, 0)


@law
def tendon_force_length(ltn: Value, fmax_tendon_strain: float = 0.04) -> Value:
    """fT with x = ltn - 1: 0 for x <= 0; 0.33 (exp(3 x/eToe) - 1)/(e^3 - 1) up to
    eToe; kLin (x - eToe) + 0.33 beyond."""
    e_toe = tendon_toe_strain(fmax_tendon_strain)
    k_lin = tendon_linear_stiffness(fmax_tendon_strain)
    x = ltn - 1.0
    toe = (TOE_FORCE / (math.exp(TOE_SHAPE) - 1.0)) * (ca.exp(TOE_SHAPE * x / e_toe) - 1.0)
    linear = k_lin * (x - e_toe) + TOE_FORCE
    return ca.if_else(x > e_toe, linear, ca.if_else(x > 0.0, toe, 0))


def _raw_force_velocity(vn, alpha, beta, af, flen):
    shortening = (alpha + vn) / (alpha - vn / af)
    lengthening = (beta + vn * flen) / (beta + vn)
    return ca.if_else(vn < 0, shortening, lengthening)


@law
def force_velocity(vn: Value, activation: Value, af: Value = 0.25, flen: Value = 1.4,
                   fv_linear_extrap_threshold: Value = 0.99) -> Value:
    """fV(vn, a), with alpha = 0.25 + 0.75 a and beta = alpha (flen - 1)/(1 + 1/af):
    0 below vn = -alpha; (alpha + vn)/(alpha - vn/af) for shortening;
    (beta + vn flen)/(beta + vn) for lengthening, continued linearly beyond the
    velocity where fV reaches flen * fv_linear_extrap_threshold."""
    return _force_velocity(vn, activation, af, flen, fv_linear_extrap_threshold, 1 + 1 / af)


def _force_velocity(vn, activation, af, flen, fv_linear_extrap_threshold, beta_denominator):
    """The curve of :func:`force_velocity` with beta = alpha (flen - 1)/beta_denominator."""
    alpha = 0.25 + 0.75 * activation
    beta = alpha * (flen - 1) / beta_denominator
    fv_threshold = flen * fv_linear_extrap_threshold
    v_high = beta * (fv_threshold - 1) / (flen - fv_threshold)
    slope_high = beta * (flen - 1) / (beta + v_high) ** 2
    raw = _raw_force_velocity(vn, alpha, beta, af, flen)
    extrapolated = fv_threshold + slope_high * (vn - v_high)
    return ca.if_else(vn < -alpha, 0, ca.if_else(vn > v_high, extrapolated, raw))


@law
def opensim_force_velocity(vn: Value, activation: Value, af: Value = 0.25, flen: Value = 1.4,
                           fv_linear_extrap_threshold: Value = 0.95) -> Value:
    """fV(vn, a) of OpenSim's Thelen2003Muscle: the curve of :func:`force_velocity`
    with beta = alpha (flen - 1)/(2 + 2/af), continued below vn = -alpha with
    its slope there, 1/(alpha (1 + 1/af)), into negative values, as OpenSim's
    inverse extrapolates."""
    alpha = 0.25 + 0.75 * activation
    below = (vn + alpha) / (alpha * (1 + 1 / af))
    curve = _force_velocity(vn, activation, af, flen, fv_linear_extrap_threshold, 2 + 2 / af)
    return ca.if_else(vn < -alpha, below, curve)
