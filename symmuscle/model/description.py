"""Build a jointed :class:`~symmuscle.model.MechModel` from a model description.

A description is a dict (or a JSON file) in the format of the package data
``symmuscle/data/arm.json``:

* ``gravity`` (3); ``bodies``: ``name``, ``mass``, ``mass_center`` (in the body
  frame), ``inertia`` ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` about the centre of mass;
* ``joints``: ``name``, ``type`` (``hinge``, ``slider``, ``universal``, ``planar``,
  ``spherical``, ``free``, ``weld``), ``parent`` (a body or ``"ground"``),
  ``child``, ``location_in_parent`` / ``orientation_in_parent`` and
  ``location_in_child`` / ``orientation_in_child`` (body-fixed XYZ angles,
  OpenSim's convention) and ``coordinates`` (``name``, ``default_value``,
  ``default_speed``, ``range``, ``clamped``, ``locked``);
* ``wrap_surfaces``: ``cylinder`` (``radius``, ``length``) or ``sphere``
  (``radius``) on a ``body`` at ``translation`` / ``xyz_body_rotation``, with a
  ``quadrant``;
* ``muscles``: ``type`` ``DeGrooteFregly2016`` with ``max_isometric_force``,
  ``optimal_fiber_length``, ``tendon_slack_length``,
  ``pennation_angle_at_optimal``; a ``path`` of ``point`` / ``conditional``
  (``coordinate``, ``range``) / ``moving`` (``coordinate``, functions ``x``,
  ``y``, ``z`` of type ``constant``, ``linear`` or ``polynomial``) points, and
  ``wraps`` (``surface``, ``range``).

Description frames have their origin anywhere in the body (OpenSim's body
frame); a :class:`~symmuscle.model.RigidBody`'s origin is its centre of mass,
so every location on a body is shifted by ``-mass_center`` here.  Body
``position`` outputs are therefore centre-of-mass positions: the description
frame's origin is ``position - R mass_center``.

Muscles are rigid-tendon DeGrooteFregly2016 materials without activation
dynamics by default (OpenSim's ``ignore_tendon_compliance`` and
``ignore_activation_dynamics``); ``rigid_tendon=False`` /
``activation_dynamics=True`` of :func:`build_model` switch them on.
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path

import numpy as np

from ..materials import DeGrooteFregly2016AxialMuscle
from .coordinates import Coordinate
from .joints import (FreeJoint, HingeJoint, PlanarJoint, SliderJoint, SolidJoint,
                     SphericalJoint, UniversalJoint)
from .mech_model import MechModel
from .path_functions import Constant, PolynomialFunction
from .paths import ConditionalPathPoint, MovingPathPoint, MultiPointMuscle, PathPoint
from .rigid_body import RigidBody
from .wrapping import RigidCylinder, RigidSphere, body_xyz_rotation

JOINTS = {"hinge": HingeJoint, "pin": HingeJoint, "slider": SliderJoint,
          "universal": UniversalJoint, "planar": PlanarJoint, "spherical": SphericalJoint,
          "ball": SphericalJoint, "free": FreeJoint, "weld": SolidJoint, "solid": SolidJoint}


def load_description(source: dict | str | os.PathLike) -> dict:
    """A description dict from a dict, a JSON file path, or a packaged model
    name (``"arm"`` reads ``symmuscle/data/arm.json``)."""
    if isinstance(source, dict):
        return source
    path = Path(source)
    if not path.suffix and not path.exists():
        path = Path(str(resources.files("symmuscle") / "data" / f"{source}.json"))
    if not path.exists():
        raise ValueError(f"model description {source!r} is neither a file nor a packaged "
                         f"model")
    return json.loads(path.read_text())


def _inertia(values, body):
    if len(values) != 6:
        raise ValueError(f"body {body!r}: inertia must be [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], "
                         f"got {values!r}")
    xx, yy, zz, xy, xz, yz = (float(v) for v in values)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _function(spec, shift, owner):
    kind = spec.get("type")
    if kind == "constant":
        return Constant(float(spec["value"]) - shift)
    if kind in ("linear", "polynomial"):
        coefficients = [float(c) for c in spec["coefficients"]]
        coefficients[-1] -= shift
        return PolynomialFunction(coefficients)
    raise ValueError(f"{owner}: function type must be 'constant', 'linear' or 'polynomial', "
                     f"got {kind!r}")


class _Loader:
    def __init__(self, description, rigid_tendon, activation_dynamics):
        self.d = description
        self.rigid_tendon, self.activation_dynamics = rigid_tendon, activation_dynamics
        self.model = MechModel(description.get("name", "model"))
        self.bodies, self.centers, self.coordinates, self.surfaces = {}, {}, {}, {}

    def frame(self, name, owner):
        if name in (None, "ground"):
            return None
        if name not in self.bodies:
            raise ValueError(f"{owner}: unknown body {name!r} (bodies: {sorted(self.bodies)})")
        return self.bodies[name]

    def local(self, body_name, location):
        """A description location on ``body_name`` relative to the centre of mass."""
        center = self.centers.get(body_name, np.zeros(3))
        return np.asarray(location, dtype=float) - center

    def build(self) -> MechModel:
        if "gravity" in self.d:
            self.model.set_gravity(self.d["gravity"])
        for spec in self.d.get("bodies", []):
            body = RigidBody(spec["name"], spec["mass"], _inertia(spec["inertia"], spec["name"]))
            self.bodies[spec["name"]] = self.model.add_rigid_body(body)
            self.centers[spec["name"]] = np.asarray(spec.get("mass_center", [0, 0, 0]), float)
        for spec in self.d.get("joints", []):
            self.joint(spec)
        for spec in self.d.get("wrap_surfaces", []):
            self.surface(spec)
        for spec in self.d.get("muscles", []):
            self.muscle(spec)
        return self.model

    def joint(self, spec):
        name = spec["name"]
        if spec.get("type") not in JOINTS:
            raise ValueError(f"joint {name!r}: type must be one of {sorted(JOINTS)}, got "
                             f"{spec.get('type')!r}")
        cls = JOINTS[spec["type"]]
        coordinates = []
        for (default, kind), c in zip(cls.COORDINATES, spec.get("coordinates", [])):
            coordinate = Coordinate(c["name"], kind, c.get("default_value", 0.0),
                                    c.get("default_speed", 0.0),
                                    c.get("range", (-np.inf, np.inf)), c.get("clamped", False),
                                    c.get("locked", False))
            coordinates.append(coordinate)
            self.coordinates[coordinate.name] = coordinate
        joint = cls(name, self.frame(spec["parent"], f"joint {name!r}"),
                    self.frame(spec["child"], f"joint {name!r}"),
                    location_in_parent=self.local(spec["parent"],
                                                  spec.get("location_in_parent", [0, 0, 0])),
                    orientation_in_parent=body_xyz_rotation(
                        spec.get("orientation_in_parent", [0, 0, 0])),
                    location_in_child=self.local(spec["child"],
                                                 spec.get("location_in_child", [0, 0, 0])),
                    orientation_in_child=body_xyz_rotation(
                        spec.get("orientation_in_child", [0, 0, 0])),
                    coordinates=coordinates or None)
        self.model.add_joint(joint)

    def coordinate(self, name, owner):
        if name not in self.coordinates:
            raise ValueError(f"{owner}: unknown coordinate {name!r} (coordinates: "
                             f"{sorted(self.coordinates)})")
        return self.coordinates[name]

    def surface(self, spec):
        name, body = spec["name"], spec.get("body", "ground")
        common = dict(frame=self.frame(body, f"wrap surface {name!r}"),
                      translation=self.local(body, spec.get("translation", [0, 0, 0])),
                      xyz_body_rotation=spec.get("xyz_body_rotation", [0, 0, 0]),
                      quadrant=spec.get("quadrant", "all"))
        if spec["type"] == "cylinder":
            surface = RigidCylinder(name, spec["radius"], spec["length"], **common)
        elif spec["type"] == "sphere":
            surface = RigidSphere(name, spec["radius"], **common)
        else:
            raise ValueError(f"wrap surface {name!r}: type must be 'cylinder' or 'sphere', got "
                             f"{spec['type']!r}")
        self.surfaces[name] = surface

    def path_point(self, spec, owner):
        body = spec.get("body", "ground")
        frame = self.frame(body, owner)
        kind = spec.get("type", "point")
        if kind == "point":
            return PathPoint(frame, self.local(body, spec["location"]))
        if kind == "conditional":
            return ConditionalPathPoint(frame, self.local(body, spec["location"]),
                                        self.coordinate(spec["coordinate"], owner),
                                        spec["range"])
        if kind == "moving":
            center = self.centers.get(body, np.zeros(3))
            functions = [_function(spec[axis], center[k], f"{owner} moving point {axis}")
                         for k, axis in enumerate("xyz")]
            return MovingPathPoint(frame, self.coordinate(spec["coordinate"], owner),
                                   *functions)
        raise ValueError(f"{owner}: path point type must be 'point', 'conditional' or "
                         f"'moving', got {kind!r}")

    def muscle(self, spec):
        name = spec["name"]
        if spec.get("type") != "DeGrooteFregly2016":
            raise ValueError(f"muscle {name!r}: type must be 'DeGrooteFregly2016', got "
                             f"{spec.get('type')!r}")
        material = DeGrooteFregly2016AxialMuscle(
            spec["max_isometric_force"], spec["optimal_fiber_length"],
            spec["tendon_slack_length"], spec.get("pennation_angle_at_optimal", 0.0))
        material.set_properties(rigid_tendon=self.rigid_tendon)
        muscle = MultiPointMuscle(name, material=material,
                                  points=[self.path_point(p, f"muscle {name!r}")
                                          for p in spec["path"]])
        muscle.activation_dynamics = self.activation_dynamics
        for wrap in spec.get("wraps", []):
            if wrap["surface"] not in self.surfaces:
                raise ValueError(f"muscle {name!r}: unknown wrap surface {wrap['surface']!r}")
            muscle.add_wrappable(self.surfaces[wrap["surface"]], wrap.get("range", (-1, -1)))
        self.model.add_axial_spring(muscle)


def build_model(description: dict | str | os.PathLike = "arm", rigid_tendon: bool = True,
                activation_dynamics: bool = False) -> MechModel:
    """The :class:`MechModel` of a description (dict, JSON path or packaged
    name, default the packaged arm); see the module docstring."""
    return _Loader(load_description(description), rigid_tendon, activation_dynamics).build()
