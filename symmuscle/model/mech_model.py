"""MechModel: the container of particles, rigid bodies, frame markers, axial
springs and controllers, and the source of the model's DAE residual."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..attributes import CheckedAttributes
from .axial_spring import AxialSpring
from .joints import Joint
from .points import FrameMarker, Particle, as_vector3
from .rigid_body import RigidBody

if TYPE_CHECKING:
    from ..simulation.results import OutputProbe
    from .actuators import Actuator
    from .controllers import Controller
    from .coordinate_forces import CoordinateLimitForce
    from .coordinates import Coordinate, CoordinateCoupler
    from .external_forces import ExternalForce
    from .points import Point
    from ..dae import ImplicitDAE


class MechModel(CheckedAttributes):
    """A mechanical model: ``MechModel(name="mech")``.

    ``gravity`` defaults to (0, 0, -9.8).  Components are added with the
    ``add_*`` methods and looked up by name with :meth:`get` (or the typed
    lookups).  Unnamed components are given a name (``particle0``,
    ``body0``, ``marker0``, ``spring0``, ...) when added, so every output has
    one.  :meth:`dae` turns the model into one implicit DAE residual.
    """

    def __init__(self, name="mech"):
        self.name = name
        self.gravity = np.array([0.0, 0.0, -9.8])
        self._components = {"particle": [], "body": [], "marker": [], "spring": [],
                            "joint": [], "actuator": [], "force": [], "coupler": [],
                            "external": []}
        self._controllers = []
        self._output_probes = []
        self._parameters = {}

    # -- gravity ---------------------------------------------------------------
    def set_gravity(self, gx: float | ArrayLike, gy: float | None = None,
                    gz: float | None = None) -> None:
        """``set_gravity(gx, gy, gz)`` or ``set_gravity((gx, gy, gz))``."""
        value = gx if gy is None and gz is None else (gx, gy, gz)
        self.gravity = as_vector3(value, "gravity")

    def get_gravity(self) -> np.ndarray:
        """The gravity vector (3,) (m/s^2)."""
        return np.array(self.gravity, dtype=float)

    # -- adding components -----------------------------------------------------
    def _add(self, kind, component, expected):
        if not isinstance(component, expected):
            raise ValueError(f"expected a {expected.__name__}, got {type(component).__name__}")
        if any(component is c for c in self._components[kind]):
            raise ValueError(f"{component!r} is already in model {self.name!r}")
        if component.name is None:
            component.name = f"{kind}{len(self._components[kind])}"
        if self.find(component.name) is not None:
            raise ValueError(f"model {self.name!r} already has a component named "
                             f"{component.name!r}; component names must be unique")
        if isinstance(component, Joint):
            taken = {c.name for c in self.coordinates()}
            for coordinate in component.coordinates:
                if coordinate.name in taken:
                    raise ValueError(f"model {self.name!r} already has a coordinate named "
                                     f"{coordinate.name!r}; coordinate names must be unique")
                taken.add(coordinate.name)
        self._components[kind].append(component)
        return component

    def add_particle(self, particle: Particle) -> Particle:
        """Add a particle (its name must be unique among the components)."""
        return self._add("particle", particle, Particle)

    def add_rigid_body(self, body: RigidBody) -> RigidBody:
        """Add a rigid body (its name must be unique among the components)."""
        return self._add("body", body, RigidBody)

    def add_frame_marker(self, marker: FrameMarker, frame: RigidBody | None = None,
                         loc: ArrayLike | None = None) -> FrameMarker:
        """Add ``marker``; optionally attach it to ``frame`` at body-frame location ``loc``."""
        if frame is not None:
            marker.set_frame(frame)
        if loc is not None:
            marker.set_location(loc)
        return self._add("marker", marker, FrameMarker)

    def add_axial_spring(self, spring: AxialSpring) -> AxialSpring:
        """Add a spring (or Muscle) whose points were set with ``set_points``."""
        return self._add("spring", spring, AxialSpring)

    def attach_axial_spring(self, p0: Point, p1: Point, spring: AxialSpring) -> AxialSpring:
        """Set the spring's points to ``p0`` and ``p1`` and add it."""
        spring.set_points(p0, p1)
        return self.add_axial_spring(spring)

    def add_joint(self, joint: Joint) -> Joint:
        """Add a joint (:mod:`symmuscle.model.joints`); its bodies must be in the
        model when :meth:`dae` is called.  Its name must be unique among the
        components, and its coordinates' names among the model's coordinates.
        A component may share a coordinate's name (OpenSim names coordinate
        actuators after their coordinates); their variables differ
        (``elbow.value`` and ``elbow.control``), and :meth:`dae` refuses any
        two variables with one name."""
        return self._add("joint", joint, Joint)

    def add_coordinate_coupler(self, coupler: CoordinateCoupler) -> CoordinateCoupler:
        """Add a :class:`~symmuscle.model.coordinates.CoordinateCoupler`: its
        dependent coordinate follows its independent one.  Coordinates given
        by name are looked up in the model (their joints must be added first).
        Refused: a coordinate not in the model, a dependent that is locked,
        prescribed or already coupled, and chains (a dependent that is the
        independent of another coupler, or the reverse)."""
        from .coordinates import Coordinate, CoordinateCoupler

        if not isinstance(coupler, CoordinateCoupler):
            raise ValueError(f"expected a CoordinateCoupler, got {type(coupler).__name__}")
        label = f"CoordinateCoupler {coupler.name!r}"
        ends = []
        for role in ("dependent", "independent"):
            given = getattr(coupler, role)
            name = given.name if isinstance(given, Coordinate) else given
            found = next((c for c in self.coordinates() if c.name == name), None)
            if found is None or (isinstance(given, Coordinate) and found is not given):
                raise ValueError(f"{label}: the {role} coordinate {name!r} is not a coordinate "
                                 f"of model {self.name!r} (add its joint first)")
            ends.append(found)
        dependent, independent = ends
        if dependent.locked or dependent.has_prescribed_motion():
            raise ValueError(f"{label}: the dependent coordinate {dependent.name!r} is locked or "
                             "prescribed; a coupled coordinate must be otherwise free")
        if dependent.coupler is not None:
            raise ValueError(f"{label}: coordinate {dependent.name!r} is already the dependent "
                             f"of {dependent.coupler.name!r}")
        for other in self._components["coupler"]:
            if other.independent is dependent or other.dependent is independent:
                raise ValueError(f"{label}: chains of couplers are not supported "
                                 f"({other.name!r} couples {other.dependent.name!r} to "
                                 f"{other.independent.name!r})")
        self._add("coupler", coupler, CoordinateCoupler)
        coupler.dependent, coupler.independent = dependent, independent
        dependent.coupler = coupler
        return coupler

    def coordinate_couplers(self) -> list:
        """The coordinate couplers, in the order added."""
        return list(self._components["coupler"])

    def add_actuator(self, actuator: Actuator) -> Actuator:
        """Add a :class:`~symmuscle.model.actuators.CoordinateActuator` or
        :class:`~symmuscle.model.actuators.PointToPointActuator`."""
        from .actuators import Actuator

        return self._add("actuator", actuator, Actuator)

    def add_force_effector(self, effector: CoordinateLimitForce) -> CoordinateLimitForce:
        """Add a force on coordinates, e.g. a
        :class:`~symmuscle.model.coordinate_forces.CoordinateLimitForce`."""
        from .coordinate_forces import CoordinateLimitForce

        return self._add("force", effector, CoordinateLimitForce)

    def add_external_force(self, load: ExternalForce) -> ExternalForce:
        """Add a tabulated load on a body
        (:class:`~symmuscle.model.external_forces.ExternalForce`)."""
        from .external_forces import ExternalForce

        return self._add("external", load, ExternalForce)

    def remove_external_force(self, load: ExternalForce) -> None:
        """Remove an external force added with :meth:`add_external_force`."""
        kept = [c for c in self._components["external"] if c is not load]
        if len(kept) == len(self._components["external"]):
            raise ValueError(f"{load!r} is not an external force of model {self.name!r}")
        self._components["external"] = kept

    def add_controller(self, controller: Controller) -> Controller:
        """Add an object with ``apply(t0, t1)``, called at the start of each step."""
        if not callable(getattr(controller, "apply", None)):
            raise ValueError("a controller needs an apply(t0, t1) method")
        self._controllers.append(controller)
        return controller

    def add_output_probe(self, probe: OutputProbe) -> OutputProbe:
        """Add an output probe; :func:`symmuscle.simulation.simulate` fills it."""
        self._output_probes.append(probe)
        return probe

    # -- lookups ---------------------------------------------------------------
    def particles(self) -> list:
        """The particles, in the order added."""
        return list(self._components["particle"])

    def rigid_bodies(self) -> list:
        """The rigid bodies, in the order added."""
        return list(self._components["body"])

    def frame_markers(self) -> list:
        """The frame markers, in the order added."""
        return list(self._components["marker"])

    def axial_springs(self) -> list:
        """The springs and muscles, in the order added."""
        return list(self._components["spring"])

    def joints(self) -> list:
        """The joints, in the order added."""
        return list(self._components["joint"])

    def actuators(self) -> list:
        """The actuators, in the order added."""
        return list(self._components["actuator"])

    def force_effectors(self) -> list:
        """The force effectors, in the order added."""
        return list(self._components["force"])

    def external_forces(self) -> list:
        """The external forces (tabulated loads), in the order added."""
        return list(self._components["external"])

    def coordinates(self) -> list:
        """The scalar coordinates of all joints, in joint order."""
        return [c for joint in self._components["joint"] for c in joint.coordinates]

    def coordinate(self, name: str) -> Coordinate:
        """The joint coordinate called ``name`` (``KeyError`` if there is none)."""
        for coordinate in self.coordinates():
            if coordinate.name == name:
                return coordinate
        raise KeyError(f"model {self.name!r} has no coordinate {name!r}")

    def joint(self, name: str) -> Joint:
        """The joint called ``name`` (``KeyError`` if there is none)."""
        return self._typed("joint", name)

    def controllers(self) -> list:
        """The controllers, in the order added."""
        return list(self._controllers)

    def output_probes(self) -> list:
        """The output probes, in the order added."""
        return list(self._output_probes)

    def find(self, name: str) -> Any | None:
        """The component called ``name``, or ``None``."""
        for components in self._components.values():
            for component in components:
                if component.name == name:
                    return component
        return None

    def get(self, name: str) -> Any:
        """The component called ``name`` (``KeyError`` if there is none)."""
        component = self.find(name)
        if component is None:
            raise KeyError(f"model {self.name!r} has no component {name!r}")
        return component

    def _typed(self, kind, name):
        for component in self._components[kind]:
            if component.name == name:
                return component
        raise KeyError(f"model {self.name!r} has no {kind} {name!r}")

    def particle(self, name: str) -> Particle:
        """The particle called ``name`` (``KeyError`` if there is none)."""
        return self._typed("particle", name)

    def rigid_body(self, name: str) -> RigidBody:
        """The rigid body called ``name`` (``KeyError`` if there is none)."""
        return self._typed("body", name)

    def frame_marker(self, name: str) -> FrameMarker:
        """The frame marker called ``name`` (``KeyError`` if there is none)."""
        return self._typed("marker", name)

    def axial_spring(self, name: str) -> AxialSpring:
        """The spring or muscle called ``name`` (``KeyError`` if there is none)."""
        return self._typed("spring", name)

    # -- parameters (values of symbolic material properties) ----------------------
    def set_parameter(self, name: str, value: float) -> float:
        """The numeric value of the material property symbol called ``name``
        (an entry of the DAE's parameter vector ``p``)."""
        value = float(value)
        if not np.isfinite(value):
            raise ValueError(f"parameter {name!r} must be a finite number, got {value!r}")
        self._parameters[str(name)] = value
        return value

    def get_parameter(self, name: str) -> float:
        """The value set with :meth:`set_parameter` (``ValueError`` if none is)."""
        if name not in self._parameters:
            raise ValueError(f"model {self.name!r} has no value for parameter {name!r}; set it "
                             f"with set_parameter({name!r}, value) (values are set for "
                             f"{sorted(self._parameters)})")
        return self._parameters[name]

    # -- the residual ----------------------------------------------------------
    def dae(self, joint_reactions: bool = False, share_subexpressions: bool = True) -> ImplicitDAE:
        """The model as one implicit DAE (:class:`symmuscle.dae.ImplicitDAE`,
        laid out as :mod:`symmuscle.model.residual` describes), built from
        the components' current values; ``joint_reactions`` also builds the
        joints' reaction wrenches (``ImplicitDAE.joint_reactions``);
        ``share_subexpressions`` False skips merging repeated subexpressions
        (quicker to build, slower to evaluate and differentiate)."""
        from .residual import build_dae

        return build_dae(self, joint_reactions, share_subexpressions)

    def __repr__(self):
        counts = ", ".join(f"{len(v)} {k}s" for k, v in self._components.items())
        return f"MechModel({self.name!r}: {counts})"
