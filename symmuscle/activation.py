"""First-order activation dynamics (De Groote et al. 2016, as OpenSim's
DeGrooteFregly2016Muscle): a smooth switch between an activation time
constant and a slower deactivation one,

    f = tanh(b (e - a)) / 2,   z = 1/2 + 3a/2,
    da/dt = ((f + 1/2) / (tau_a z) + (1/2 - f) z / tau_d) (e - a).

:func:`opensim_activation_rate` is the law of OpenSim's
Millard2012EquilibriumMuscle and Thelen2003Muscle, the sharp-switch limit of
the same with an activation floor.
"""

from __future__ import annotations

import casadi as ca

from .evaluation import Value


def activation_rate(excitation: Value, activation: Value,
                    activation_time_constant: Value = 0.015,
                    deactivation_time_constant: Value = 0.060, smoothing: Value = 0.1) -> Value:
    """da/dt for excitation ``e`` and activation ``a`` (CasADi expressions or numbers)."""
    e, a = excitation, activation
    f = 0.5 * ca.tanh(smoothing * (e - a))
    z = 0.5 + 1.5 * a
    return ((f + 0.5) / (activation_time_constant * z)
            + (0.5 - f) * z / deactivation_time_constant) * (e - a)


def opensim_activation_rate(excitation: Value, activation: Value,
                            activation_time_constant: Value = 0.01,
                            deactivation_time_constant: Value = 0.04,
                            minimum_activation: Value = 0.01) -> Value:
    """da/dt of OpenSim's Millard2012EquilibriumMuscle and Thelen2003Muscle:
    with ac = a clamped to [minimum_activation, 1] and z = 1/2 + 3 ac/2,
    (e - ac)/(tau_a z) when e > ac, else (e - ac) z / tau_d (e is not clamped)."""
    e = excitation
    a = ca.fmin(ca.fmax(activation, minimum_activation), 1)
    z = 0.5 + 1.5 * a
    return ca.if_else(e > a, (e - a) / (activation_time_constant * z),
                      (e - a) * z / deactivation_time_constant)
