"""DeGrooteFregly2016AxialMuscle: the muscle of OpenSim's DeGrooteFregly2016Muscle
(used by Moco) as an equilibrium muscle material.

Besides the muscle-length formulation shared with the other equilibrium
muscles, it offers De Groote's *implicit tendon-force* formulation: the
normalized tendon force ``ft`` is the state and its rate ``dft`` a free
variable, and

    lT = T fT^-1(ft),  lm = l - lT,  vm = ldot - T dft / fT'(lT / T),
    residual = ff(lm, vm, a) cos(phi) - ft = 0,

which is smooth everywhere and well suited to collocation.  Its first-order
activation dynamics has per-muscle time constants.

Below slack (``ltn < 1``) OpenSim's tendon curve is negative, down to
``-c3 = -0.2`` as ``ltn`` falls: the tendon pushes.  This is OpenSim's (and
Moco's) behaviour and the default here.  With it the curve is smooth and
increasing, so both formulations determine the state in every state (in the
tendon-force form ``dR/dft <= -1``) and no slack regularization is applied;
a slack tendon carries a small negative force only while the muscle force
is negative (fibre damping while shortening), since at equilibrium ``ft``
is the muscle force.  ``clip_negative_tendon_force = True`` clips the curve
at 0 as ArtiSynth's tendons are; then, while slack (``ft <= 0``):

* muscle-length form: the slack regularization of
  :mod:`symmuscle.materials.equilibrium` (``lm = l - T``, tension 0);
* tendon-force form: ``lT = T`` (so ``lm = l - T``, ``vm = ldot``), the state
  ``ft`` equals the (non-positive) muscle force, ``dR/dft = -1``, and the
  tension is ``Fo max(ft, 0)`` = 0.  The map from ``ft`` to ``lT`` has a
  kink at ``ft = 0`` (C0; the Jacobian stays non-singular on both sides).

In a model the tendon-force state has default bounds for optimal control,
:data:`TENDON_FORCE_STATE_BOUNDS` = [-0.19, 5]: below slack the curve only
approaches ``-c3 = -0.2``, where its inverse (a logarithm) is undefined and
the tendon's stiffness ``kT (ft + c3)``, which divides the fibre velocity's
tendon term, vanishes.  Unbounded, an optimizer's iterate can run into that
edge (a NaN residual, then line searches cut to tiny steps: the 8-muscle
star benchmark stalled there for 1000 iterations); the lower bound keeps the
state where the stiffness is at least 5 % of its value at slack.  5 is
Moco's upper bound (Moco also bounds the lower side at 0, which forbids the
pushing tendon; the Moco-parity problems of :mod:`ocp` set [0, 5]).
"""

from __future__ import annotations

import casadi as ca

from ..activation import activation_rate
from ..curves import degroote2016
from ..evaluation import Value
from .equilibrium import EquilibriumAxialMuscle, tendon_force_state_property
from .properties import Property, Range

#: Default optimal-control bounds of the normalized tendon-force state: above
#: 95 % of the curve's lower limit ``-c3`` (where the tendon's stiffness is 5 %
#: of its slack value) and below Moco's 5 (see the module docstring).
TENDON_FORCE_STATE_BOUNDS = (-0.95 * degroote2016.TENDON_C[2], 5.0)


class DeGrooteFregly2016AxialMuscle(EquilibriumAxialMuscle):
    """De Groote et al. (2016) muscle with OpenSim's curve constants.

    ``DeGrooteFregly2016AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0)``
    (ArtiSynth's equilibrium-muscle defaults; OpenSim's property names map to
    ``tendon_strain_at_one_norm_force``, ``passive_fibre_strain_at_one_norm_force``,
    ``active_force_width_scale``, ``activation_time_constant``,
    ``deactivation_time_constant`` and ``activation_dynamics_smoothing``).
    """

    tendon_strain_at_one_norm_force = Property(
        0.049, "tendon strain at the maximum isometric force eT", Range(0.0, low_open=True))
    passive_fibre_strain_at_one_norm_force = Property(
        0.6, "fibre strain where the passive force equals Fo", Range(0.0, low_open=True))
    active_force_width_scale = Property(
        1.0, "widens the active force-length curve", Range(1.0))
    ignore_passive_fibre_force = Property(False, "drop the passive fibre force", kind=bool)
    activation_time_constant = Property(0.015, "activation time constant tau_a (s)",
                                        Range(0.0, low_open=True))
    deactivation_time_constant = Property(0.060, "deactivation time constant tau_d (s)",
                                          Range(0.0, low_open=True))
    activation_dynamics_smoothing = Property(
        0.1, "smoothing b of the switch between activation and deactivation",
        Range(0.0, low_open=True))
    clip_negative_tendon_force = Property(
        False, "clip the tendon curve at 0 below slack (OpenSim's is negative there, "
        "down to -0.2: the tendon pushes)", kind=bool)
    tendon_force_state = tendon_force_state_property()

    # -- curves ---------------------------------------------------------------
    def active_force_length(self, ln: Value) -> Value:
        return degroote2016.active_force_length(ln, self.active_force_width_scale)

    def passive_force_length(self, ln: Value) -> Value:
        if self.ignore_passive_fibre_force:
            return 0 * ln
        return degroote2016.passive_force_length(ln, self.passive_fibre_strain_at_one_norm_force)

    def force_velocity(self, vn: Value, activation: Value) -> Value:
        return degroote2016.force_velocity(vn)

    def tendon_force_length(self, ltn: Value) -> Value:
        force = degroote2016.tendon_force_length(ltn, self.tendon_strain_at_one_norm_force)
        return ca.fmax(force, 0) if self.clip_negative_tendon_force else force

    def _slack_regularized(self) -> bool:
        """Only the clipped curve is flat below slack."""
        return bool(self.clip_negative_tendon_force) and super()._slack_regularized()

    # -- activation dynamics --------------------------------------------------
    def activation_derivative(self, excitation: Value, activation: Value) -> Value:
        """da/dt of :func:`symmuscle.activation.activation_rate` with this
        muscle's time constants and smoothing."""
        return activation_rate(excitation, activation, self.activation_time_constant,
                               self.deactivation_time_constant,
                               self.activation_dynamics_smoothing)

    # -- implicit tendon-force formulation (the shared laws are the base's) ------
    def tendon_force_state_bounds(self) -> tuple[float, float]:
        """Default optimal-control bounds of the tendon-force state in a model:
        :data:`TENDON_FORCE_STATE_BOUNDS` (see the module docstring)."""
        return TENDON_FORCE_STATE_BOUNDS

    def _tendon_curve_clipped(self) -> bool:
        return bool(self.clip_negative_tendon_force)

    def _normalized_tendon_length_at_force(self, ft):
        """The exponential curve's inverse, a logarithm (defined above -c3)."""
        return degroote2016.tendon_force_length_inverse(ft, self.tendon_strain_at_one_norm_force)

    def _tendon_stiffness_at_force(self, ft, ltn):
        """For this exponential curve fT' = kT (ft + c3)."""
        c3 = degroote2016.TENDON_C[2]
        return degroote2016.tendon_shape(self.tendon_strain_at_one_norm_force) * (ft + c3)
