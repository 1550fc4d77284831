"""Millard2012AxialMuscle (manual 4.5.4.1)."""

from __future__ import annotations

from ..curves import millard2012
from .equilibrium import EquilibriumAxialMuscle


class Millard2012AxialMuscle(EquilibriumAxialMuscle):
    """OpenSim's default Millard2012EquilibriumMuscle with ArtiSynth's cubic
    Hermite curves (:mod:`symmuscle.curves.millard2012`).  No bias activation
    is needed: excitation 0 is valid.

    ``Millard2012AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0)``.
    """

    def active_force_length(self, ln):
        return millard2012.active_force_length(ln)

    def passive_force_length(self, ln):
        return millard2012.passive_force_length(ln)

    def force_velocity(self, vn, activation):
        return millard2012.force_velocity(vn)

    def tendon_force_length(self, ltn):
        return millard2012.tendon_force_length(ltn)
