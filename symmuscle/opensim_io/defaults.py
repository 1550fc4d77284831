"""OpenSim 4.6 defaults of the muscle properties the importer maps."""

from __future__ import annotations

# ---------------------------------------------------------------------------
# OpenSim 4.6 defaults (read from OpenSim 4.6 by instantiating each class and
# printing its properties; hard-coded here so that OpenSim is never needed)
# ---------------------------------------------------------------------------

_COMMON_DEFAULTS = {
    "max_isometric_force": 1000.0,
    "optimal_fiber_length": 0.1,
    "tendon_slack_length": 0.2,
    "pennation_angle_at_optimal": 0.0,
    "max_contraction_velocity": 10.0,
    "ignore_tendon_compliance": False,
    "ignore_activation_dynamics": False,
}

#: OpenSim 4.6 defaults of the properties this module reads, per class.
OPENSIM_DEFAULTS = {
    "Millard2012EquilibriumMuscle": {
        **_COMMON_DEFAULTS,
        "fiber_damping": 0.1,
        "activation_time_constant": 0.01,
        "deactivation_time_constant": 0.04,
        "minimum_activation": 0.01,
        "maximum_pennation_angle": 1.4706289056333368,     # acos(0.1)
    },
    "Thelen2003Muscle": {
        **_COMMON_DEFAULTS,
        "FmaxTendonStrain": 0.04,
        "FmaxMuscleStrain": 0.6,
        "KshapeActive": 0.45,
        "KshapePassive": 5.0,
        "Af": 0.25,
        "Flen": 1.4,
        "fv_linear_extrap_threshold": 0.95,
        "activation_time_constant": 0.015,
        "deactivation_time_constant": 0.05,
        "minimum_activation": 0.01,
        "maximum_pennation_angle": 1.4706289056333368,     # acos(0.1)
    },
    "DeGrooteFregly2016Muscle": {
        **_COMMON_DEFAULTS,
        "fiber_damping": 0.0,
        "tendon_strain_at_one_norm_force": 0.049,
        "passive_fiber_strain_at_one_norm_force": 0.6,
        "active_force_width_scale": 1.0,
        "activation_time_constant": 0.015,
        "deactivation_time_constant": 0.06,
        "activation_dynamics_smoothing": 0.1,
        "ignore_passive_fiber_force": False,
        "tendon_compliance_dynamics_mode": "explicit",
    },
}

#: OpenSim 4.6 defaults of the Millard2012 curve objects (None: optional
#: property, unset by default, computed by OpenSim from the others).
MILLARD_CURVE_DEFAULTS = {
    "ActiveForceLengthCurve": {
        "min_norm_active_fiber_length": 0.4441, "transition_norm_fiber_length": 0.73,
        "max_norm_active_fiber_length": 1.8123, "shallow_ascending_slope": 0.8616,
        "minimum_value": 0.1},
    "ForceVelocityCurve": {
        "concentric_slope_at_vmax": 0.0, "concentric_slope_near_vmax": 0.25,
        "isometric_slope": 5.0, "eccentric_slope_at_vmax": 0.0,
        "eccentric_slope_near_vmax": 0.15, "max_eccentric_velocity_force_multiplier": 1.4,
        "concentric_curviness": 0.6, "eccentric_curviness": 0.9},
    "FiberForceLengthCurve": {
        "strain_at_zero_force": 0.0, "strain_at_one_norm_force": 0.7,
        "stiffness_at_low_force": None, "stiffness_at_one_norm_force": None,
        "curviness": None},
    "TendonForceLengthCurve": {
        "strain_at_one_norm_force": 0.049, "stiffness_at_one_norm_force": None,
        "norm_force_at_toe_end": None, "curviness": None},
}


#: Defaults of the curve properties the importer reads, per class, by
#: ``curve/property`` path (the curve objects are child elements of the muscle).
OPENSIM_CURVE_DEFAULTS = {
    "Millard2012EquilibriumMuscle": {
        f"{curve}/{name}": value
        for curve, properties in MILLARD_CURVE_DEFAULTS.items()
        for name, value in properties.items()},
}
