"""Point-to-point force components: AxialSpring and Muscle.

A component holds a material and a rest length ``l0``; its tension at length
``l`` and length rate ``ldot`` is ``material.compute_f(l, ldot, l0, excitation)``.
Positive tension pulls the two end points together.

In a :class:`~symmuscle.model.MechModel` a spring joins two points
(:meth:`AxialSpring.set_points`).  With ``u = (p1 - p0)/|p1 - p0|`` point 0
gets ``+F u`` and point 1 gets ``-F u``; ``ldot = u . (v1 - v0)``; zero length
gives zero force.  A compliant-tendon equilibrium material (Millard2012,
Thelen2003 with ``rigid_tendon`` off) gives the spring a state, its muscle
length ``lm``, governed by the implicit equation
``material.regularized_residual(l, lm, lm_dot, a) = 0`` (the equilibrium
residual, regularized for slack tendons so that it determines ``lm`` in every
state; see :mod:`symmuscle.materials.equilibrium`); the tension is then
``material.regularized_tendon_force(l, lm)`` (both from one
``material.regularized_equilibrium``).  A DeGrooteFregly2016 or Millard2012
material with ``tendon_force_state`` uses the normalized tendon force ``ft``
as its state instead (De Groote's implicit formulation).  A muscle with
``activation_dynamics`` has an activation state ``a`` with
``da/dt = activation_rate(e, a)`` (:mod:`symmuscle.activation`), and its
material sees ``a`` instead of the excitation.

:meth:`AxialSpring.internal_states` names these states in order and
:meth:`AxialSpring.tension` returns the tension together with their implicit
equations, which the model DAE stacks into its residual.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from ..activation import activation_rate, opensim_activation_rate
from ..attributes import CheckedAttributes
from ..evaluation import Value, is_symbolic
from ..materials import (AxialMaterial, EquilibriumAxialMuscle, LinearAxialMaterial,
                         SimpleAxialMuscle)
from ..materials.properties import POSITIVE, Property, Range
from .points import checked_number, finite_number

if TYPE_CHECKING:
    from .points import Point


def _clamp_unit(name, value) -> float:
    """A finite number clamped to [0, 1] (as ArtiSynth does); NaN and non-numbers raise."""
    return min(max(finite_number(value, name), 0.0), 1.0)


class AxialSpring(CheckedAttributes):
    """A spring between two points; default material ``LinearAxialMaterial(1, 0)``.

    ``AxialSpring(name=None, rest_length=0)``.  A muscle material assigned to a
    plain spring is always evaluated with excitation 0.
    """

    def __init__(self, name=None, rest_length=0.0, material=None):
        self.name = name
        self.rest_length = finite_number(rest_length, "rest_length")
        self._material = None
        self._points = (None, None)
        self._muscle_length = None
        self.set_material(material if material is not None else self.default_material())

    # -- end points ------------------------------------------------------------
    def set_points(self, p0: Point, p1: Point) -> None:
        """Attach the spring between points ``p0`` and ``p1`` (Particle or FrameMarker)."""
        if p0 is None or p1 is None or p0 is p1:
            raise ValueError("set_points needs two distinct points")
        self._points = (p0, p1)

    def get_first_point(self) -> Point | None:
        """The first end point (None before :meth:`set_points`)."""
        return self._points[0]

    def get_second_point(self) -> Point | None:
        """The second end point (None before :meth:`set_points`)."""
        return self._points[1]

    # -- muscle-length state (compliant equilibrium materials) -----------------
    def has_muscle_length_state(self) -> bool:
        """True when the material is an equilibrium muscle with a compliant tendon."""
        return isinstance(self._material, EquilibriumAxialMuscle) and \
            not self._material.rigid_tendon

    def set_muscle_length(self, lm: float | None) -> None:
        """Initial muscle length lm of a compliant equilibrium material (as
        ArtiSynth's ``material.setMuscleLength``); ``None`` means "the
        zero-velocity equilibrium at the initial length"."""
        self._muscle_length = None if lm is None else checked_number(lm, "muscle_length", 0)

    def get_muscle_length(self) -> float | None:
        """The initial muscle length set by :meth:`set_muscle_length` (None: equilibrium)."""
        return self._muscle_length

    def material_state(self) -> str | None:
        """The material's state in a model: ``"muscle_length"``,
        ``"normalized_tendon_force"`` or ``None``."""
        if not self.has_muscle_length_state():
            return None
        if getattr(self._material, "tendon_force_state", False):
            return "normalized_tendon_force"
        return "muscle_length"

    def internal_states(self) -> list:
        """Names of this component's own states in a model DAE, in order."""
        state = self.material_state()
        return [state] if state else []

    def internal_state_bounds(self) -> dict:
        """Default optimal-control bounds ``(lower, upper)`` of internal states,
        by name: the normalized tendon force's, from the material
        (``tendon_force_state_bounds()``)."""
        if self.material_state() == "normalized_tendon_force":
            return {"normalized_tendon_force": self._material.tendon_force_state_bounds()}
        return {}

    def activation(self, excitation: Value, states: dict) -> Value:
        """What the material receives as activation."""
        return excitation

    def tension(self, l: Value, ldot: Value, excitation: Value, states: dict | None = None,
                rates: dict | None = None) -> tuple[Value, list]:
        """Tension as a CasADi expression, and the implicit equations of the
        :meth:`internal_states` (``states`` / ``rates``: name -> expression)."""
        material = self._material
        material.check_properties()
        states, rates = states or {}, rates or {}
        a = self.activation(excitation, states)
        rows = self.activation_rows(excitation, states, rates)
        kind = self.material_state()
        if kind == "muscle_length":
            lm, lm_dot = states[kind], rates[kind]
            residual, tension = material.regularized_equilibrium(l, lm, lm_dot, a)
            rows.append(residual)
            return tension, rows
        if kind == "normalized_tendon_force":
            ft, ft_dot = states[kind], rates[kind]
            rows.append(material.implicit_tendon_force_residual(l, ldot, ft, ft_dot, a))
            return material.tension_from_tendon_force(ft), rows
        return material.force(l, ldot, self.rest_length, a), rows

    def activation_rows(self, excitation: Value, states: dict, rates: dict) -> list:
        """The implicit equations of the activation state (none for a spring)."""
        return []

    @staticmethod
    def default_material() -> AxialMaterial:
        """The material of a new spring: ``LinearAxialMaterial(1, 0)``."""
        return LinearAxialMaterial(1.0, 0.0)

    def set_material(self, material: AxialMaterial) -> None:
        """Store a copy of ``material`` (later changes to the argument do not affect the spring)."""
        if not isinstance(material, AxialMaterial):
            raise ValueError(f"material must be an AxialMaterial, got {type(material).__name__}")
        self._material = material.copy()

    def get_material(self) -> AxialMaterial:
        """The spring's material (its own copy)."""
        return self._material

    @property
    def material(self) -> AxialMaterial:
        """The spring's material (its own copy)."""
        return self._material

    def set_rest_length(self, l0: float) -> None:
        """The rest length (a finite number, m)."""
        self.rest_length = finite_number(l0, "rest_length")

    def get_rest_length(self) -> float:
        """The rest length (m)."""
        return self.rest_length

    def get_excitation(self) -> Value:
        """0: a plain spring's material is evaluated without excitation."""
        return 0.0

    def compute_f(self, l: Value, ldot: Value = 0.0) -> Value:
        """Tension at length ``l`` and length rate ``ldot``."""
        return self._material.compute_f(l, ldot, self.rest_length, self.get_excitation())

    def compute_dfdl(self, l: Value, ldot: Value = 0.0) -> Value:
        """d(tension)/dl at length ``l`` and length rate ``ldot``."""
        return self._material.compute_dfdl(l, ldot, self.rest_length, self.get_excitation())

    def compute_dfdldot(self, l: Value, ldot: Value = 0.0) -> Value:
        """d(tension)/d(ldot) at length ``l`` and length rate ``ldot``."""
        return self._material.compute_dfdldot(l, ldot, self.rest_length, self.get_excitation())

    def force_scaling(self) -> float:
        """The material's ``force_scaling`` (1 when it has none)."""
        return getattr(self._material, "force_scaling", 1.0)

    def get_force_norm(self, l: Value, ldot: Value = 0.0) -> Value:
        """|F| / force_scaling in N, ArtiSynth's ``forceNorm`` output (not F/Fo:
        see :meth:`Muscle.get_normalized_force`)."""
        f = self.compute_f(l, ldot)
        return (ca.fabs(f) if is_symbolic(f) else abs(f)) / self.force_scaling()

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r}, rest_length={self.rest_length!r}, " \
               f"material={self._material!r})"


