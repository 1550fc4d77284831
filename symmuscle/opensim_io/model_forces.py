"""The forces of a whole OpenSim model: muscles with their full paths, and actuators.

:func:`add_osim_forces` adds to a :class:`~symmuscle.model.MechModel` whose
skeleton (bodies, joints, coordinates) is already built:

* every ``Millard2012EquilibriumMuscle``, ``Thelen2003Muscle`` and
  ``DeGrooteFregly2016Muscle`` of the ForceSet as a
  :class:`~symmuscle.model.MultiPointMuscle` of the same name, with the
  material and activation dynamics of :func:`~symmuscle.opensim_io.read_osim_muscles`
  / :func:`~symmuscle.opensim_io.muscle_from_osim`, and its GeometryPath:
  ``PathPoint``, ``ConditionalPathPoint`` (``socket_coordinate``, ``range``),
  ``MovingPathPoint`` (``x/y/z_location`` functions of one coordinate; an
  unconnected socket evaluates its function at 0, as OpenSim) and the
  ``PathWrapSet`` (``wrap_object``, ``range``) over ``WrapCylinder`` ->
  :class:`~symmuscle.model.RigidCylinder`, ``WrapSphere`` ->
  :class:`~symmuscle.model.RigidSphere`, ``WrapEllipsoid`` ->
  :class:`~symmuscle.model.RigidEllipsoid` (``translation``,
  ``xyz_body_rotation``, ``quadrant``, ``active``), looked up by name in the
  ``WrapObjectSet`` of every body, of ground and of joint offset frames;
* every ``CoordinateActuator`` (``coordinate``, ``optimal_force``,
  ``min_control``, ``max_control``; OpenSim's default control bounds are
  unbounded) as a :class:`~symmuscle.model.CoordinateActuator`.

Everything else is returned as :class:`UnsupportedForce` entries (kind,
name, reason) and left out: other force classes (contact, point and torque
actuators, CoordinateLimitForce, expression-based forces, PathSpring,
PathActuator) and muscles whose path the project cannot represent (a
WrapTorus or another wrap object class, a path that is not a GeometryPath, a
moving point whose x, y, z follow different coordinates).  The model's
inputs are the muscles' excitations and the actuators' controls.

Where the geometry deliberately differs from OpenSim 4.6 (see
:mod:`symmuscle.model.wrapping` and :mod:`symmuscle.model.wrapping_ellipsoid`):
wrapped segments are true geodesics (OpenSim's cylinder and ellipsoid
tangent points are approximate, its multi-wrap iteration stops at 0.5 mm and
reads stale tangent points); moment arms are ``-dL/dq`` everywhere (OpenSim's
``computeMomentArm`` applies no force along a segment between two points of
one body, which matters where such a segment has a MovingPathPoint, and
differentiates a MovingPathPoint unclamped beyond its coordinate's range).
The PathWrap ``method`` (hybrid, midpoint, axial: OpenSim's ellipsoid
heuristics) has no counterpart: the ellipsoid wrap is the geodesic.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..model import (CoordinateActuator, MultiPointMuscle, RigidCylinder, RigidEllipsoid,
                     RigidSphere)
from ..model.path_points import ConditionalPathPoint, MovingPathPoint, PathPoint
from ..model.path_functions import Constant
from ..model.wrapping import body_xyz_rotation, parse_quadrant
from .functions import numbers, read_function
from .mapping import SUPPORTED_CLASSES, parse_bool, parse_float
from .reader import _set_objects, read_muscle_element, set_osim_activation

if TYPE_CHECKING:
    from ..model.mech_model import MechModel
    from .model_reader import OsimFrames


class UnsupportedForce(NamedTuple):
    """An element of the model file that was not imported: its class (``kind``),
    its ``name`` and the ``reason``."""

    kind: str
    name: str
    reason: str


class _Skipped(Exception):
    """An element that cannot be represented (becomes an UnsupportedForce)."""


#: Forces of other classes and why they are not imported.
_OTHER_FORCES = {
    "HuntCrossleyForce": "contact forces are not modelled",
    "SmoothSphereHalfSpaceForce": "contact forces are not modelled",
    "ElasticFoundationForce": "contact forces are not modelled",
    "CoordinateLimitForce": "OpenSim's law K S(d) d (S a quintic step over the "
                            "transition, then K d; separate upper and lower stiffness) "
                            "is not symmuscle's CoordinateLimitForce (K (d - transition/2) "
                            "beyond the transition, one stiffness)",
    "PathSpring": "its law K max(0, L - L0) (1 + D dL/dt) has no symmuscle material",
    "PathActuator": "path actuators are not imported",
    "PointActuator": "point actuators are not imported",
    "TorqueActuator": "torque actuators are not imported",
    "ExpressionBasedCoordinateForce": "expression-based forces are not imported",
}
_WRAP_CLASSES = ("WrapCylinder", "WrapSphere", "WrapEllipsoid")


def add_osim_forces(model: MechModel, root: ET.Element, frames: OsimFrames, coordinates: dict,
                    source: str, strict: bool = False) -> list[UnsupportedForce]:
    """Add the supported forces of the ``<Model>`` element ``root`` to ``model``.

    ``frames.resolve(socket_path, owner_path)`` gives the frame a socket names
    (``.body``: the RigidBody, ``None`` for ground; ``.rotation``: frame axes in
    body axes; ``.translation``: frame origin relative to the body's centre of
    mass); ``coordinates`` maps coordinate names to the model's Coordinates;
    ``source`` names the file in messages.  Returns the
    :class:`UnsupportedForce` entries of what was left out (the caller warns,
    or raises with ``strict``); with ``strict`` an unsupported entry raises
    ``ValueError`` at once.  Malformed values (unreadable numbers, an unknown
    frame or coordinate) raise ``ValueError`` naming the file and the element.
    """
    reader = _ForceReader(model, root, frames, coordinates, source)
    unsupported = []
    for element in reader.force_elements():
        try:
            reader.add(element)
        except _Skipped as why:
            entry = UnsupportedForce(element.tag, element.get("name", ""), str(why))
            if strict:
                raise ValueError(f"{source}: {entry.kind} {entry.name!r} is not supported: "
                                 f"{entry.reason}") from None
            unsupported.append(entry)
    return unsupported


def _last(path: str) -> str:
    """The last component of a socket path (``/jointset/knee/knee_angle`` -> ``knee_angle``)."""
    return path.strip().rstrip("/").split("/")[-1]


def _text(element, tag):
    child = element.find(tag)
    return None if child is None else (child.text or "").strip()


class _ForceReader:
    def __init__(self, model, root, frames, coordinates, source):
        self.model, self.root, self.frames = model, root, frames
        self.coordinates, self.source = coordinates, source
        self.file_defaults = root.find("defaults")
        self.wrap_elements = self._wrap_elements()
        self.surfaces = {}

    # -- the file ------------------------------------------------------------------
    def force_elements(self):
        for force_set in self.root.findall("ForceSet"):
            if force_set.get("file"):
                raise ValueError(f"{self.source}: <ForceSet file={force_set.get('file')!r}> "
                                 "refers to a separate file, which is not supported")
            objects = force_set.find("objects")
            yield from [] if objects is None else list(objects)

    def _wrap_elements(self):
        """wrap object name -> (element, owner frame path), first owner wins."""
        found = {}
        owners = [(body, f"/bodyset/{body.get('name')}")
                  for body in _set_objects(self.root, "BodySet")]
        ground = self.root.find("Ground")
        if ground is not None:
            owners.insert(0, (ground, "/ground"))
        for joint in _set_objects(self.root, "JointSet"):
            for frame in joint.iter("PhysicalOffsetFrame"):
                owners.append((frame, f"/jointset/{joint.get('name')}/{frame.get('name')}"))
        for owner, path in owners:
            for wrap in _set_objects(owner, "WrapObjectSet"):
                found.setdefault(wrap.get("name"), (wrap, path))
        return found

    def where(self, element):
        return f"{self.source}: {element.tag} {element.get('name')!r}"

    # -- forces --------------------------------------------------------------------
    def add(self, element):
        name = element.get("name")
        if not name:
            raise ValueError(f"{self.source}: a <{element.tag}> in the ForceSet has no name")
        if self.model.find(name) is not None:
            raise _Skipped(f"the model already has a component named {name!r}")
        if element.tag in SUPPORTED_CLASSES:
            self.add_muscle(element)
        elif element.tag == "CoordinateActuator":
            self.add_coordinate_actuator(element)
        else:
            raise _Skipped(_OTHER_FORCES.get(element.tag, "this force class is not supported"))

    def add_muscle(self, element):
        osim = read_muscle_element(element, self.source, file_defaults=self.file_defaults,
                                   path=False)
        points, wraps = self.read_path(element)
        muscle = MultiPointMuscle(osim.name, material=osim.material, points=points,
                                  wraps=wraps)
        set_osim_activation(muscle, osim)
        self.model.add_axial_spring(muscle)

    def add_coordinate_actuator(self, element):
        where = self.where(element)
        coordinate = self.coordinate(_text(element, "coordinate") or "", where)
        values = {tag: self.number(element, tag, default, where) for tag, default in
                  (("optimal_force", 1.0), ("min_control", -math.inf),
                   ("max_control", math.inf))}
        try:
            actuator = CoordinateActuator(coordinate, values["optimal_force"],
                                          element.get("name"), values["min_control"],
                                          values["max_control"])
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
        self.model.add_actuator(actuator)

    def number(self, element, tag, default, where):
        text = _text(element, tag)
        if text is None:
            return default
        try:
            return float(text) if text.lower().lstrip("+-") in ("inf", "infinity") \
                else parse_float(text)
        except ValueError:
            raise ValueError(f"{where}: <{tag}> must be a number, got {text!r}") from None

    def coordinate(self, path, where):
        name = _last(path)
        if name not in self.coordinates:
            raise ValueError(f"{where}: unknown coordinate {path!r} (coordinates: "
                             f"{', '.join(sorted(self.coordinates))})")
        return self.coordinates[name]

    # -- paths ---------------------------------------------------------------------
    def read_path(self, element):
        """(points, (surface, range) pairs) of a muscle's GeometryPath."""
        path = element.find("GeometryPath")
        if path is None:
            others = [c.tag for c in element if c.tag.endswith("Path")]
            raise _Skipped(f"its path ({', '.join(others) or 'none'}) is not a GeometryPath")
        owner = f"/forceset/{element.get('name')}/{path.get('name', 'geometrypath')}"
        points = [self.path_point(point, f"{owner}/{point.get('name', '')}",
                                  self.where(element))
                  for point in _set_objects(path, "PathPointSet")]
        wraps = [self.path_wrap(wrap, self.where(element))
                 for wrap in _set_objects(path, "PathWrapSet")]
        return points, wraps

    def frame(self, point, owner, where):
        socket = _text(point, "socket_parent_frame")
        if socket is None:                       # OpenSim 3.x: <body>name</body>
            body = _text(point, "body")
            if not body:
                raise ValueError(f"{where}: {point.tag} {point.get('name')!r} has no "
                                 "<socket_parent_frame>")
            socket = "/ground" if body == "ground" else f"/bodyset/{body}"
        try:
            return self.frames.resolve(socket, owner)
        except (KeyError, ValueError) as error:
            raise ValueError(f"{where}: {point.tag} {point.get('name')!r}: frame "
                             f"{socket!r}: {error}") from None

    def path_point(self, point, owner, where):
        label = f"{where}: {point.tag} {point.get('name')!r}"
        frame = self.frame(point, owner, where)
        name = point.get("name")
        if point.tag == "MovingPathPoint":
            return self.moving_point(point, frame, label)
        if point.tag not in ("PathPoint", "ConditionalPathPoint"):
            raise _Skipped(f"path point {name!r} is a {point.tag}, which is not supported")
        location = frame.translation + frame.rotation @ np.array(
            numbers(point, "location", label, count=3))
        if point.tag == "PathPoint":
            return PathPoint(frame.body, location, name)
        coordinate = self.coordinate(_text(point, "socket_coordinate")
                                     or _text(point, "coordinate") or "", label)
        lo_hi = numbers(point, "range", label, count=2)
        try:
            return ConditionalPathPoint(frame.body, location, coordinate, lo_hi, name)
        except ValueError as error:
            raise ValueError(f"{label}: {error}") from None

    def moving_point(self, point, frame, label):
        sockets = {axis: _text(point, f"socket_{axis}_coordinate") for axis in "xyz"}
        names = {_last(s) for s in sockets.values() if s}
        if len(names) > 1:
            raise _Skipped(f"moving path point {point.get('name')!r} follows several "
                           f"coordinates ({', '.join(sorted(names))}); one is supported")
        functions = []
        for axis in "xyz":
            holder = point.find(f"{axis}_location")
            if holder is None or len(holder) != 1:
                raise ValueError(f"{label}: <{axis}_location> must hold one function element")
            function = read_function(holder[0], f"{label} {axis}_location")
            if not sockets[axis]:           # OpenSim: an unconnected socket reads 0
                function = Constant(float(function(0.0)))
            functions.append(function)
        if not names:
            location = np.array([float(f(0.0)) for f in functions])
            return PathPoint(frame.body, frame.translation + frame.rotation @ location,
                             point.get("name"))
        coordinate = self.coordinate(names.pop(), label)
        rotation = None if np.array_equal(frame.rotation, np.eye(3)) else frame.rotation
        try:
            return MovingPathPoint(frame.body, coordinate, *functions, name=point.get("name"),
                                   translation=frame.translation, rotation=rotation)
        except ValueError as error:
            raise ValueError(f"{label}: {error}") from None

    def path_wrap(self, wrap, where):
        label = f"{where}: PathWrap {wrap.get('name')!r}"
        name = _text(wrap, "wrap_object")
        if not name:
            raise ValueError(f"{label} has no <wrap_object>")
        if name not in self.wrap_elements:
            raise ValueError(f"{label}: no wrap object named {name!r} in any WrapObjectSet "
                             f"(found: {', '.join(sorted(self.wrap_elements)) or 'none'})")
        start, end = numbers(wrap, "range", label, [-1, -1], 2)
        if start != int(start) or end != int(end):
            raise ValueError(f"{label}: <range> must be two integers, got {start}, {end}")
        return self.surface(name), (int(start), int(end))

    def surface(self, name):
        """The symmuscle wrap surface of the wrap object ``name`` (one per object)."""
        if name not in self.surfaces:
            element, owner = self.wrap_elements[name]
            self.surfaces[name] = self.build_surface(element, owner)
        return self.surfaces[name]

    def build_surface(self, element, owner):
        label = f"{self.source}: {element.tag} {element.get('name')!r}"
        if element.tag not in _WRAP_CLASSES:
            raise _Skipped(f"its path wraps over the {element.tag} {element.get('name')!r}; "
                           f"supported wrap objects: {', '.join(_WRAP_CLASSES)}")
        frame = self.frames.resolve(owner, owner)
        translation = frame.translation + frame.rotation @ np.array(
            numbers(element, "translation", label, [0, 0, 0], 3))
        rotation = frame.rotation @ body_xyz_rotation(
            numbers(element, "xyz_body_rotation", label, [0, 0, 0], 3))
        quadrant = _text(element, "quadrant") or "all"
        try:
            parse_quadrant(quadrant)
            common = dict(frame=frame.body, translation=translation, rotation=rotation,
                          quadrant=quadrant)
            if element.tag == "WrapCylinder":
                surface = RigidCylinder(element.get("name"),
                                        self.number(element, "radius", 1.0, label),
                                        self.number(element, "length", 1.0, label), **common)
            elif element.tag == "WrapSphere":
                surface = RigidSphere(element.get("name"),
                                      self.number(element, "radius", 0.05, label), **common)
            else:
                surface = RigidEllipsoid(element.get("name"),
                                         numbers(element, "dimensions", label, [0.05] * 3, 3),
                                         **common)
        except ValueError as error:
            raise ValueError(f"{label}: {error}") from None
        active = _text(element, "active")
        if active is not None:
            try:
                surface.active = parse_bool(active)
            except ValueError:
                raise ValueError(f"{label}: <active> must be true or false, got "
                                 f"{active!r}") from None
        return surface
