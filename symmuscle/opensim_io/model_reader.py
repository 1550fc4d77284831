"""A whole OpenSim model (``.osim``, format 4.x) as a :class:`~symmuscle.model.MechModel`.

:func:`read_osim_model` reads, without OpenSim:

* ``gravity``; the ``BodySet`` (``mass``, ``mass_center``, ``inertia``
  ``[Ixx Iyy Izz Ixy Ixz Iyz]`` about the mass centre).  A symmuscle
  :class:`~symmuscle.model.RigidBody` has its origin at the mass centre, so
  every location on a body is shifted by ``-mass_center`` and a body's
  ``position`` output is its mass centre: the OpenSim body origin is
  ``model.opensim.frames.resolve("/bodyset/NAME")`` placed on the body.
  A body of zero mass or singular inertia that is welded to another body
  (or to ground) is merged into it (its mass and inertia added), since it
  cannot be a body of its own; ``model.opensim.merged`` lists these.
* the ``JointSet``: every joint's ``PhysicalOffsetFrame`` chain (socket
  paths absolute or relative, with ``..``), ``CustomJoint`` (its
  ``SpatialTransform``) and ``PinJoint``, ``SliderJoint``,
  ``UniversalJoint``, ``GimbalJoint``, ``BallJoint``, ``PlanarJoint``,
  ``FreeJoint``, ``WeldJoint`` (:func:`~symmuscle.model.joints.opensim_joint`;
  all speeds are angle rates, also for BallJoint and FreeJoint).  The tree is
  built from the sockets, rooted at ground, whatever the file order; a joint
  whose child is the body nearer to ground is used reversed.  Bodies joined
  to ground by no chain of joints move freely (a free body: OpenSim adds a
  FreeJoint); a closed loop of joints is an error.
* coordinates with OpenSim's names: ``default_value``,
  ``default_speed_value``, ``range``, ``clamped``, ``locked``, and
  ``prescribed`` with a ``prescribed_function`` of time;
* ``CoordinateCouplerConstraint`` as
  :class:`~symmuscle.model.CoordinateCoupler` (the dependent coordinate
  follows the independent one);
* the ``MarkerSet`` as :class:`~symmuscle.model.FrameMarker` (names kept);
  a marker fixed in ground becomes a non-dynamic
  :class:`~symmuscle.model.Particle` at its location, as ArtiSynth models
  fixed points (its position and velocity are DAE parameters, and its
  ``position`` an output like a marker's);
* the ``ForceSet`` through :func:`symmuscle.opensim_io.model_forces.add_osim_forces`.

Everything else (other constraints, controllers, contact geometry, probes,
...) is listed in ``model.opensim.unsupported``
(:class:`Unsupported` entries: element kind, name, why) with an
:class:`~symmuscle.opensim_io.OsimImportWarning` each, or raises
``ValueError`` with ``strict=True``.

The model's name is the file's, made a valid CasADi name (:func:`model_name`).
``model.opensim`` (:class:`OsimModelInfo`) also holds ``source``,
``frames`` (an :class:`OsimFrames` resolver of socket paths, used for path
points and wrap objects) and ``coordinates`` (name -> Coordinate).
"""

from __future__ import annotations

import os
import re
import warnings
import xml.etree.ElementTree as ET
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..model.coordinates import Coordinate, CoordinateCoupler
from ..model.joints import OPENSIM_JOINT_AXES, CustomJoint, TransformAxis, opensim_joint
from ..model.mech_model import MechModel
from ..model.points import FrameMarker, Particle
from ..model.rigid_body import RigidBody
from ..model.wrapping import body_xyz_rotation
from .functions import numbers, read_function
from .reader import OsimImportWarning, _parse_model

Unsupported = namedtuple("Unsupported", "kind name reason")
Unsupported.__doc__ = """An element that was not imported: its kind (the XML tag), name and why."""

#: the Model's sets whose components are read by their own code (or ignored: visual only)
_READ_SETS = ("BodySet", "JointSet", "ConstraintSet", "MarkerSet", "ForceSet")


@dataclass(frozen=True)
class OsimFrame:
    """A resolved OpenSim frame: fixed in ``body`` (a :class:`RigidBody`, or
    ``None`` for ground) with its axes ``rotation`` (3x3, columns = frame axes
    in body axes) and its origin ``translation`` in the symmuscle body frame
    (relative to the body's mass centre)."""

    body: RigidBody | None
    rotation: np.ndarray
    translation: np.ndarray

    def location(self, point: ArrayLike) -> np.ndarray:
        """A point given in this frame, in the symmuscle body frame."""
        return self.rotation @ np.asarray(point, dtype=float) + self.translation


