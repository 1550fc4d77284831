"""Blemker (2005) along-fibre curves, as in ArtiSynth's ``BlemkerAxialMuscle``.

Both curves take the muscle length ``l`` and the optimal length ``opt_length``;
the branch tests compare ``l`` with multiples of ``opt_length`` exactly as
ArtiSynth does, and the curve formulas use ``lam = l / opt_length``.
"""

from __future__ import annotations

import casadi as ca

from ..evaluation import Value, law


@law
def active_force_length(l: Value, opt_length: Value = 1.0) -> Value:
    """Manual eq. (4.9) with the squares of ArtiSynth's code:
    9 (lam - 0.4)^2 up to 0.6 lopt, 1 - 4 (1 - lam)^2 below 1.4 lopt,
    9 (lam - 1.6)^2 above, and 0 outside [0.4, 1.6] lopt."""
    lam = l / opt_length
    rising = 9 * (lam - 0.4) ** 2
    middle = 1 - 4 * (1 - lam) ** 2
    falling = 9 * (lam - 1.6) ** 2
    inside = ca.if_else(l <= 0.6 * opt_length, rising,
                        ca.if_else(l < 1.4 * opt_length, middle, falling))
    outside = ca.logic_or(l < 0.4 * opt_length, l > 1.6 * opt_length)
    return ca.if_else(outside, 0, inside)


@law
def passive_force_length(l: Value, opt_length: Value = 1.0, max_length: Value = 1.4,
                         exp_stress_coeff: Value = 0.05,
                         uncrimping_factor: Value = 6.6) -> Value:
    """Manual eq. (4.10): 0 for l <= lopt; P1 (exp(P2 (lam - 1)) - 1) up to
    ``max_length``; beyond it the tangent line P3 lam + P4 with
    P3 = P1 P2 exp(P2 (lmax/lopt - 1)), P4 = P1 (exp(P2 (lmax/lopt - 1)) - 1) - P3 lmax/lopt."""
    p1, p2 = exp_stress_coeff, uncrimping_factor
    lam = l / opt_length
    exp_max = ca.exp(p2 * (max_length / opt_length - 1))
    p3 = p1 * p2 * exp_max
    p4 = p1 * (exp_max - 1) - p3 * max_length / opt_length
    exponential = p1 * (ca.exp(p2 * (lam - 1)) - 1)
    return ca.if_else(l <= opt_length, 0,
                      ca.if_else(l <= max_length, exponential, p3 * lam + p4))
