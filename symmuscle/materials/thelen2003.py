"""Thelen2003AxialMuscle (manual 4.5.4.2)."""

from __future__ import annotations

from ..curves import thelen2003
from ..evaluation import is_symbolic
from .equilibrium import EquilibriumAxialMuscle
from .properties import Property, Range


class Thelen2003AxialMuscle(EquilibriumAxialMuscle):
    """Thelen (2003) muscle with the curves of :mod:`symmuscle.curves.thelen2003`
    (as coded in ArtiSynth, which differs from OpenSim's Thelen2003Muscle in the
    force-velocity ``beta`` and the extrapolation threshold).

    ``Thelen2003AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0)``;
    the muscle length starts at 0, as in ArtiSynth.  Compliant-tendon stepping
    and the symbolic residual: see :class:`EquilibriumAxialMuscle`.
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

    def check_properties(self):
        super().check_properties()
        flen, threshold = self.flen, self.fv_linear_extrap_threshold
        if not (is_symbolic(flen) or is_symbolic(threshold)) and flen * threshold <= 1:
            raise ValueError(
                "Thelen2003AxialMuscle.fv_linear_extrap_threshold must be in "
                f"(1/flen, 1) = ({1 / flen!r}, 1), got {threshold!r}")

    def active_force_length(self, ln):
        return thelen2003.active_force_length(ln, self.k_shape_active)

    def passive_force_length(self, ln):
        return thelen2003.passive_force_length(ln, self.k_shape_passive, self.fmax_muscle_strain)

    def force_velocity(self, vn, activation):
        return thelen2003.force_velocity(vn, activation, self.af, self.flen,
                                         self.fv_linear_extrap_threshold)

    def tendon_force_length(self, ltn):
        return thelen2003.tendon_force_length(ltn, self.fmax_tendon_strain)