class Muscle(AxialSpring):
    """A spring whose material receives the muscle's excitation; default material
    ``SimpleAxialMuscle(1, 0, 1)``.  ``Muscle(name=None, rest_length=0)``.

    As in ArtiSynth there is no activation dynamics by default: the excitation
    is passed to the material as its activation.  ``activation_dynamics=True``
    adds first-order activation dynamics with the time constants below (a
    state of the model, see :mod:`symmuscle.activation`): De Groote's smooth
    law, or with ``opensim_activation`` the law of OpenSim's Millard2012 and
    Thelen2003 muscles with the floor ``minimum_activation``.
    """

    activation_dynamics = Property(False, "first-order activation dynamics", kind=bool)
    activation_time_constant = Property(0.015, "activation time constant tau_a (s)", POSITIVE)
    deactivation_time_constant = Property(0.060, "deactivation time constant tau_d (s)",
                                          POSITIVE)
    activation_smoothing = Property(0.1, "smoothing b of the activation/deactivation switch",
                                    POSITIVE)
    opensim_activation = Property(
        False, "OpenSim's Millard2012/Thelen2003 law instead (sharp switch, floor)", kind=bool)
    minimum_activation = Property(0.0, "activation floor of the OpenSim law",
                                  Range(0.0, 1.0))

    def __init__(self, name=None, rest_length=0.0, material=None):
        self._excitation = 0.0
        self._activation = None
        super().__init__(name, rest_length, material)

    def set_activation(self, activation: float | None) -> None:
        """Initial activation for ``activation_dynamics`` (clamped to [0, 1]);
        ``None``, the default, means "equal to the excitation"."""
        self._activation = None if activation is None else _clamp_unit("activation", activation)

    def get_activation(self) -> Value:
        """The activation state (the excitation without activation dynamics)."""
        if not self.activation_dynamics or self._activation is None:
            return self.get_excitation()
        return self._activation

    def _property_changed(self, name):
        """Properties of a muscle need no cache invalidation."""

    @staticmethod
    def default_material() -> AxialMaterial:
        """The material of a new muscle: ``SimpleAxialMuscle(1, 0, 1)``."""
        return SimpleAxialMuscle(1.0, 0.0, 1.0)

    def set_excitation(self, excitation: Value) -> None:
        """Set the excitation, clamped to [0, 1]."""
        if is_symbolic(excitation):
            self._excitation = ca.fmin(ca.fmax(excitation, 0), 1)
        else:
            self._excitation = _clamp_unit("excitation", excitation)

    def get_excitation(self) -> Value:
        """The current excitation (clamped to [0, 1])."""
        return self._excitation

    def max_iso_force(self) -> float | None:
        """The material's maximum isometric force Fo (N), or None when it has none
        (ArtiSynth's simple muscles and linear materials)."""
        return getattr(self.material, "max_iso_force", None)

    def get_normalized_force(self, l: Value, ldot: Value = 0.0) -> Value:
        """Tension over the maximum isometric force, F/Fo (dimensionless; the
        model output ``normalized_force``); ``ValueError`` for a material
        without Fo."""
        fo = self.max_iso_force()
        if fo is None:
            raise ValueError(f"muscle {self.name!r}: material {type(self.material).__name__} "
                             f"has no max_iso_force, so F/Fo is undefined")
        return self.compute_f(l, ldot) / fo

    def internal_states(self) -> list:
        """``activation`` (with activation dynamics), then the material's state."""
        return (["activation"] if self.activation_dynamics else []) + super().internal_states()

    def activation(self, excitation: Value, states: dict) -> Value:
        """The activation state with activation dynamics, else the excitation."""
        return states["activation"] if self.activation_dynamics else excitation

    def activation_rows(self, excitation: Value, states: dict, rates: dict) -> list:
        """The activation law's implicit equation (none without activation dynamics)."""
        if not self.activation_dynamics:
            return []
        a = states["activation"]
        if self.opensim_activation:
            return [rates["activation"] - opensim_activation_rate(
                excitation, a, self.activation_time_constant,
                self.deactivation_time_constant, self.minimum_activation)]
        return [rates["activation"] - activation_rate(
            excitation, a, self.activation_time_constant, self.deactivation_time_constant,
            self.activation_smoothing)]
