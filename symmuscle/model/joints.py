"""Joints between a parent frame (a rigid body, or ground) and a child body.

A joint has a frame F fixed in the parent (``location_in_parent``,
``orientation_in_parent``) and a frame M fixed in the child
(``location_in_child``, ``orientation_in_child``); its coordinates set the
transform of M relative to F, ``(p_FM, R_FM)``.  The child's pose in the world
is then ``X_world,parent * X_parent,F * X_FM(q) * inverse(X_child,M)`` (the
body frame's origin is its centre of mass, as for every
:class:`~symmuscle.model.RigidBody`).

Joint types (ArtiSynth's names; axes of the joint frame F):

=================== =============================== ===========================
joint               coordinates (default names)     X_FM
=================== =============================== ===========================
``HingeJoint``      ``theta``                       rotation about z
``SliderJoint``     ``z``                           translation along z
``UniversalJoint``  ``roll``, ``pitch``             Rz(roll) Ry(pitch)
``PlanarJoint``     ``x``, ``y``, ``theta``         translation (x, y, 0), Rz(theta)
``SphericalJoint``  quaternion ``orientation``      rotation by the quaternion
``FreeJoint``       ``x``, ``y``, ``z`` + quaternion translation in F, rotation
``SolidJoint``      none                            identity (a weld)
``CustomJoint``     named in its six transform axes OpenSim's SpatialTransform
=================== =============================== ===========================

:class:`CustomJoint` is OpenSim's: six :class:`TransformAxis` (three
rotations, three translations), each a function of at most one coordinate
about / along its own axis (see the class).  :func:`opensim_joint` builds
OpenSim's other joint types (``PinJoint``, ``SliderJoint``,
``UniversalJoint``, ``GimbalJoint``, ``BallJoint``, ``PlanarJoint``,
``FreeJoint``, ``WeldJoint``) with OpenSim's axes and coordinate order.

Scalar coordinates are :class:`~symmuscle.model.coordinates.Coordinate`
objects with speeds ``u = qdot``.  The rotation of ``SphericalJoint`` and
``FreeJoint`` is singularity-free: a unit quaternion ``JOINT.orientation``
(4 position-level values) with the angular velocity of M relative to F,
expressed in M, as its speeds ``JOINT.angular_velocity`` (3), so
``qdot = q (x) (0, omega) / 2``.  Default coordinate names are prefixed with
the joint's name (``elbow_theta``); pass ``coordinates=`` to name them.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..evaluation import Symbolic, Value
from .coordinates import ROTATIONAL, TRANSLATIONAL, Coordinate
from .path_functions import Constant, LinearFunction
from .points import as_vector3
from .rigid_body import RigidBody, _as_orientation, quaternion_rate, rotation_matrix


def _rotation_about(axis: int, angle):
    """Rotation matrix (SX) about coordinate axis 0, 1 or 2 by ``angle``."""
    c, s = ca.cos(angle), ca.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = ca.SX.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _as_rotation(orientation, name) -> np.ndarray:
    try:
        return rotation_matrix(_as_orientation(orientation))
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None


class Joint:
    """Base of all joints; see the module docstring.

    ``Joint(name, parent, child, location_in_parent=0, orientation_in_parent=I,
    location_in_child=0, orientation_in_child=I, coordinates=None)``.
    ``parent`` is a :class:`RigidBody` or ``None`` (ground); ``child`` a
    :class:`RigidBody`.  Orientations are 3x3 rotation matrices or quaternions
    (w, x, y, z).  ``coordinates`` names the scalar coordinates (strings) or
    gives :class:`Coordinate` objects.
    """

    #: (default name, kind) of the scalar coordinates, in order
    COORDINATES: tuple = ()
    #: True when the joint carries a quaternion rotation (SphericalJoint, FreeJoint)
    HAS_QUATERNION = False

    def __init__(self, name, parent, child, location_in_parent=(0, 0, 0),
                 orientation_in_parent=None, location_in_child=(0, 0, 0),
                 orientation_in_child=None, coordinates=None):
        if not isinstance(name, str) or not name:
            raise ValueError(f"joint name must be a non-empty string, got {name!r}")
        kind = type(self).__name__
        if parent is not None and not isinstance(parent, RigidBody):
            raise ValueError(f"{kind} {name!r}: parent must be a RigidBody or None (ground), "
                             f"got {type(parent).__name__}")
        if not isinstance(child, RigidBody):
            raise ValueError(f"{kind} {name!r}: child must be a RigidBody, got "
                             f"{type(child).__name__}")
        if parent is child:
            raise ValueError(f"{kind} {name!r}: parent and child must differ")
        self.name, self.parent, self.child = name, parent, child
        self.location_in_parent = as_vector3(location_in_parent, f"{name}.location_in_parent")
        self.rotation_in_parent = _as_rotation(orientation_in_parent,
                                               f"{name}.orientation_in_parent")
        self.location_in_child = as_vector3(location_in_child, f"{name}.location_in_child")
        self.rotation_in_child = _as_rotation(orientation_in_child,
                                              f"{name}.orientation_in_child")
        self.coordinates = self._make_coordinates(coordinates)
        self._orientation = np.array([1.0, 0.0, 0.0, 0.0])
        self._angular_velocity = np.zeros(3)

    def _make_coordinates(self, given):
        given = [None] * len(self.COORDINATES) if given is None else list(given)
        if len(given) != len(self.COORDINATES):
            raise ValueError(f"{type(self).__name__} {self.name!r} has "
                             f"{len(self.COORDINATES)} coordinates "
                             f"{[c for c, _ in self.COORDINATES]}, got {len(given)}")
        coordinates = []
        for item, (default, kind) in zip(given, self.COORDINATES):
            if isinstance(item, Coordinate):
                coordinate = item
            else:
                coordinate = Coordinate(f"{self.name}_{default}" if item is None else item, kind)
            if coordinate.joint is not None and coordinate.joint is not self:
                raise ValueError(f"coordinate {coordinate.name!r} already belongs to joint "
                                 f"{coordinate.joint.name!r}")
            coordinate.joint = self
            coordinates.append(coordinate)
        return coordinates

    # -- the joint law -------------------------------------------------------------
    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """``(p_FM, R_FM)`` (3x1 and 3x3 SX) from the coordinate values (a list of
        SX scalars) and, for quaternion joints, the quaternion (4x1 SX)."""
        raise NotImplementedError

    # -- quaternion state (SphericalJoint, FreeJoint) ----------------------------------
    def set_orientation(self, orientation: ArrayLike) -> None:
        """Rotation of M relative to F: a quaternion (w, x, y, z) or rotation matrix."""
        self._orientation = _as_orientation(orientation)

    def get_orientation(self) -> np.ndarray:
        """Rotation of M relative to F as a unit quaternion (w, x, y, z)."""
        return self._orientation.copy()

    def set_angular_velocity(self, angular_velocity: ArrayLike) -> None:
        """Angular velocity of M relative to F, in M coordinates."""
        self._angular_velocity = as_vector3(angular_velocity, f"{self.name}.angular_velocity")

    def get_angular_velocity(self) -> np.ndarray:
        """Angular velocity of M relative to F, in M coordinates."""
        return self._angular_velocity.copy()

    @staticmethod
    def quaternion_rate(quaternion: Symbolic, angular_velocity: Symbolic) -> Symbolic:
        """qdot of the joint quaternion for the angular velocity in M."""
        return quaternion_rate(quaternion, angular_velocity)

    def coordinate(self, name: str) -> Coordinate:
        """The joint's coordinate ``name`` (``KeyError`` if it has none of that name)."""
        for coordinate in self.coordinates:
            if coordinate.name == name:
                return coordinate
        raise KeyError(f"joint {self.name!r} has no coordinate {name!r}")

    def __repr__(self):
        parent = "ground" if self.parent is None else self.parent.name
        return f"{type(self).__name__}({self.name!r}, {parent} -> {self.child.name}, " \
               f"coordinates={[c.name for c in self.coordinates]})"


