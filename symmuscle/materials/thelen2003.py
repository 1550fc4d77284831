"""Thelen2003AxialMuscle (manual 4.5.4.2)."""

from __future__ import annotations

import math

from ..curves import thelen2003
from ..evaluation import Value, is_symbolic
from .equilibrium import EquilibriumAxialMuscle
from .opensim_rules import OpenSimRules
from .properties import Property, Range

#: OpenSim's defaults of the settings ``curves="opensim"`` applies.
OPENSIM_SETTINGS = {"minimum_activation": 0.01,
                    "maximum_pennation_angle": math.acos(0.1),
                    "fv_linear_extrap_threshold": 0.95}


class Thelen2003AxialMuscle(OpenSimRules, EquilibriumAxialMuscle):
    """Thelen (2003) muscle with the curves of :mod:`symmuscle.curves.thelen2003`.

    ``Thelen2003AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0,
    curves="artisynth")``; the muscle length starts at 0, as in ArtiSynth.
    Compliant-tendon stepping and the symbolic residual: see
    :class:`EquilibriumAxialMuscle`.

    ``curves="artisynth"`` (the default): the curves as coded in ArtiSynth.
    ``curves="opensim"`` (property ``opensim_curves``): OpenSim's
    Thelen2003Muscle, whose force-velocity ``beta`` uses 2 + 2/Af instead of
    1 + 1/Af and which continues linearly (negative) below vn = -alpha
    (:func:`symmuscle.curves.thelen2003.opensim_force_velocity`), with
    OpenSim's activation floor, pennation limit and minimum fibre length
    (:class:`~symmuscle.materials.opensim_rules.OpenSimRules`); it also sets
    OpenSim's defaults ``minimum_activation`` 0.01, ``maximum_pennation_angle``
    acos(0.1) and ``fv_linear_extrap_threshold`` 0.95.
    """

    fmax_tendon_strain = Property(0.04, "tendon strain at maximum isometric force e0T",
                                  Range(0.0, low_open=True))
    fmax_muscle_strain = Property(0.6, "passive fibre strain at maximum isometric force e0M",
                                  Range(0.0, low_open=True))
    k_shape_active = Property(0.45, "active force-length shape factor gamma",
                              Range(0.0, low_open=True), artisynth="kShapeActive")
    k_shape_passive = Property(5.0, "passive force-length shape factor kPE",
                               Range(0.0, low_open=True), artisynth="kShapePassive")
    af = Property(0.25, "force-velocity shape factor Af", Range(0.0, low_open=True))
    flen = Property(1.4, "maximum normalized lengthening force", Range(1.0, low_open=True))
    fv_linear_extrap_threshold = Property(
        0.99, "fraction of flen beyond which fV continues linearly",
        Range(0.0, 1.0, low_open=True, high_open=True))

    def __init__(self, fmax=1000.0, lopt=0.1, tslack=0.2, opt_pen_ang=0.0, curves="artisynth"):
        super().__init__(fmax, lopt, tslack, opt_pen_ang)
        self._set_curves(curves, OPENSIM_SETTINGS)

    def check_properties(self) -> None:
        super().check_properties()
        flen, threshold = self.flen, self.fv_linear_extrap_threshold
        if not (is_symbolic(flen) or is_symbolic(threshold)) and flen * threshold <= 1:
            raise ValueError(
                "Thelen2003AxialMuscle.fv_linear_extrap_threshold must be in "
                f"(1/flen, 1) = ({1 / flen!r}, 1), got {threshold!r}")

    def active_force_length(self, ln: Value) -> Value:
        return thelen2003.active_force_length(ln, self.k_shape_active)

    def passive_force_length(self, ln: Value) -> Value:
        return thelen2003.passive_force_length(ln, self.k_shape_passive, self.fmax_muscle_strain)

    def force_velocity(self, vn: Value, activation: Value) -> Value:
        law = thelen2003.opensim_force_velocity if self.opensim_curves \
            else thelen2003.force_velocity
        return law(vn, activation, self.af, self.flen, self.fv_linear_extrap_threshold)

    def tendon_force_length(self, ltn: Value) -> Value:
        return thelen2003.tendon_force_length(ltn, self.fmax_tendon_strain)