@dataclass
class OsimModelInfo:
    """What :func:`read_osim_model` attaches to the model as ``model.opensim``."""

    source: str
    frames: "OsimFrames"
    coordinates: dict
    unsupported: list = field(default_factory=list)
    merged: dict = field(default_factory=dict)


def _join_path(path: str, owner_path: str) -> str:
    """An absolute component path: ``path`` itself if absolute, else relative
    to ``owner_path`` (``..`` = one level up, ``.`` = the owner)."""
    parts = [] if path.startswith("/") else owner_path.strip("/").split("/")
    for part in path.split("/"):
        if part in ("", "."):
            continue
        if part == "..":
            if parts:
                parts.pop()
            continue
        parts.append(part)
    return "/" + "/".join(p for p in parts if p)


def model_name(name: str | None) -> str:
    """A model name usable as a CasADi function name: letters, digits and single
    underscores, starting with a letter (``3DGaitModel2392`` -> ``model_3DGaitModel2392``,
    ``gait10dof18musc.osim`` -> ``gait10dof18musc_osim``)."""
    cleaned = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", name or "osim_model")).strip("_")
    return cleaned if cleaned[:1].isalpha() else f"model_{cleaned}"


def _text(element, tag, default=None):
    child = element.find(tag)
    text = (child.text or "").strip() if child is not None else ""
    return text if text else default


def _flag(element, tag, where, default=False) -> bool:
    text = _text(element, tag)
    if text is None:
        return default
    if text.lower() not in ("true", "false"):
        raise ValueError(f"{where}: <{tag}> must be true or false, got {text!r}")
    return text.lower() == "true"


class OsimFrames:
    """The frames of an OpenSim model: ``resolve(socket_path, owner_path)``
    gives the :class:`OsimFrame` of a socket path (``/bodyset/femur_r``,
    ``femur_r_offset`` under ``/jointset/hip_r``, ``../../../bodyset/b``, ...)
    seen from the component at ``owner_path`` (absolute path; ignored when
    ``socket_path`` is absolute)."""

    def __init__(self, source: str, model_element: ET.Element):
        self.source = source
        self.elements = {}              # absolute path -> Ground, Body or PhysicalOffsetFrame
        ground = model_element.find("Ground")
        self.elements["/ground"] = ground if ground is not None else ET.Element("Ground")
        self._index(model_element.find("Ground"), "/ground")
        for body in _set_objects(model_element, "BodySet"):
            self._register(body, f"/bodyset/{body.get('name')}")
        for joint in _set_objects(model_element, "JointSet"):
            self._index(joint, f"/jointset/{joint.get('name')}")
        self._index(model_element, "")
        self._placement = {}            # body name -> (RigidBody | None, R, p) of its origin
        self._raw_cache = {}

    def _register(self, element, path):
        self.elements[path] = element
        self._index(element, path)

    def _index(self, component, path):
        if component is None:
            return
        for container in component:
            if container.tag in ("frames", "components"):
                for child in container:
                    if child.get("name") and child.tag == "PhysicalOffsetFrame":
                        self._register(child, f"{path}/{child.get('name')}")

    # -- raw frames: relative to OpenSim body origins ----------------------------------
    def _absolute(self, socket_path, owner_path, where):
        path = _join_path(socket_path, owner_path)
        if path in self.elements:
            return path
        if "/" not in socket_path:
            matches = [p for p in self.elements if p.rsplit("/", 1)[-1] == socket_path]
            if len(matches) == 1:
                return matches[0]
        raise ValueError(f"{self.source}: {where}: the frame {socket_path!r} (resolved to "
                         f"{path!r} from {owner_path!r}) is not a body, ground or offset frame "
                         "of the model")

    def raw(self, socket_path: str, owner_path: str, where: str = "socket"
            ) -> tuple[str | None, np.ndarray, np.ndarray]:
        """``(body name or None, R, p)``: the frame relative to the OpenSim origin
        of the body it is fixed to (``p`` = its origin in that body frame)."""
        path = self._absolute(socket_path, owner_path, where)
        return self._raw(path, ())

    def _raw(self, path, visiting):
        if path in self._raw_cache:
            return self._raw_cache[path]
        if path in visiting:
            raise ValueError(f"{self.source}: offset frames {list(visiting)} form a cycle")
        element = self.elements[path]
        if path == "/ground":
            result = (None, np.eye(3), np.zeros(3))
        elif element.tag == "PhysicalOffsetFrame":
            where = f"PhysicalOffsetFrame {path!r}"
            parent = _text(element, "socket_parent")
            if parent is None:
                raise ValueError(f"{self.source}: {where} has no <socket_parent>")
            body, R_p, p_p = self._raw(self._absolute(parent, path, where), visiting + (path,))
            R_f = body_xyz_rotation(numbers(element, "orientation", where, [0, 0, 0], 3))
            t_f = numbers(element, "translation", where, [0, 0, 0], 3)
            result = (body, R_p @ R_f, R_p @ t_f + p_p)
        else:
            result = (element.get("name"), np.eye(3), np.zeros(3))
        self._raw_cache[path] = result
        return result

    def body_names(self) -> list:
        """The names of the model's OpenSim bodies (BodySet order)."""
        return [p.split("/")[2] for p in self.elements if p.count("/") == 2
                and p.startswith("/bodyset/")]

    # -- placed frames: on symmuscle bodies -------------------------------------------
    def place(self, body_name: str, body: RigidBody | None, rotation: ArrayLike,
              origin: ArrayLike) -> None:
        """Body ``body_name``'s OpenSim origin frame is fixed in ``body``
        (``None``: ground) with axes ``rotation`` and origin ``origin``
        (relative to ``body``'s mass centre)."""
        self._placement[body_name] = (body, np.asarray(rotation, float),
                                      np.asarray(origin, float))

    def resolve(self, socket_path: str, owner_path: str = "/", where: str = "socket"
                ) -> OsimFrame:
        """The :class:`OsimFrame` of a socket path (see the class)."""
        name, R, p = self.raw(socket_path, owner_path, where)
        if name is None:
            return OsimFrame(None, R.copy(), p.copy())
        body, R_b, p_b = self._placement[name]
        return OsimFrame(body, R_b @ R, R_b @ p + p_b)


