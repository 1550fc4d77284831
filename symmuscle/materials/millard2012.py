"""Millard2012AxialMuscle (manual 4.5.4.1)."""

from __future__ import annotations

import math

from ..curves import millard2012
from .equilibrium import EquilibriumAxialMuscle


class Millard2012AxialMuscle(EquilibriumAxialMuscle):
    """OpenSim's default Millard2012EquilibriumMuscle with ArtiSynth's cubic
    Hermite curves (:mod:`symmuscle.curves.millard2012`).  No bias activation
    is needed: excitation 0 is valid, with a rigid or a compliant tendon.

    ``Millard2012AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0)``.
    As ArtiSynth's four-argument constructor, the muscle length starts at
    lo cos(phi_o) (it only matters until the first ``compute_f``, which
    initializes the compliant-tendon state from its own arguments).
    """

    def __init__(self, fmax=1000.0, lopt=0.1, tslack=0.2, opt_pen_ang=0.0):
        super().__init__(fmax, lopt, tslack, opt_pen_ang)
        if not self.has_symbolic_properties():
            initial = self.opt_fibre_length * math.cos(self.opt_pennation_angle)
            self._muscle_length = self._muscle_length_prev = initial

    def active_force_length(self, ln):
        return millard2012.active_force_length(ln)

    def passive_force_length(self, ln):
        return millard2012.passive_force_length(ln)

    def force_velocity(self, vn, activation):
        return millard2012.force_velocity(vn)

    def tendon_force_length(self, ltn):
        return millard2012.tendon_force_length(ltn)
