"""ConstantAxialMuscle, LinearAxialMuscle and PeckAxialMuscle (manual 4.5.1.2-4.5.1.4).

All three multiply by the deprecated ``force_scaling`` s, which is 1 for every
constructor and factory here (see :class:`ScaledMuscleMaterial`).
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import Value
from .base import ScaledMuscleMaterial


class ConstantAxialMuscle(ScaledMuscleMaterial):
    """Manual eq. (4.2): F = s (fmax (a + pfrac) + d ldot).

    ``ConstantAxialMuscle(fmax=1, pfrac=0, damping=0)``; ``create(fmax=1)``.
    """

    def __init__(self, fmax=1.0, pfrac=0.0, damping=0.0):
        super().__init__()
        self.set_properties(max_force=fmax, passive_fraction=pfrac, damping=damping)

    @classmethod
    def create(cls, fmax: float = 1.0) -> ConstantAxialMuscle:
        """ArtiSynth's ``ConstantAxialMuscle.create(fmax)``."""
        return cls(fmax)

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        fmax, s = self.max_force, self.force_scaling
        return s * (fmax * (excitation + self.passive_fraction) + self.damping * ldot)


class LinearAxialMuscle(ScaledMuscleMaterial):
    """Manual eq. (4.4): F = s (fmax (r a + r pfrac) + d ldot), with
    r = (l - lopt)/(lmax - lopt) limited to [0, 1].

    ``LinearAxialMuscle(fmax=1, lopt=0, lmax=1, pfrac=0, damping=0)``;
    ``create(fmax=1, lrest=None)`` sets lopt = lrest, lmax = 1.5 lrest and
    passive_fraction = 1 when ``lrest`` is given.
    """

    def __init__(self, fmax=1.0, lopt=0.0, lmax=1.0, pfrac=0.0, damping=0.0):
        super().__init__()
        self.set_properties(max_force=fmax, opt_length=lopt, max_length=lmax,
                            passive_fraction=pfrac, damping=damping)

    @classmethod
    def create(cls, fmax: float = 1.0, lrest: float | None = None) -> LinearAxialMuscle:
        """ArtiSynth's ``create(fmax, lrest)``: optimal length ``lrest``, maximum
        length 1.5 ``lrest``, passive fraction 1 (the defaults without ``lrest``)."""
        if lrest is None:
            return cls(fmax)
        return cls(fmax, lrest, 1.5 * lrest, 1.0)

    def check_properties(self) -> None:
        self.require_greater("max_length", "opt_length")

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        r = self.normalized_passive_length(l)
        fmax, s = self.max_force, self.force_scaling
        return s * (fmax * (r * excitation + r * self.passive_fraction) + self.damping * ldot)


class PeckAxialMuscle(ScaledMuscleMaterial):
    """Manual eq. (4.7): F = s (fmax (a (1 + cos(2 pi lnf))/2 + pfrac r) + d ldot),
    lnf = (l - lopt tr)/(lopt (1 - tr)); the cosine term is 0 unless
    0.5 < lnf < 1.5; r as in LinearAxialMuscle.

    ``PeckAxialMuscle(fmax=1, lopt=0, lmax=1, tratio=0, pfrac=0, damping=0)``;
    ``create(...)`` takes the same arguments.  opt_length must be positive
    before the material is evaluated.
    """

    def __init__(self, fmax=1.0, lopt=0.0, lmax=1.0, tratio=0.0, pfrac=0.0, damping=0.0):
        super().__init__()
        self.set_properties(max_force=fmax, opt_length=lopt, max_length=lmax,
                            tendon_ratio=tratio, passive_fraction=pfrac, damping=damping)

    @classmethod
    def create(cls, fmax: float = 1.0, lopt: float = 0.0, lmax: float = 1.0, tratio: float = 0.0,
               pfrac: float = 0.0, damping: float = 0.0) -> PeckAxialMuscle:
        """ArtiSynth's ``PeckAxialMuscle.create``, the constructor's arguments."""
        return cls(fmax, lopt, lmax, tratio, pfrac, damping)

    def check_properties(self) -> None:
        self.require_greater("max_length", "opt_length")
        self.require_positive("opt_length", "to evaluate the active curve")

    def active_force_length(self, l: Value) -> Value:
        lopt, tr = self.opt_length, self.tendon_ratio
        lnf = (l - lopt * tr) / (lopt * (1 - tr))
        inside = ca.logic_and(lnf > 0.5, lnf < 1.5)
        return ca.if_else(inside, 0.5 * (1 + ca.cos(2 * math.pi * lnf)), 0)

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        fmax, s = self.max_force, self.force_scaling
        active = self.active_force_length(l)
        passive = self.normalized_passive_length(l)
        return s * (fmax * (active * excitation + passive * self.passive_fraction)
                    + self.damping * ldot)