class HingeJoint(Joint):
    """Revolute joint: rotation ``theta`` about the z axis of the joint frame."""

    COORDINATES = (("theta", ROTATIONAL),)

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Rotation by ``theta`` about z."""
        return ca.SX.zeros(3), _rotation_about(2, values[0])


class SliderJoint(Joint):
    """Prismatic joint: translation ``z`` along the z axis of the joint frame."""

    COORDINATES = (("z", TRANSLATIONAL),)

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Translation by the coordinate along z."""
        return ca.vertcat(0, 0, values[0]), ca.SX.eye(3)


class UniversalJoint(Joint):
    """Two rotations: ``roll`` about z, then ``pitch`` about the rotated y."""

    COORDINATES = (("roll", ROTATIONAL), ("pitch", ROTATIONAL))

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Rotation about z, then about the new y."""
        return ca.SX.zeros(3), ca.mtimes(_rotation_about(2, values[0]),
                                         _rotation_about(1, values[1]))


class PlanarJoint(Joint):
    """Motion in the x-y plane of the joint frame: translation ``x``, ``y``
    (in F) and rotation ``theta`` about z."""

    COORDINATES = (("x", TRANSLATIONAL), ("y", TRANSLATIONAL), ("theta", ROTATIONAL))

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Translation ``(x, y)`` in the plane, rotation ``theta`` about z."""
        return ca.vertcat(values[0], values[1], 0), _rotation_about(2, values[2])


