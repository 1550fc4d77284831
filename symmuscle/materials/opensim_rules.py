"""OpenSim's limits of the equilibrium muscles (Millard2012EquilibriumMuscle,
Thelen2003Muscle): an activation floor, a largest pennation angle and the
minimum fibre length it implies.

Mixed into an :class:`~symmuscle.materials.equilibrium.EquilibriumAxialMuscle`.
With the defaults (``minimum_activation`` 0, ``maximum_pennation_angle`` pi/2)
nothing changes: ArtiSynth has neither limit.  The switch
``opensim_curves`` (a material's ``curves="opensim"``) puts OpenSim's
curves and these rules in force.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from ..evaluation import Value, is_symbolic
from .properties import Property, Range

#: Newton steps after the bracketing solve when OpenSim's rules are in force,
#: and their difference step as a fraction of T + lo.
POLISH_STEPS = 3
POLISH_STEP = 1e-7
POLISH_TOLERANCE = 1e-13   # |G| (normalized by Fo) below which no step is taken


class OpenSimRules:
    """OpenSim's activation floor and pennation limit.

    * the fibre uses the activation clamped to [``minimum_activation``, 1];
    * the fibre length stays at or above :meth:`minimum_fibre_length`,
      max(lo sin(phi_o)/sin(``maximum_pennation_angle``), the subclass's
      active-length minimum): the muscle length is solved for on
      [lm_min, l - T], and a rigid tendon's fibre gives no force below it
      (and never pushes).
    """

    opensim_curves = Property(False, "OpenSim's curves and equilibrium rules", kind=bool)
    minimum_activation = Property(0.0, "activation floor (OpenSim: 0.01)", Range(0.0, 1.0))
    maximum_pennation_angle = Property(
        math.pi / 2, "largest pennation angle, rad (OpenSim: acos(0.1))",
        Range(0.0, math.pi / 2, low_open=True))

    def _follows_opensim(self) -> bool:
        """True when OpenSim's rules (minimum fibre length, rigid-tendon clamp) apply."""
        return self.opensim_curves

    def _set_curves(self, curves, opensim_settings):
        """The constructors' ``curves`` argument: "opensim" switches
        ``opensim_curves`` on and sets OpenSim's defaults ``opensim_settings``."""
        if curves not in ("artisynth", "opensim"):
            raise ValueError(f"curves must be 'artisynth' or 'opensim', got {curves!r}")
        if curves == "opensim":
            self.set_properties(opensim_curves=True, **opensim_settings)

    def _minimum_active_fibre_length(self):
        """A lower bound of the fibre length besides the pennation limit (0 here)."""
        return 0.0

    def _activation(self, a):
        floor = self.minimum_activation
        if is_symbolic(floor) or floor > 0:
            return ca.fmin(ca.fmax(a, floor), 1)
        return a

    def minimum_fibre_length(self) -> Value:
        """OpenSim's minimum fibre length when its rules apply (else 0):
        max(lo sin(phi_o)/sin(maximum_pennation_angle), the active minimum)."""
        if not self._follows_opensim():
            return 0.0
        active = self._minimum_active_fibre_length()
        pennation = self.fibre_height / ca.sin(self.maximum_pennation_angle) \
            if is_symbolic(self.maximum_pennation_angle) \
            else self.fibre_height / math.sin(self.maximum_pennation_angle)
        if any(is_symbolic(v) for v in (active, pennation)):
            return ca.fmax(active, pennation)
        return max(active, pennation)

    def _minimum_muscle_length(self):
        """lm at the minimum fibre length, sqrt(lmin^2 - H^2) (0 without OpenSim's
        rules); computed once per property set."""
        if not self._follows_opensim():
            return 0.0
        return self._constant("minimum_muscle_length", self._build_minimum_muscle_length)

    def _build_minimum_muscle_length(self):
        lmin, H = self.minimum_fibre_length(), self.fibre_height
        if is_symbolic(lmin) or is_symbolic(H):
            return ca.sqrt(ca.fmax(lmin * lmin - H * H, 0))
        return math.sqrt(max(lmin * lmin - H * H, 0.0))

    def _find_lm(self, g, l, what):
        if not self._follows_opensim():
            return super()._find_lm(g, l, what)
        g = functools.lru_cache(maxsize=None)(g)    # the polish starts from G(lm) known
        low = self._minimum_muscle_length()
        lm = low + super()._find_lm(lambda s: g(s + low), l - low, what)
        return self._polish(g, lm, low, l - self.tendon_slack_length)

    def _polish(self, g, lm, low, high):
        """A few Newton steps (central-difference slope) on an interior root,
        each kept only if it lowers |G|: the bracketing solve's length
        tolerance leaves ~1e-7 Fo on a stiff tendon, OpenSim's solvers 1e-8 Fo."""
        if not low < lm < high:
            return lm
        h = POLISH_STEP * (self.tendon_slack_length + self.opt_fibre_length)
        value = g(lm)
        for _ in range(POLISH_STEPS):
            if abs(value) <= POLISH_TOLERANCE:
                break
            slope = (g(lm + h) - g(lm - h)) / (2 * h)
            if slope == 0 or not math.isfinite(slope):
                break
            trial = min(max(lm - value / slope, low), high)
            trial_value = g(trial)
            if not abs(trial_value) < abs(value):
                break
            lm, value = trial, trial_value
        return lm

    def rigid_tendon_force(self, l: Value, ldot: Value, excitation: Value) -> Value:
        """Closed form with lm = l - T, vm = ldot; with OpenSim's rules the fibre
        gives no force below its minimum length and never pushes."""
        if not self._follows_opensim():
            return super().rigid_tendon_force(l, ldot, excitation)
        low = self._minimum_muscle_length()
        lm = ca.fmax(l - self.tendon_slack_length, low)
        fm = self.max_iso_force * self._muscle_part(lm, ldot, excitation)
        return ca.if_else(l - self.tendon_slack_length < low, 0, ca.fmax(fm, 0))
