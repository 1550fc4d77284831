"""BlemkerAxialMuscle (manual 4.5.1.5)."""

from __future__ import annotations

from ..curves import blemker
from ..evaluation import Value
from .base import AxialMaterial
from .properties import Property, Range


class BlemkerAxialMuscle(AxialMaterial):
    """Manual eq. (4.8): F = fmax (fP(l) + a fL(l)) + d ldot, with the curves of
    :mod:`symmuscle.curves.blemker`.  There is no force scaling.

    ``BlemkerAxialMuscle(lmax=1.4, lopt=1, fmax=3e5, ecoef=0.05, uncrimp=6.6)``.

    dF/dldot is ``damping``; ArtiSynth's ``computeDFdldot`` returns 1000 times
    that by mistake, which is not reproduced here.
    """

    max_length = Property(1.4, "length where the passive curve becomes linear", Range(0.0))
    opt_length = Property(1.0, "optimal length", Range(0.0, low_open=True))
    max_force = Property(3e5, "maximum force", Range(0.0))
    exp_stress_coeff = Property(0.05, "exponential stress coefficient P1", Range(0.0))
    uncrimping_factor = Property(6.6, "fibre uncrimping factor P2", Range(0.0))
    damping = Property(0.0, "damping coefficient", Range(0.0))

    def __init__(self, lmax=1.4, lopt=1.0, fmax=3e5, ecoef=0.05, uncrimp=6.6):
        super().__init__()
        self.set_properties(max_length=lmax, opt_length=lopt, max_force=fmax,
                            exp_stress_coeff=ecoef, uncrimping_factor=uncrimp)

    def check_properties(self) -> None:
        self.require_greater("max_length", "opt_length")

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        lopt = self.opt_length
        passive = blemker.passive_force_length(l, lopt, self.max_length, self.exp_stress_coeff,
                                               self.uncrimping_factor)
        active = blemker.active_force_length(l, lopt)
        return self.max_force * (passive + excitation * active) + self.damping * ldot