class SphericalJoint(Joint):
    """Ball joint: any rotation, as a unit quaternion (singularity-free)."""

    HAS_QUATERNION = True

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Rotation by the joint quaternion."""
        return ca.SX.zeros(3), rotation_matrix(quaternion)


class FreeJoint(Joint):
    """Six degrees of freedom: translation ``x, y, z`` in F and a quaternion rotation."""

    COORDINATES = (("x", TRANSLATIONAL), ("y", TRANSLATIONAL), ("z", TRANSLATIONAL))
    HAS_QUATERNION = True

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """Translation by the coordinates, rotation by the joint quaternion."""
        return ca.vertcat(*values), rotation_matrix(quaternion)


class SolidJoint(Joint):
    """Weld: the child is rigidly fixed to the parent."""

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """No motion: the identity."""
        return ca.SX.zeros(3), ca.SX.eye(3)


JOINT_TYPES = {cls.__name__: cls for cls in (HingeJoint, SliderJoint, UniversalJoint,
                                             PlanarJoint, SphericalJoint, FreeJoint, SolidJoint)}


# -- OpenSim's CustomJoint ------------------------------------------------------------------

#: OpenSim's motion type of a CustomJoint coordinate that no axis uses with slope +-1
COUPLED = "coupled"


def _rotation_about_axis(axis: np.ndarray, angle):
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues; exact
    coordinate-axis matrices for x, y, z)."""
    for k in range(3):
        if np.array_equal(axis, np.eye(3)[k]):
            return _rotation_about(k, angle)
    n = ca.skew(ca.DM(axis))
    return ca.SX.eye(3) + ca.sin(angle) * n + (1 - ca.cos(angle)) * ca.mtimes(n, n)


class TransformAxis:
    """One axis of a :class:`CustomJoint`: ``TransformAxis(coordinate, axis,
    function=None)``.

    ``coordinate`` is the name of the coordinate driving the axis, or ``None``
    (a fixed value); ``axis`` a 3-vector (normalized here); ``function`` a
    :mod:`~symmuscle.model.path_functions` function of the coordinate value
    giving the angle (rotation axes, radians) or the displacement (translation
    axes, metres).  Without a function: ``LinearFunction(1, 0)`` (the value
    itself) with a coordinate, ``Constant(0)`` without, as OpenSim.  An axis
    without a coordinate is evaluated at 0.
    """

    def __init__(self, coordinate, axis, function=None):
        if coordinate is not None and (not isinstance(coordinate, str) or not coordinate):
            raise ValueError(f"TransformAxis.coordinate must be a coordinate name or None, got "
                             f"{coordinate!r}")
        axis = as_vector3(axis, "TransformAxis.axis")
        norm = float(np.linalg.norm(axis))
        if not norm > 0:
            raise ValueError(f"TransformAxis.axis must be a nonzero vector, got {axis.tolist()}")
        if function is None:
            function = LinearFunction(1.0, 0.0) if coordinate is not None else Constant(0.0)
        if not callable(function) or not callable(getattr(function, "derivative", None)):
            raise ValueError(f"TransformAxis.function must be a path function (callable with a "
                             f"derivative), got {function!r}")
        self.coordinate, self.axis, self.function = coordinate, axis / norm, function

    def value(self, coordinate_value: Value | None) -> Value:
        """The axis' angle or displacement at ``coordinate_value`` (None: at 0)."""
        return self.function(0.0 if coordinate_value is None else coordinate_value)

    def drives_linearly(self) -> bool:
        """True when the axis uses its coordinate through a slope +-1 LinearFunction
        (OpenSim's test for a rotational or translational coordinate)."""
        f = self.function
        return isinstance(f, LinearFunction) and abs(f.slope) == 1.0

    def __repr__(self):
        return f"TransformAxis({self.coordinate!r}, {self.axis.tolist()}, {self.function!r})"


