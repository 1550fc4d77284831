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
``material.equilibrium_residual(l, lm, lm_dot, a) = 0``; the tension is then
``material.tendon_force(l, lm)``.
"""

from __future__ import annotations

import casadi as ca

from ..evaluation import is_symbolic
from ..materials import (AxialMaterial, EquilibriumAxialMuscle, LinearAxialMaterial,
                         SimpleAxialMuscle)


class AxialSpring:
    """A spring between two points; default material ``LinearAxialMaterial(1, 0)``.

    ``AxialSpring(name=None, rest_length=0)``.  A muscle material assigned to a
    plain spring is always evaluated with excitation 0.
    """

    def __init__(self, name=None, rest_length=0.0, material=None):
        self.name = name
        self.rest_length = float(rest_length)
        self._material = None
        self._points = (None, None)
        self._muscle_length = None
        self.set_material(material if material is not None else self.default_material())

    # -- end points ------------------------------------------------------------
    def set_points(self, p0, p1):
        """Attach the spring between points ``p0`` and ``p1`` (Particle or FrameMarker)."""
        if p0 is None or p1 is None or p0 is p1:
            raise ValueError("set_points needs two distinct points")
        self._points = (p0, p1)

    def get_first_point(self):
        return self._points[0]

    def get_second_point(self):
        return self._points[1]

    # -- muscle-length state (compliant equilibrium materials) -----------------
    def has_muscle_length_state(self) -> bool:
        """True when the material is an equilibrium muscle with a compliant tendon."""
        return isinstance(self._material, EquilibriumAxialMuscle) and \
            not self._material.rigid_tendon

    def set_muscle_length(self, lm):
        """Initial muscle length lm of a compliant equilibrium material (as
        ArtiSynth's ``material.setMuscleLength``); ``None`` means "the
        zero-velocity equilibrium at the initial length"."""
        if lm is not None:
            lm = float(lm)
            if not lm >= 0:
                raise ValueError(f"muscle_length must be in [0, inf), got {lm!r}")
        self._muscle_length = lm

    def get_muscle_length(self):
        return self._muscle_length

    def tension(self, l, ldot, excitation, lm=None, lm_dot=None):
        """Tension as a CasADi expression, and the implicit muscle-length
        equation (``None`` without a muscle-length state)."""
        material = self._material
        material.check_properties()
        if self.has_muscle_length_state():
            return (material.tendon_force(l, lm),
                    material.equilibrium_residual(l, lm, lm_dot, excitation))
        return material.force(l, ldot, self.rest_length, excitation), None

    @staticmethod
    def default_material() -> AxialMaterial:
        return LinearAxialMaterial(1.0, 0.0)

    def set_material(self, material: AxialMaterial):
        """Store a copy of ``material`` (later changes to the argument do not affect the spring)."""
        if not isinstance(material, AxialMaterial):
            raise ValueError(f"material must be an AxialMaterial, got {type(material).__name__}")
        self._material = material.copy()

    def get_material(self) -> AxialMaterial:
        return self._material

    @property
    def material(self) -> AxialMaterial:
        return self._material

    def set_rest_length(self, l0):
        self.rest_length = float(l0)

    def get_rest_length(self):
        return self.rest_length

    def get_excitation(self):
        return 0.0

    def compute_f(self, l, ldot=0.0):
        """Tension at length ``l`` and length rate ``ldot``."""
        return self._material.compute_f(l, ldot, self.rest_length, self.get_excitation())

    def compute_dfdl(self, l, ldot=0.0):
        return self._material.compute_dfdl(l, ldot, self.rest_length, self.get_excitation())

    def compute_dfdldot(self, l, ldot=0.0):
        return self._material.compute_dfdldot(l, ldot, self.rest_length, self.get_excitation())

    def force_scaling(self):
        return getattr(self._material, "force_scaling", 1.0)

    def get_force_norm(self, l, ldot=0.0):
        """|F| / force_scaling, ArtiSynth's ``forceNorm`` output."""
        f = self.compute_f(l, ldot)
        return (ca.fabs(f) if is_symbolic(f) else abs(f)) / self.force_scaling()

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r}, rest_length={self.rest_length!r}, " \
               f"material={self._material!r})"


class Muscle(AxialSpring):
    """A spring whose material receives the muscle's excitation; default material
    ``SimpleAxialMuscle(1, 0, 1)``.  ``Muscle(name=None, rest_length=0)``.

    There is no activation dynamics (as in ArtiSynth): the excitation is passed
    to the material as its activation.
    """

    def __init__(self, name=None, rest_length=0.0, material=None):
        self._excitation = 0.0
        super().__init__(name, rest_length, material)

    @staticmethod
    def default_material() -> AxialMaterial:
        return SimpleAxialMuscle(1.0, 0.0, 1.0)

    def set_excitation(self, excitation):
        """Set the excitation, clamped to [0, 1]."""
        if is_symbolic(excitation):
            self._excitation = ca.fmin(ca.fmax(excitation, 0), 1)
        else:
            self._excitation = min(max(float(excitation), 0.0), 1.0)

    def get_excitation(self):
        return self._excitation
