"""How OpenSim muscle properties map onto symmuscle material properties."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..materials import (DeGrooteFregly2016AxialMuscle, Millard2012AxialMuscle,
                         Thelen2003AxialMuscle)

# ---------------------------------------------------------------------------
# Property mapping
# ---------------------------------------------------------------------------

def parse_float(text: str) -> float:
    """The finite float of ``text`` (``ValueError`` if unreadable or not finite)."""
    value = float(text)
    if not math.isfinite(value):
        raise ValueError("not finite")
    return value


def parse_bool(text: str) -> bool:
    """``true``/``1`` or ``false``/``0`` (any case) as a bool (``ValueError`` otherwise)."""
    lowered = text.strip().lower()
    if lowered in ("true", "1"):
        return True
    if lowered in ("false", "0"):
        return False
    raise ValueError("not true or false")


def _parse_mode(text: str) -> str:
    """tendon_compliance_dynamics_mode: 'implicit' or 'explicit'."""
    mode = text.strip()
    if mode not in ("implicit", "explicit"):
        raise ValueError("not 'implicit' or 'explicit'")
    return mode


@dataclass(frozen=True)
class _Mapping:
    """One OpenSim property and the material property it sets."""
    opensim: str
    symmuscle: str | None          # None: read, but not a material property
    parse: Callable[[str], object]
    kind: str                      # for error messages
    to_material: Callable[[object], object] = lambda value: value


_COMMON_MAPPINGS = [
    _Mapping("max_isometric_force", "max_iso_force", parse_float, "a number"),
    _Mapping("optimal_fiber_length", "opt_fibre_length", parse_float, "a number"),
    _Mapping("tendon_slack_length", "tendon_slack_length", parse_float, "a number"),
    _Mapping("pennation_angle_at_optimal", "opt_pennation_angle", parse_float, "a number"),
    _Mapping("max_contraction_velocity", "max_contraction_velocity", parse_float,
             "a number"),
    _Mapping("ignore_tendon_compliance", "rigid_tendon", parse_bool, "true or false"),
]
_DAMPING = _Mapping("fiber_damping", "fibre_damping", parse_float, "a number")
_ACTIVATION_SWITCH = _Mapping("ignore_activation_dynamics", None, parse_bool,
                              "true or false")
_TIME_CONSTANTS = [
    _Mapping("activation_time_constant", None, parse_float, "a number"),
    _Mapping("deactivation_time_constant", None, parse_float, "a number"),
]


def _floats(pairs):
    return [_Mapping(o, s, parse_float, "a number") for o, s in pairs]


def _curve(curve, pairs):
    """Properties of a Millard2012 curve element (``curve/property`` paths); an
    empty optional property is dropped when the file is read (OpenSim then fits
    it), so a property that is present is a number."""
    return [_Mapping(f"{curve}/{o}", s, parse_float, "a number") for o, s in pairs]


#: Millard2012EquilibriumMuscle's curve objects -> the material's curve properties.
_MILLARD_CURVES = (
    _curve("ActiveForceLengthCurve", [
        ("min_norm_active_fiber_length", "active_min_norm_fibre_length"),
        ("transition_norm_fiber_length", "active_transition_norm_fibre_length"),
        ("max_norm_active_fiber_length", "active_max_norm_fibre_length"),
        ("shallow_ascending_slope", "active_shallow_ascending_slope"),
        ("minimum_value", "active_minimum_value")])
    + _curve("FiberForceLengthCurve", [
        ("strain_at_zero_force", "passive_strain_at_zero_force"),
        ("strain_at_one_norm_force", "passive_strain_at_one_norm_force"),
        ("stiffness_at_low_force", "passive_stiffness_at_low_force"),
        ("stiffness_at_one_norm_force", "passive_stiffness_at_one_norm_force"),
        ("curviness", "passive_curviness")])
    + _curve("TendonForceLengthCurve", [
        ("strain_at_one_norm_force", "tendon_strain_at_one_norm_force"),
        ("stiffness_at_one_norm_force", "tendon_stiffness_at_one_norm_force"),
        ("norm_force_at_toe_end", "tendon_norm_force_at_toe_end"),
        ("curviness", "tendon_curviness")])
    + _curve("ForceVelocityCurve", [
        ("concentric_slope_at_vmax", "fv_concentric_slope_at_vmax"),
        ("concentric_slope_near_vmax", "fv_concentric_slope_near_vmax"),
        ("isometric_slope", "fv_isometric_slope"),
        ("eccentric_slope_at_vmax", "fv_eccentric_slope_at_vmax"),
        ("eccentric_slope_near_vmax", "fv_eccentric_slope_near_vmax"),
        ("max_eccentric_velocity_force_multiplier", "fv_max_eccentric_force_multiplier"),
        ("concentric_curviness", "fv_concentric_curviness"),
        ("eccentric_curviness", "fv_eccentric_curviness")])
)

#: Child elements of a Millard2012EquilibriumMuscle holding its curves.
MILLARD_CURVE_TAGS = ("ActiveForceLengthCurve", "FiberForceLengthCurve",
                      "TendonForceLengthCurve", "ForceVelocityCurve")

_OPENSIM_LIMITS = _floats([("minimum_activation", "minimum_activation"),
                           ("maximum_pennation_angle", "maximum_pennation_angle")])


def _opensim_millard():
    """The material of an imported Millard2012EquilibriumMuscle."""
    return Millard2012AxialMuscle(curves="opensim")


def _opensim_thelen():
    """The material of an imported Thelen2003Muscle."""
    return Thelen2003AxialMuscle(curves="opensim")


#: Per OpenSim class: the symmuscle material (class or factory) and the
#: property mappings (``curve/property`` for properties of a curve object).
SUPPORTED_CLASSES = {
    "Millard2012EquilibriumMuscle": (
        _opensim_millard, _COMMON_MAPPINGS + [_DAMPING] + _OPENSIM_LIMITS + _MILLARD_CURVES),
    "Thelen2003Muscle": (_opensim_thelen, _COMMON_MAPPINGS + _OPENSIM_LIMITS + _floats([
        ("FmaxTendonStrain", "fmax_tendon_strain"),
        ("FmaxMuscleStrain", "fmax_muscle_strain"),
        ("KshapeActive", "k_shape_active"),
        ("KshapePassive", "k_shape_passive"),
        ("Af", "af"),
        ("Flen", "flen"),
        ("fv_linear_extrap_threshold", "fv_linear_extrap_threshold"),
    ])),
    "DeGrooteFregly2016Muscle": (DeGrooteFregly2016AxialMuscle, _COMMON_MAPPINGS + [
        _DAMPING,
        *_floats([
            ("tendon_strain_at_one_norm_force", "tendon_strain_at_one_norm_force"),
            ("passive_fiber_strain_at_one_norm_force",
             "passive_fibre_strain_at_one_norm_force"),
            ("active_force_width_scale", "active_force_width_scale"),
            ("activation_time_constant", "activation_time_constant"),
            ("deactivation_time_constant", "deactivation_time_constant"),
            ("activation_dynamics_smoothing", "activation_dynamics_smoothing"),
        ]),
        _Mapping("ignore_passive_fiber_force", "ignore_passive_fibre_force", parse_bool,
                 "true or false"),
        _Mapping("tendon_compliance_dynamics_mode", "tendon_force_state", _parse_mode,
                 "'implicit' or 'explicit'", to_material=lambda mode: mode == "implicit"),
        # Used by muscle_from_osim (the Muscle's activation dynamics).
        _ACTIVATION_SWITCH,
    ]),
}

#: Properties read for every class but not set on the material (activation).
ACTIVATION_MAPPINGS = [_ACTIVATION_SWITCH] + _TIME_CONSTANTS

#: Child elements read by the path reader, never listed as ignored.
PATH_TAGS = ("GeometryPath",)