class CustomJoint(Joint):
    """OpenSim's CustomJoint: ``CustomJoint(name, parent, child, axes, ...)``
    with ``axes`` six :class:`TransformAxis` (rotation1, rotation2, rotation3,
    translation1, translation2, translation3) and the frame arguments of
    :class:`Joint`.

    With values ``v_k`` of the axes and unit axes ``a_k``,
    ``R_FM = Rot(v1, a1) Rot(v2, a2) Rot(v3, a3)`` (each later axis in the
    frame already rotated by the earlier ones) and
    ``p_FM = v4 a4 + v5 a5 + v6 a6`` (in F).  Any smooth functions work: the
    dynamics differentiate this transform.

    The coordinates are those named by the axes, in order of first
    appearance (one may drive several axes); ``coordinates`` may give
    :class:`Coordinate` objects (or names) in that order.  Their kind follows
    OpenSim's motion type: scanning the axes in order, each that uses the
    coordinate through a slope +-1 ``LinearFunction`` makes it rotational
    (rotation axis) or translational (translation axis), the last one
    winning.  A coordinate with no such axis is OpenSim's "Coupled"
    (:meth:`motion_type`); it gets the kind of the first axis it drives
    (rotational for the patella angles of the public models).  Speeds are
    always ``u = qdot``.

    ``reverse=True`` inverts the transform (``X_FM(q)^-1``): the joint as
    seen from the other side, for a tree whose parent is the OpenSim child
    (a tree rooted at the foot).
    """

    def __init__(self, name, parent, child, axes, location_in_parent=(0, 0, 0),
                 orientation_in_parent=None, location_in_child=(0, 0, 0),
                 orientation_in_child=None, coordinates=None, reverse=False):
        self.reverse = bool(reverse)
        axes = list(axes)
        if len(axes) != 6 or not all(isinstance(a, TransformAxis) for a in axes):
            raise ValueError(f"CustomJoint {name!r}: axes must be six TransformAxis (rotation1..3, "
                             f"translation1..3), got {axes!r}")
        self.axes = axes
        names = list(dict.fromkeys(a.coordinate for a in axes if a.coordinate is not None))
        self._motion_types = {n: self._scan_motion_type(n) for n in names}
        self.COORDINATES = tuple((n, self._kind(n)) for n in names)
        if coordinates is None:
            coordinates = names
        else:
            coordinates = list(coordinates)
            given = [c.name if isinstance(c, Coordinate) else c for c in coordinates]
            if given != names:
                raise ValueError(f"CustomJoint {name!r}: coordinates must be named {names} (the "
                                 f"order of first appearance in the axes), got {given}")
        super().__init__(name, parent, child, location_in_parent, orientation_in_parent,
                         location_in_child, orientation_in_child, coordinates)

    def _scan_motion_type(self, coordinate):
        motion = COUPLED
        for k, axis in enumerate(self.axes):
            if axis.coordinate == coordinate and axis.drives_linearly():
                motion = ROTATIONAL if k < 3 else TRANSLATIONAL
        return motion

    def _kind(self, coordinate):
        motion = self._motion_types[coordinate]
        if motion != COUPLED:
            return motion
        first = next(k for k, a in enumerate(self.axes) if a.coordinate == coordinate)
        return ROTATIONAL if first < 3 else TRANSLATIONAL

    def motion_type(self, coordinate_name: str) -> str:
        """OpenSim's motion type: ``"rotational"``, ``"translational"`` or ``"coupled"``."""
        if coordinate_name not in self._motion_types:
            raise KeyError(f"joint {self.name!r} has no coordinate {coordinate_name!r}")
        return self._motion_types[coordinate_name]

    def transform(self, values: Sequence[Symbolic], quaternion: Symbolic | None = None
                  ) -> tuple[Symbolic, Symbolic]:
        """The motion of the six transform axes: the three rotations composed, the
        three translations summed (inverted with ``reverse``)."""
        index = {c.name: k for k, c in enumerate(self.coordinates)}
        v = [axis.value(None if axis.coordinate is None else values[index[axis.coordinate]])
             for axis in self.axes]
        R = ca.SX.eye(3)
        for k in range(3):
            R = ca.mtimes(R, _rotation_about_axis(self.axes[k].axis, v[k]))
        p = ca.SX.zeros(3)
        for k in range(3, 6):
            p = p + v[k] * ca.DM(self.axes[k].axis)
        if self.reverse:
            return -ca.mtimes(R.T, p), R.T
        return p, R


