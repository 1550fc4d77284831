"""LinearAxialMaterial and SimpleAxialMuscle."""

from __future__ import annotations

import casadi as ca

from ..evaluation import Value, is_symbolic
from .base import AxialMaterial
from .properties import Property, Range


class LinearAxialMaterial(AxialMaterial):
    """Linear spring and damper: F = k (l - l0) + d ldot.

    ``LinearAxialMaterial(stiffness=0, damping=0)``, as ArtiSynth's
    ``LinearAxialMaterial(k, d)``.
    """

    stiffness = Property(0.0, "linear stiffness k", Range(0.0))
    damping = Property(0.0, "linear damping d", Range(0.0))

    def __init__(self, stiffness=0.0, damping=0.0):
        super().__init__()
        self.set_properties(stiffness=stiffness, damping=damping)

    def elastic_force(self, l: Value, l0: Value) -> Value:
        return self.stiffness * (l - l0)

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        return self.elastic_force(l, l0) + self.damping * ldot


class SimpleAxialMuscle(LinearAxialMaterial):
    """Manual eq. (4.1): F = k (l - l0) + d ldot + fmax a.

    ``blend_interval`` tau > 0 replaces the elastic term, for |l - l0| < tau, by
    the quadratic sgn(dl) k dl^2/(2 tau), continued linearly with slope k beyond
    (the force and its slope are continuous).  With ``unilateral`` there is no
    elastic force for l < l0.  ``SimpleAxialMuscle(stiffness=0, damping=0, fmax=1)``.
    """

    max_force = Property(1.0, "maximum excitation force fmax", Range(0.0))
    blend_interval = Property(0.0, "interval over which stiffness ramps up", Range(0.0))
    unilateral = Property(False, "no elastic force for l < l0", kind=bool)

    def __init__(self, stiffness=0.0, damping=0.0, fmax=1.0):
        super().__init__(stiffness, damping)
        self.set_properties(max_force=fmax)

    def elastic_force(self, l: Value, l0: Value) -> Value:
        dl = l - l0
        if self.unilateral:
            dl = ca.if_else(l < l0, 0, dl)
        tau, k = self.blend_interval, self.stiffness
        if not is_symbolic(tau) and tau == 0:
            return k * dl
        sign = ca.if_else(dl < 0, -1, 1)
        quadratic = sign * (k / tau) * dl * dl / 2
        linear = sign * ((k / tau) * tau * tau / 2 + (ca.fabs(dl) - tau) * k)
        return ca.if_else(ca.fabs(dl) < tau, quadratic, linear)

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        return super().force(l, ldot, l0, excitation) + self.max_force * excitation
