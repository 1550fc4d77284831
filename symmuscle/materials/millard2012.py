"""Millard2012AxialMuscle (manual 4.5.4.1), with ArtiSynth's cubic Hermite
curves (the default) or OpenSim's quintic Bezier curves and equilibrium
(``curves="opensim"``).

De Groote's implicit tendon-force formulation (``tendon_force_state = True``;
the laws are :func:`~symmuscle.materials.equilibrium.tendon_force_state_property`'s)
is available with ArtiSynth's curves.  Their tendon curve is 0 below slack,
a cubic Hermite toe (two cubic segments and a straight one) up to
``ltn = 1.049``, and linear (slope 28.06) beyond; the state's tendon length
is the inverse of a spline, exact to roundoff
(:meth:`~symmuscle.curves.hermite.CubicHermiteSpline1d.inverse`).  The toe
starts with slope 0, so the plain curve's inverse grows as ``sqrt(ft)``
near slack: a vertical tangent at ``ft = 0``, where the tendon term
``T dft / fT'`` of the fibre velocity divides by a vanishing stiffness.
Two treatments of slack, by ``slack_transition_strain`` (e0):

* ``e0 > 0`` (the default 1e-4): the state inverts the regularized tendon
  curve fR of the model DAE's muscle-length form
  (:func:`~symmuscle.curves.millard2012.regularized_tendon_force_length_curve`:
  the band below e0, ``fR = k e`` with ``k = fT(1 + e0)/e0`` below slack), so
  both states describe the same DAE (``ft = fR``; tension ``Fo max(ft, 0)``):
  smooth (C1) and with stiffness at least ``k`` (0.13 at e0 = 1e-4)
  everywhere.  A slack tendon has ``ft`` equal to the muscle's (negative)
  force and is shortened by ``T ft / k``.  (The muscle-length form holds
  ``lm`` at 0 when ``l < T``; this one does not: it assumes ``l > T``.)
  Default bounds (:meth:`Millard2012AxialMuscle.tendon_force_state_bounds`):
  ``[-k, 5]``.  Nothing singular needs keeping away from, but the slack
  branch is soft (a tendon shortened by ``T ft / k``): below ``-k`` the
  tendon length would be negative, and an optimizer with free initial
  states reaches such states (the 3-muscle star on 20 intervals started at
  ``ft = -0.134``, a tendon of negative length, and relaxed it at once).
  The upper bound is Moco's 5.
* ``e0 = 0``: the plain curve, as De Groote's ``clip_negative_tendon_force``:
  ``lT = T`` for ``ft <= 0``, tension ``Fo max(ft, 0)``.  An optimizer's
  iterate that nears ``ft = 0`` meets unbounded derivatives (the 4-muscle
  star with a lower bound of 1e-9 or -0.05 does not converge in 3000
  iterations), so the default bounds, :data:`PLAIN_TENDON_FORCE_STATE_BOUNDS`,
  start where the stiffness is 5 % of the linear region's (``ft = 3.85e-4``,
  strain 5.5e-4): De Groote's rule (5 % of the stiffness at its lower limit)
  with the linear stiffness as reference, since this curve's is 0 at slack.
  The price: with them a muscle cannot go slack in an optimal control
  problem; it carries at least 3.85e-4 Fo.

With ``curves="opensim"`` the formulation is refused: OpenSim's toe starts
as a cubic in the Bezier parameter (three coincident control points), so
Newton's method on the swapped curve converges only linearly near zero
force and the Bezier machinery's fixed step count does not reach roundoff.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from ..curves import millard2012
from ..curves import opensim_millard2012 as bezier
from ..evaluation import Value, is_symbolic
from .equilibrium import EquilibriumAxialMuscle, tendon_force_state_property
from .opensim_rules import OpenSimRules
from .properties import Property, Range

#: OpenSim's defaults of the settings ``curves="opensim"`` applies.
OPENSIM_SETTINGS = {"minimum_activation": 0.01,
                    "maximum_pennation_angle": math.acos(0.1),
                    "fibre_damping": 0.1}

#: Below this damping OpenSim uses its undamped model (and a damping of 0).
MIN_DAMPING = 0.001

#: OpenSim's floor of the active curve and of the activation in the undamped model.
UNDAMPED_ACTIVE_FLOOR = 0.1
UNDAMPED_MIN_ACTIVATION = 0.01

#: Upper optimal-control bound of the normalized tendon-force state (Moco's).
TENDON_FORCE_STATE_UPPER_BOUND = 5.0

#: Default optimal-control bounds of the normalized tendon-force state with the
#: plain tendon curve (``slack_transition_strain = 0``): from where the tendon's
#: stiffness is 5 % of its linear region's to Moco's 5 (see the module docstring).
PLAIN_TENDON_FORCE_STATE_BOUNDS = (
    millard2012.tendon_force_at_toe_stiffness(
        0.05 * millard2012.TENDON_FORCE_LENGTH_KNOTS[-1][2]), TENDON_FORCE_STATE_UPPER_BOUND)


class OptionalProperty(Property):
    """A property whose value may also be ``None`` ("not set": OpenSim then
    computes it from the other curve parameters)."""

    def check(self, owner_name: str, value: Any) -> Any:
        return None if value is None else super().check(owner_name, value)


def _curve_property(default, doc, allowed=None):
    return Property(default, doc + " (with curves='opensim')", allowed)


def _optional_curve_property(doc, allowed=None):
    return OptionalProperty(None, doc + "; None: OpenSim's fitted value (with curves='opensim')",
                            allowed)


class Millard2012AxialMuscle(OpenSimRules, EquilibriumAxialMuscle):
    """OpenSim's Millard2012EquilibriumMuscle.

    ``Millard2012AxialMuscle(fmax=1000, lopt=0.1, tslack=0.2, opt_pen_ang=0,
    curves="artisynth")``.

    ``curves="artisynth"`` (the default, as ArtiSynth): ArtiSynth's cubic
    Hermite approximations of OpenSim's default curves
    (:mod:`symmuscle.curves.millard2012`), no activation floor, no pennation
    limit.  No bias activation is needed: excitation 0 is valid, with a rigid
    or a compliant tendon.  As ArtiSynth's four-argument constructor, the
    muscle length starts at lo cos(phi_o) (it only matters until the first
    ``compute_f``, which initializes the compliant-tendon state).

    ``curves="opensim"`` (property ``opensim_curves``): OpenSim 4.6's quintic
    Bezier curves (:mod:`symmuscle.curves.opensim_millard2012`) built from the
    ``active_*``, ``passive_*``, ``tendon_*`` and ``fv_*`` properties (OpenSim's
    curve properties, prefixed by the curve), and OpenSim's equilibrium:

    * the activation is clamped to [``minimum_activation``, 1] (with
      ArtiSynth's curves too when set above its default 0);
    * OpenSim's damped model when ``fibre_damping >= 0.001`` or the tendon is
      rigid (active floor ``active_minimum_value`` lowered to 0, force-velocity
      slopes at +-vmax to 0), else its undamped model (damping 0, active floor
      at least 0.1, slopes at +-vmax at least half the slopes near vmax,
      ``minimum_activation >= 0.01``): the curves in use are
      :meth:`curves_in_use`;
    * the fibre length stays at or above :meth:`minimum_fibre_length`,
      max(lo ``active_min_norm_fibre_length``, lo sin(phi_o)/sin(``maximum_pennation_angle``)):
      the muscle length lm is solved for on [lm_min, l - T], and a rigid tendon's
      fibre gives no force below it (:class:`~symmuscle.materials.opensim_rules.OpenSimRules`).

    This choice also sets OpenSim's defaults ``minimum_activation`` 0.01,
    ``maximum_pennation_angle`` acos(0.1) and ``fibre_damping`` 0.1.  The
    curve parameters and these switches must be numbers (not symbols).
    """

    active_min_norm_fibre_length = _curve_property(
        0.4441, "active force-length: normalized fibre length where it starts", Range(0.0))
    active_transition_norm_fibre_length = _curve_property(
        0.73, "active force-length: end of the steep ascending limb", Range(0.0))
    active_max_norm_fibre_length = _curve_property(
        1.8123, "active force-length: normalized fibre length where it ends", Range(1.0))
    active_shallow_ascending_slope = _curve_property(
        0.8616, "active force-length: slope of the shallow ascending limb", Range(0.0))
    active_minimum_value = _curve_property(
        0.1, "active force-length: floor (OpenSim lowers it to 0 when damped)", Range(0.0))

    passive_strain_at_zero_force = _curve_property(
        0.0, "fibre force-length: fibre strain where the passive force starts")
    passive_strain_at_one_norm_force = _curve_property(
        0.7, "fibre force-length: fibre strain at passive force Fo")
    passive_stiffness_at_low_force = _optional_curve_property(
        "fibre force-length: normalized stiffness near zero force", Range(0.0, low_open=True))
    passive_stiffness_at_one_norm_force = _optional_curve_property(
        "fibre force-length: normalized stiffness at Fo", Range(0.0, low_open=True))
    passive_curviness = _optional_curve_property("fibre force-length: curviness",
                                                 Range(0.0, 1.0))

    tendon_strain_at_one_norm_force = _curve_property(
        0.049, "tendon force-length: tendon strain at Fo", Range(0.0, low_open=True))
    tendon_stiffness_at_one_norm_force = _optional_curve_property(
        "tendon force-length: normalized stiffness at Fo", Range(0.0, low_open=True))
    tendon_norm_force_at_toe_end = _optional_curve_property(
        "tendon force-length: normalized force at the end of the toe region",
        Range(0.0, 1.0, low_open=True, high_open=True))
    tendon_curviness = _optional_curve_property("tendon force-length: curviness",
                                                Range(0.0, 1.0))

    fv_concentric_slope_at_vmax = _curve_property(
        0.0, "force-velocity: slope at -vmax", Range(0.0, 1.0, high_open=True))
    fv_concentric_slope_near_vmax = _curve_property(
        0.25, "force-velocity: slope near -vmax", Range(0.0, 1.0, low_open=True))
    fv_isometric_slope = _curve_property(5.0, "force-velocity: slope at zero velocity",
                                         Range(1.0, low_open=True))
    fv_eccentric_slope_at_vmax = _curve_property(0.0, "force-velocity: slope at +vmax",
                                                 Range(0.0))
    fv_eccentric_slope_near_vmax = _curve_property(
        0.15, "force-velocity: slope near +vmax", Range(0.0, low_open=True))
    fv_max_eccentric_force_multiplier = _curve_property(
        1.4, "force-velocity: value at +vmax", Range(1.0, low_open=True))
    fv_concentric_curviness = _curve_property(0.6, "force-velocity: shortening curviness",
                                              Range(0.0, 1.0))
    fv_eccentric_curviness = _curve_property(0.9, "force-velocity: lengthening curviness",
                                             Range(0.0, 1.0))

    tendon_force_state = tendon_force_state_property()

    def __init__(self, fmax=1000.0, lopt=0.1, tslack=0.2, opt_pen_ang=0.0, curves="artisynth"):
        super().__init__(fmax, lopt, tslack, opt_pen_ang)
        self._set_curves(curves, OPENSIM_SETTINGS)
        if not self.has_symbolic_properties():
            initial = self.opt_fibre_length * math.cos(self.opt_pennation_angle)
            self._muscle_length = self._muscle_length_prev = initial

    # -- the curves -------------------------------------------------------------
    def active_force_length(self, ln: Value) -> Value:
        if self.opensim_curves:
            return self.curves_in_use()["active_force_length"](ln)
        return millard2012.active_force_length(ln)

    def passive_force_length(self, ln: Value) -> Value:
        if self.opensim_curves:
            return self.curves_in_use()["passive_force_length"](ln)
        return millard2012.passive_force_length(ln)

    def force_velocity(self, vn: Value, activation: Value) -> Value:
        if self.opensim_curves:
            return self.curves_in_use()["force_velocity"](vn)
        return millard2012.force_velocity(vn)

    def tendon_force_length(self, ltn: Value) -> Value:
        if self.opensim_curves:
            return self.curves_in_use()["tendon_force_length"](ltn)
        return millard2012.tendon_force_length(ltn)

    def is_damped(self) -> bool:
        """OpenSim's damped model: ``fibre_damping >= 0.001`` or a rigid tendon."""
        return self.rigid_tendon or self.fibre_damping >= MIN_DAMPING

    def _numeric_opensim_settings(self):
        names = ["fibre_damping", "minimum_activation", "maximum_pennation_angle"] + [
            n for n in self.property_descriptors()
            if n.startswith(("active_", "passive_", "tendon_strain", "tendon_stiffness",
                             "tendon_norm", "tendon_curviness", "fv_"))]
        symbolic = [n for n in names if is_symbolic(getattr(self, n))]
        if symbolic:
            raise ValueError(f"{type(self).__name__} with curves='opensim' needs numeric "
                             f"{', '.join(symbolic)}")

    def curve_parameters_in_use(self) -> dict:
        """OpenSim's curve parameters after its damped/undamped adaptation, by
        curve: ``active_force_length``, ``passive_force_length``,
        ``tendon_force_length``, ``force_velocity`` (argument names of the
        factories in :mod:`symmuscle.curves.opensim_millard2012`)."""
        self._numeric_opensim_settings()
        floor = self.active_minimum_value
        k_conc, k_ecc = self.fv_concentric_slope_at_vmax, self.fv_eccentric_slope_at_vmax
        if self.is_damped():
            floor, k_conc, k_ecc = min(floor, 0.0), min(k_conc, 0.0), min(k_ecc, 0.0)
        else:
            floor = max(floor, UNDAMPED_ACTIVE_FLOOR)
            k_conc = max(k_conc, 0.5 * self.fv_concentric_slope_near_vmax)
            k_ecc = max(k_ecc, 0.5 * self.fv_eccentric_slope_near_vmax)
        return {
            "active_force_length": dict(
                min_norm_active_fiber_length=self.active_min_norm_fibre_length,
                transition_norm_fiber_length=self.active_transition_norm_fibre_length,
                max_norm_active_fiber_length=self.active_max_norm_fibre_length,
                shallow_ascending_slope=self.active_shallow_ascending_slope,
                minimum_value=floor),
            "passive_force_length": dict(
                strain_at_zero_force=self.passive_strain_at_zero_force,
                strain_at_one_norm_force=self.passive_strain_at_one_norm_force,
                stiffness_at_low_force=self.passive_stiffness_at_low_force,
                stiffness_at_one_norm_force=self.passive_stiffness_at_one_norm_force,
                curviness=self.passive_curviness),
            "tendon_force_length": dict(
                strain_at_one_norm_force=self.tendon_strain_at_one_norm_force,
                stiffness_at_one_norm_force=self.tendon_stiffness_at_one_norm_force,
                norm_force_at_toe_end=self.tendon_norm_force_at_toe_end,
                curviness=self.tendon_curviness),
            "force_velocity": dict(
                concentric_slope_at_vmax=k_conc,
                concentric_slope_near_vmax=self.fv_concentric_slope_near_vmax,
                isometric_slope=self.fv_isometric_slope,
                eccentric_slope_at_vmax=k_ecc,
                eccentric_slope_near_vmax=self.fv_eccentric_slope_near_vmax,
                max_eccentric_velocity_force_multiplier=self.fv_max_eccentric_force_multiplier,
                concentric_curviness=self.fv_concentric_curviness,
                eccentric_curviness=self.fv_eccentric_curviness),
        }

    def curves_in_use(self) -> dict:
        """The four OpenSim curves this muscle uses (``curves="opensim"``), by
        the names of :meth:`curve_parameters_in_use`.  ``ValueError`` naming
        the property for parameters OpenSim would reject.  Built once per
        property set."""
        return dict(self._constant("curves_in_use", self._build_curves))

    def _build_curves(self) -> dict:
        factories = {"active_force_length": bezier.active_force_length_curve,
                     "passive_force_length": bezier.fiber_force_length_curve,
                     "tendon_force_length": bezier.tendon_force_length_curve,
                     "force_velocity": bezier.force_velocity_curve}
        prefixes = {"active_force_length": "active_", "passive_force_length": "passive_",
                    "tendon_force_length": "tendon_", "force_velocity": "fv_"}
        curves = {}
        for name, parameters in self.curve_parameters_in_use().items():
            try:
                curves[name] = factories[name](**parameters)
            except ValueError as error:
                raise ValueError(f"{type(self).__name__} {name} curve (properties "
                                 f"{prefixes[name]}*): {error}") from None
        return curves

    def check_properties(self) -> None:
        super().check_properties()
        if self.tendon_force_state and not self.rigid_tendon:
            self._require_artisynth_tendon()
        if not self.opensim_curves:
            return
        self.curves_in_use()
        if not self.is_damped() and self.minimum_activation < UNDAMPED_MIN_ACTIVATION:
            raise ValueError(
                f"{type(self).__name__}.minimum_activation must be in [0.01, 1] in OpenSim's "
                f"undamped model (fibre_damping < {MIN_DAMPING} with a compliant tendon), "
                f"got {self.minimum_activation!r}")

    # -- OpenSim's equilibrium rules ------------------------------------------------
    def _damping(self):
        if self.opensim_curves and not self.is_damped():
            return 0.0
        return self.fibre_damping

    def _minimum_active_fibre_length(self):
        """lo active_min_norm_fibre_length, at least SimTK's SignificantReal."""
        length = self.active_min_norm_fibre_length * self.opt_fibre_length
        if is_symbolic(length):
            return ca.fmax(length, bezier.SIGNIFICANT_REAL)
        return max(length, bezier.SIGNIFICANT_REAL)

    # -- implicit tendon-force formulation (the shared laws are the base's) -----------
    def _require_artisynth_tendon(self):
        if self.opensim_curves:
            raise ValueError(
                f"{type(self).__name__}.tendon_force_state=True needs curves='artisynth' "
                "(the inverse of OpenSim's Bezier tendon curve is not available); set "
                "tendon_force_state=False or use ArtiSynth's curves")

    def tendon_force_state_bounds(self) -> tuple[float, float]:
        """Default optimal-control bounds of the tendon-force state in a model:
        ``(-k, 5)`` with ``k = fT(1 + e0)/e0`` the slope of the regularized curve
        below slack (the tendon length stays non-negative), or
        :data:`PLAIN_TENDON_FORCE_STATE_BOUNDS` with ``slack_transition_strain
        = 0`` (see the module docstring)."""
        spline = self._tendon_force_length_spline()
        if not self._slack_regularized():
            return PLAIN_TENDON_FORCE_STATE_BOUNDS
        return -spline.first_knot[2], TENDON_FORCE_STATE_UPPER_BOUND

    def _tendon_curve_clipped(self) -> bool:
        """ArtiSynth's tendon curve is 0 below slack."""
        return True

    def _slack_at_nonpositive_force(self) -> bool:
        """``lT = T`` for ``ft <= 0`` only with the plain curve (e0 = 0)."""
        return not self._slack_regularized()

    def _tendon_force_length_spline(self):
        """The spline the state inverts: the regularized tendon curve for e0 > 0,
        else ArtiSynth's."""
        self._require_artisynth_tendon()
        e0 = self.slack_transition_strain
        if is_symbolic(e0):
            raise ValueError(f"{type(self).__name__}.tendon_force_state needs a numeric "
                             "slack_transition_strain")
        if e0 > 0:
            return millard2012.regularized_tendon_force_length_curve(e0)
        return millard2012.tendon_force_length_curve

    def _normalized_tendon_length_at_force(self, ft):
        return self._tendon_force_length_spline().inverse(ft)

    def _tendon_stiffness_at_force(self, ft, ltn):
        return self._tendon_force_length_spline().slope(ltn)