def fixed_point(name: str, location: ArrayLike) -> Particle:
    """A point fixed in ground at ``location``: a non-dynamic, massless particle."""
    point = Particle(name, 0.0, *location)
    point.set_dynamic(False)
    return point


def _set_objects(model_element, set_tag):
    found = model_element.find(set_tag)
    objects = found.find("objects") if found is not None else None
    return list(objects) if objects is not None else []


def _mass_properties(element, where):
    mass = numbers(element, "mass", where, [0.0], 1)[0]
    center = numbers(element, "mass_center", where, [0, 0, 0], 3)
    xx, yy, zz, xy, xz, yz = numbers(element, "inertia", where, [0, 0, 0, 0, 0, 0], 6)
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return mass, center, inertia


def _is_proper(mass, inertia) -> bool:
    """A body symmuscle can hold: positive mass, positive definite inertia."""
    return mass > 0 and np.min(np.linalg.eigvalsh(inertia)) > 0


class _Reader:
    def __init__(self, path, strict):
        self.source = str(path)
        self.strict = strict
        self.root = _parse_model(self.source)
        self.model = MechModel(model_name(self.root.get("name")))
        self.frames = OsimFrames(self.source, self.root)
        self.unsupported = []
        self.coordinates = {}
        self.merged = {}

    def note(self, kind, name, reason):
        self.unsupported.append(Unsupported(kind, name, reason))

    def where(self, element):
        return f"{element.tag} {element.get('name')!r}"

    # -- bodies ----------------------------------------------------------------------
    def joint_ends(self, joint):
        """(OpenSim parent body name or None, child body name or None, X_parent
        raw frame, X_child raw frame) of a joint element."""
        path, where = f"/jointset/{joint.get('name')}", self.where(joint)
        ends = []
        for socket in ("socket_parent_frame", "socket_child_frame"):
            target = _text(joint, socket)
            if target is None:
                raise ValueError(f"{self.source}: {where} has no <{socket}>")
            ends.append(self.frames.raw(target, path, f"{where} {socket}"))
        return ends

    def bodies(self):
        properties = {}
        for element in _set_objects(self.root, "BodySet"):
            name = element.get("name")
            if not name:
                raise ValueError(f"{self.source}: a <Body> has no name")
            properties[name] = _mass_properties(element, f"{self.source}: Body {name!r}")
        hosts = self.merge_improper_bodies(properties)
        # composite mass properties of each kept body (merged bodies added)
        composite = {}
        for name, (mass, center, inertia) in properties.items():
            host, R, p = hosts.get(name, (name, np.eye(3), np.zeros(3)))
            composite.setdefault(host, []).append((mass, R @ center + p, R @ inertia @ R.T))
        for name in properties:
            if name in hosts:
                continue
            parts = composite[name]
            mass = sum(m for m, _, _ in parts)
            center = sum(m * c for m, c, _ in parts) / mass if mass > 0 else parts[0][1]
            inertia = sum(J + m * (np.dot(c - center, c - center) * np.eye(3)
                                   - np.outer(c - center, c - center)) for m, c, J in parts)
            if not _is_proper(mass, inertia):
                raise ValueError(f"{self.source}: Body {name!r} has mass {mass!r} and inertia "
                                 f"{inertia.tolist()} (need a positive mass and a positive "
                                 "definite inertia; only a body welded to another one may have "
                                 "less)")
            body = self.model.add_rigid_body(RigidBody(name, mass, inertia))
            self.frames.place(name, body, np.eye(3), -center)
        for name, (host, R, p) in hosts.items():
            if host is None:
                self.frames.place(name, None, R, p)
            else:
                body, _, origin = self.frames._placement[host]
                self.frames.place(name, body, R, p + origin)

    def merge_improper_bodies(self, properties):
        """Bodies without a proper mass and inertia, welded to another body or to
        ground, are merged into it: ``{name: (host name or None, R, p)}`` with
        the body's origin frame in the host's OpenSim origin frame."""
        welds = []
        for joint in _set_objects(self.root, "JointSet"):
            if joint.tag == "WeldJoint":
                (a, R_a, p_a), (c, R_c, p_c) = self.joint_ends(joint)
                welds.append((joint.get("name"), a, R_a, p_a, c, R_c, p_c))
        hosts = {}

        def improper(name):
            return name is not None and name not in hosts and \
                not _is_proper(properties[name][0], properties[name][2])

        changed = True
        while changed:
            changed = False
            for weld in list(welds):
                name, a, R_a, p_a, c, R_c, p_c = weld
                if improper(c) or (improper(a) and c is not None):
                    # the merged side's origin in the other side's origin frame:
                    # X_host,merged = X_host,F * inverse(X_merged,M)  (F = M for a weld)
                    if improper(c):
                        merged, host, R_h, p_h, R_m, p_m = c, a, R_a, p_a, R_c, p_c
                    else:
                        merged, host, R_h, p_h, R_m, p_m = a, c, R_c, p_c, R_a, p_a
                    R = R_h @ R_m.T
                    hosts[merged] = (host, R, p_h - R @ p_m)
                    self.merged[merged] = name
                    welds.remove(weld)
                    changed = True
        # chains: express each merged body in its final host
        def final(name):
            host, R, p = hosts[name]
            if host in hosts:
                top, R_t, p_t = final(host)
                return top, R_t @ R, R_t @ p + p_t
            return host, R, p

        return {name: final(name) for name in hosts}

    # -- joints ----------------------------------------------------------------------
    def joints(self):
        merged_welds = set(self.merged.values())
        elements = [j for j in _set_objects(self.root, "JointSet")
                    if j.get("name") not in merged_welds]
        ends = {id(j): self.joint_ends(j) for j in elements}

        def host(name):
            if name is None:
                return None
            return self.frames.resolve(f"/bodyset/{name}").body

        reached, pending, ordered = {None}, list(elements), []
        while pending:
            progress = False
            for joint in list(pending):
                parent, child = (host(end[0]) for end in ends[id(joint)])
                if parent is None and child is None:
                    raise ValueError(f"{self.source}: {self.where(joint)} joins ground to "
                                     "ground")
                key_p = None if parent is None else id(parent)
                key_c = None if child is None else id(child)
                if key_p in reached and key_c in reached:
                    raise ValueError(f"{self.source}: {self.where(joint)} closes a kinematic "
                                     "loop; only trees of joints are supported")
                if key_p in reached or key_c in reached:
                    ordered.append((joint, key_c in reached))
                    reached.add(key_c if key_p in reached else key_p)
                    pending.remove(joint)
                    progress = True
            if pending and not progress:
                # a subtree not connected to ground: its first parent body is a free body
                reached.add(id(host(ends[id(pending[0])][0][0])))
        for joint, reverse in ordered:
            self.joint(joint, reverse)

    def joint(self, element, reverse):
        name, kind, where = element.get("name"), element.tag, self.where(element)
        path = f"/jointset/{name}"
        frames = [self.frames.resolve(_text(element, s), path, f"{where} {s}")
                  for s in ("socket_parent_frame", "socket_child_frame")]
        if reverse:
            frames.reverse()
        parent, child = frames
        arguments = dict(location_in_parent=parent.translation,
                         orientation_in_parent=parent.rotation,
                         location_in_child=child.translation,
                         orientation_in_child=child.rotation)
        listed = element.find("coordinates")
        coordinate_elements = [] if listed is None else \
            [c for c in listed if c.tag == "Coordinate"]
        names = [c.get("name") for c in coordinate_elements]
        if kind == "CustomJoint":
            axes = self.spatial_transform(element, f"{self.source}: {where}")
            used = list(dict.fromkeys(a.coordinate for a in axes if a.coordinate is not None))
            for extra in set(names) - set(used):
                self.note("Coordinate", extra, f"{where} lists it but no TransformAxis uses it")
            joint = CustomJoint(name, parent.body, child.body, axes, reverse=reverse,
                                **arguments)
        elif kind in OPENSIM_JOINT_AXES:
            joint = opensim_joint(kind, name, parent.body, child.body, names, reverse=reverse,
                                  **arguments)
        else:
            raise ValueError(f"{self.source}: {where}: joint type {kind} is not supported "
                             f"(supported: CustomJoint, {', '.join(OPENSIM_JOINT_AXES)})")
        self.model.add_joint(joint)
        by_name = {c.get("name"): c for c in coordinate_elements}
        for coordinate in joint.coordinates:
            self.coordinate(coordinate, by_name.get(coordinate.name), where)

    def spatial_transform(self, element, where):
        transform = element.find("SpatialTransform")
        if transform is None:
            raise ValueError(f"{where}: CustomJoint has no <SpatialTransform>")
        found = {a.get("name"): a for a in transform if a.tag == "TransformAxis"}
        axes = []
        for slot in ("rotation1", "rotation2", "rotation3",
                     "translation1", "translation2", "translation3"):
            if slot not in found:
                raise ValueError(f"{where}: <SpatialTransform> has no TransformAxis {slot!r}")
            axis = found[slot]
            label = f"{where} {slot}"
            names = (_text(axis, "coordinates") or "").split()
            if len(names) > 1:
                raise ValueError(f"{label}: functions of several coordinates ({names}) are not "
                                 "supported")
            functions = [c for c in axis if c.tag not in ("coordinates", "axis")]
            if len(functions) > 1:
                raise ValueError(f"{label}: more than one function element")
            function = read_function(functions[0], label) if functions else None
            axes.append(TransformAxis(names[0] if names else None,
                                      numbers(axis, "axis", label, None, 3), function))
        return axes

    def coordinate(self, coordinate: Coordinate, element, where):
        self.coordinates[coordinate.name] = coordinate
        if element is None:
            coordinate.set_range((-10.0, 10.0))
            return
        label = f"{self.source}: {where} Coordinate {coordinate.name!r}"
        coordinate.set_range(numbers(element, "range", label, [-10.0, 10.0], 2))
        coordinate.set_default_value(numbers(element, "default_value", label, [0.0], 1)[0])
        coordinate.set_default_speed(numbers(element, "default_speed_value", label, [0.0],
                                             1)[0])
        coordinate.set_clamped(_flag(element, "clamped", label))
        coordinate.set_locked(_flag(element, "locked", label))
        if _flag(element, "prescribed", label):
            holder = element.find("prescribed_function")
            inner = [] if holder is None else list(holder)
            if not inner:
                self.note("Coordinate", coordinate.name, "prescribed without a "
                          "prescribed_function (not prescribed here)")
            else:
                coordinate.set_prescribed_motion(read_function(inner[0], f"{label} "
                                                               "prescribed_function"))

    # -- constraints, markers, the rest -----------------------------------------------
    def constraints(self):
        for element in _set_objects(self.root, "ConstraintSet"):
            name = element.get("name")
            if element.tag == "CoordinateCouplerConstraint" and \
                    _flag(element, "isEnforced", self.where(element), True):
                self.coupler(element)
            elif element.tag == "CoordinateCouplerConstraint":
                self.note(element.tag, name, "not enforced (isEnforced false): ignored")
            else:
                self.note(element.tag, name, "constraints other than "
                          "CoordinateCouplerConstraint are not imported")

    def coupler(self, element):
        name = element.get("name")
        where = f"{self.source}: {self.where(element)}"
        independent = (_text(element, "independent_coordinate_names") or "").split()
        dependent = _text(element, "dependent_coordinate_name")
        if len(independent) != 1 or dependent is None:
            raise ValueError(f"{where}: needs one independent coordinate and a dependent one, "
                             f"got {independent} and {dependent!r} (functions of several "
                             "coordinates are not supported)")
        holder = element.find("coupled_coordinates_function")
        inner = [] if holder is None else list(holder)
        if len(inner) != 1:
            raise ValueError(f"{where}: <coupled_coordinates_function> must hold one function")
        function = read_function(inner[0], f"{where} coupled_coordinates_function")
        scale = numbers(element, "scale_factor", where, [1.0], 1)[0]
        for coordinate in (dependent, independent[0]):
            if coordinate not in self.coordinates:
                raise ValueError(f"{where}: coordinate {coordinate!r} is not a coordinate of "
                                 "the model")
        self.model.add_coordinate_coupler(CoordinateCoupler(
            name, self.coordinates[dependent], self.coordinates[independent[0]], function,
            scale))

    def markers(self):
        for element in _set_objects(self.root, "MarkerSet"):
            name, where = element.get("name"), f"{self.source}: {self.where(element)}"
            socket = _text(element, "socket_parent_frame")
            if socket is None:
                raise ValueError(f"{where} has no <socket_parent_frame>")
            frame = self.frames.resolve(socket, f"/markerset/{name}", where)
            location = numbers(element, "location", where, [0, 0, 0], 3)
            if frame.body is None:
                self.model.add_particle(fixed_point(name, frame.location(location)))
                continue
            self.model.add_frame_marker(FrameMarker(name, *frame.location(location)),
                                        frame.body)

    def others(self):
        for child in self.root:
            if child.tag.endswith("Set") and child.tag not in _READ_SETS:
                for item in _set_objects(self.root, child.tag):
                    self.note(item.tag, item.get("name"), f"{child.tag} is not imported")
        components = self.root.find("components")
        for item in (components if components is not None else []):
            if item.tag != "PhysicalOffsetFrame":
                self.note(item.tag, item.get("name"), "model components are not imported")

    def read(self) -> MechModel:
        self.model.set_gravity(numbers(self.root, "gravity", f"{self.source}: Model",
                                       [0, -9.80665, 0], 3))
        self.bodies()
        self.joints()
        self.constraints()
        self.markers()
        self.others()
        from .model_forces import add_osim_forces

        info = OsimModelInfo(self.source, self.frames, self.coordinates, self.unsupported,
                             self.merged)
        self.model.opensim = info
        entries = add_osim_forces(self.model, self.root, self.frames, self.coordinates,
                                  self.source, self.strict)
        self.unsupported.extend(Unsupported(*entry) for entry in entries)
        self.report()
        return self.model

    def report(self):
        if self.strict and self.unsupported:
            listed = "; ".join(f"{u.kind} {u.name!r}: {u.reason}" for u in self.unsupported)
            raise ValueError(f"{self.source}: not imported (strict=True): {listed}")
        for entry in self.unsupported:
            warnings.warn(f"{self.source}: {entry.kind} {entry.name!r} not imported: "
                          f"{entry.reason}", OsimImportWarning, stacklevel=3)


def read_osim_model(path: str | os.PathLike, strict: bool = False,
                    external_loads: str | os.PathLike | None = None) -> MechModel:
    """The :class:`~symmuscle.model.MechModel` of an OpenSim model file (see
    the module docstring).  ``strict``: raise ``ValueError`` for any element
    that is not imported, instead of warning.  ``external_loads``: an
    ExternalLoads XML file whose loads are added
    (:func:`~symmuscle.opensim_io.read_external_loads`).  The model has
    ``model.opensim`` (:class:`OsimModelInfo`)."""
    model = _Reader(path, strict).read()
    if external_loads is not None:
        from .external_loads import read_external_loads

        read_external_loads(external_loads, model)
    return model