#: OpenSim joint type -> (coordinate axes in order: ("r" | "t", axis index)), built as
#: CustomJoints; WeldJoint is a SolidJoint
OPENSIM_JOINT_AXES = {
    "PinJoint": (("r", 2),),
    "SliderJoint": (("t", 0),),
    "UniversalJoint": (("r", 0), ("r", 1)),
    "GimbalJoint": (("r", 0), ("r", 1), ("r", 2)),
    "BallJoint": (("r", 0), ("r", 1), ("r", 2)),
    "PlanarJoint": (("r", 2), ("t", 0), ("t", 1)),
    "FreeJoint": (("r", 0), ("r", 1), ("r", 2), ("t", 0), ("t", 1), ("t", 2)),
    "WeldJoint": (),
}


def opensim_joint(kind: str, name: str, parent: RigidBody | None, child: RigidBody,
                  coordinates: Sequence[str | Coordinate] = (), reverse: bool = False,
                  **frames: ArrayLike | None) -> Joint:
    """OpenSim's joint ``kind`` (a key of :data:`OPENSIM_JOINT_AXES`) with the
    given coordinate names (or :class:`Coordinate` objects) in OpenSim's
    order; ``frames`` are the frame arguments of :class:`Joint`.

    Rotations are body-fixed Euler angles about the listed axes of F,
    translations along axes of F (OpenSim's SliderJoint moves along x, its
    UniversalJoint is Rx Ry).  OpenSim's BallJoint and FreeJoint use the
    angular velocity as speeds; here all speeds are the angle rates
    ``u = qdot`` (the same motion, other speed coordinates; Euler angles are
    singular at a middle angle of +-90 degrees, where OpenSim's are not).
    ``reverse``: see :class:`CustomJoint`.
    """
    if kind not in OPENSIM_JOINT_AXES:
        raise ValueError(f"joint {name!r}: OpenSim joint type must be one of "
                         f"{sorted(OPENSIM_JOINT_AXES)}, got {kind!r}")
    layout = OPENSIM_JOINT_AXES[kind]
    coordinates = list(coordinates)
    if len(coordinates) != len(layout):
        raise ValueError(f"{kind} {name!r} has {len(layout)} coordinates, got "
                         f"{len(coordinates)}")
    if not layout:
        return SolidJoint(name, parent, child, **frames)
    names = [c.name if isinstance(c, Coordinate) else c for c in coordinates]
    driven = list(zip(layout, names))
    # rotation slots: the joint's rotations in its order, then fixed (zero) ones
    rotations = [TransformAxis(c, np.eye(3)[k]) for (motion, k), c in driven if motion == "r"]
    rotations += [TransformAxis(None, np.eye(3)[k]) for k in range(len(rotations), 3)]
    moved = {k: c for (motion, k), c in driven if motion == "t"}
    translations = [TransformAxis(moved.get(k), np.eye(3)[k]) for k in range(3)]
    ordered = rotations + translations
    return CustomJoint(name, parent, child, ordered, coordinates=coordinates, reverse=reverse,
                       **frames)
