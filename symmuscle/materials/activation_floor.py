"""OpenSim's activation floor for the equilibrium muscles (Millard2012 and
Thelen2003 clamp the activation to [minimum_activation, 1] wherever they use it)."""

from __future__ import annotations

import casadi as ca

from ..evaluation import is_symbolic
from .properties import Property, Range


class ActivationFloor:
    """Mixin for an :class:`~symmuscle.materials.equilibrium.EquilibriumAxialMuscle`:
    the fibre uses max(a, ``minimum_activation``), capped at 1.  The default 0
    leaves the activation as it is (ArtiSynth has no floor; OpenSim's is 0.01)."""

    minimum_activation = Property(0.0, "activation floor (OpenSim: 0.01)", Range(0.0, 1.0))

    def _activation(self, a):
        floor = self.minimum_activation
        if is_symbolic(floor) or floor > 0:
            return ca.fmin(ca.fmax(a, floor), 1)
        return a
