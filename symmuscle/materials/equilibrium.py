"""Equilibrium muscles: a pennated muscle in series with a tendon (manual 4.5.3-4.5.4).

Notation (lengths in model units):

* ``l`` total muscle-tendon length, ``lm`` muscle length along the line of
  action, ``vm = d lm/dt``;
* ``H = lo sin(phi_o)`` the constant height of the fibre (constant-height
  pennation model), ``lf = sqrt(H^2 + lm^2)`` the fibre length,
  ``ca = lm / lf`` the cosine of the pennation angle;
* ``ln = lf / lo`` and ``vn = vm ca / (lo Vmax)`` the normalized fibre length
  and velocity;
* normalized fibre force ``ff = a fL(ln) fV(vn, a) + fP(ln) + beta vn``
  (manual eq. 4.13; fV = 1 when ``ignore_force_velocity``);
* muscle force ``Fm = Fo ff ca``, tendon force ``Ft = Fo fT((l - lm)/T)``;
* equilibrium residual (normalized by Fo) ``G = ff ca - fT((l - lm)/T)``.

With ``rigid_tendon`` the tendon length is T, ``lm = l - T``, ``vm = ldot`` and
the force is ``Fm`` (0 if ca < 0), a closed form.  All building blocks below
are CasADi expressions usable as implicit constraints.
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import is_symbolic
from .base import AxialMaterial
from .properties import Property, Range


class EquilibriumAxialMuscle(AxialMaterial):
    """Base of Millard2012AxialMuscle and Thelen2003AxialMuscle.

    Constructor order as ArtiSynth: ``(fmax, lopt, tslack, opt_pen_ang)``.
    Subclasses supply the four curves.
    """

    max_iso_force = Property(1000.0, "maximum isometric force Fo", Range(0.0))
    opt_fibre_length = Property(0.1, "optimal fibre length lo", Range(0.0, low_open=True))
    tendon_slack_length = Property(0.2, "tendon slack length T", Range(0.0))
    opt_pennation_angle = Property(0.0, "pennation angle at optimal fibre length (rad)",
                                   Range(0.0, math.pi / 2, high_open=True))
    max_contraction_velocity = Property(10.0, "maximum contraction velocity Vmax (lo/s)",
                                        Range(0.0, low_open=True))
    fibre_damping = Property(0.0, "damping beta on the normalized fibre velocity", Range(0.0))
    rigid_tendon = Property(False, "treat the tendon as rigid, of length T", kind=bool)
    ignore_force_velocity = Property(False, "replace the force-velocity curve by 1", kind=bool)

    def __init__(self, fmax=1000.0, lopt=0.1, tslack=0.2, opt_pen_ang=0.0):
        super().__init__()
        self.set_properties(max_iso_force=fmax, opt_fibre_length=lopt,
                            tendon_slack_length=tslack, opt_pennation_angle=opt_pen_ang)

    # -- curves (subclasses) ----------------------------------------------
    def active_force_length(self, ln):
        raise NotImplementedError

    def passive_force_length(self, ln):
        raise NotImplementedError

    def force_velocity(self, vn, activation):
        raise NotImplementedError

    def tendon_force_length(self, ltn):
        raise NotImplementedError

    def check_properties(self):
        if not self.rigid_tendon and not is_symbolic(self.tendon_slack_length) \
                and self.tendon_slack_length <= 0:
            raise ValueError(
                f"{type(self).__name__}.tendon_slack_length must be in (0, inf) for a compliant "
                f"tendon, got {self.tendon_slack_length!r} (set rigid_tendon=True for T = 0)")

    # -- geometry ----------------------------------------------------------
    @property
    def fibre_height(self):
        """H = lo sin(phi_o), the constant fibre height."""
        angle = self.opt_pennation_angle
        sin = ca.sin(angle) if is_symbolic(angle) else math.sin(angle)
        return self.opt_fibre_length * sin

    def _has_pennation(self) -> bool:
        H = self.fibre_height
        return is_symbolic(H) or H != 0

    def fibre_length(self, lm):
        """lf = sqrt(H^2 + lm^2) (lf = lm without pennation)."""
        if not self._has_pennation():
            return lm
        H = self.fibre_height
        return ca.sqrt(H * H + lm * lm)

    def cos_pennation(self, lm):
        """ca = cos(phi) = lm / lf (1 without pennation)."""
        if not self._has_pennation():
            return 1 + 0 * lm
        return lm / self.fibre_length(lm)

    def pennation_angle(self, l, lm, vm=0.0, excitation=0.0):
        """phi = acos(lm / lf)."""
        return ca.acos(self.cos_pennation(lm))

    def normalized_fibre_length(self, lm):
        return self.fibre_length(lm) / self.opt_fibre_length

    def normalized_fibre_velocity(self, l, lm, vm, excitation=0.0):
        """vn = vm ca / (lo Vmax)."""
        return vm * self.cos_pennation(lm) / (self.opt_fibre_length * self.max_contraction_velocity)

    def normalized_tendon_length(self, l, lm):
        return (l - lm) / self.tendon_slack_length

    # -- forces --------------------------------------------------------------
    def normalized_fibre_force(self, lm, vm, excitation):
        """ff = a fL fV + fP + beta vn (manual eq. 4.13 divided by Fo)."""
        ln = self.normalized_fibre_length(lm)
        vn = self.normalized_fibre_velocity(None, lm, vm)
        fa = self.active_force_length(ln)
        fp = self.passive_force_length(ln)
        damping = self.fibre_damping * vn
        if self.ignore_force_velocity:
            return fa * excitation + fp + damping
        return fa * self.force_velocity(vn, excitation) * excitation + fp + damping

    def muscle_force(self, l, lm, vm, excitation):
        """Fm = Fo ff ca, the fibre force projected on the line of action."""
        return self.max_iso_force * self.normalized_fibre_force(lm, vm, excitation) \
            * self.cos_pennation(lm)

    def tendon_force(self, l, lm, vm=0.0, excitation=0.0):
        """Ft = Fo fT((l - lm)/T)."""
        return self.max_iso_force * self.tendon_force_length(self.normalized_tendon_length(l, lm))

    def equilibrium_residual(self, l, lm, vm, excitation):
        """G = ff ca - fT((l - lm)/T): muscle minus tendon force, divided by Fo."""
        return self.normalized_fibre_force(lm, vm, excitation) * self.cos_pennation(lm) \
            - self.tendon_force_length(self.normalized_tendon_length(l, lm))

    def rigid_tendon_force(self, l, ldot, excitation):
        """Closed form with lm = l - T, vm = ldot; 0 when ca < 0."""
        lm = l - self.tendon_slack_length
        ca_ = self.cos_pennation(lm)
        fm = self.max_iso_force * self.normalized_fibre_force(lm, ldot, excitation) * ca_
        return ca.if_else(ca_ < 0, 0, fm)

    def force(self, l, ldot, l0, excitation):
        if self.rigid_tendon:
            return self.rigid_tendon_force(l, ldot, excitation)
        raise NotImplementedError(
            f"{type(self).__name__} with a compliant tendon is evaluated by solving the "
            "muscle-tendon equilibrium; set rigid_tendon=True for the closed form")
