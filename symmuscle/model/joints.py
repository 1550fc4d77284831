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
=================== =============================== ===========================

Scalar coordinates are :class:`~symmuscle.model.coordinates.Coordinate`
objects with speeds ``u = qdot``.  The rotation of ``SphericalJoint`` and
``FreeJoint`` is singularity-free: a unit quaternion ``JOINT.orientation``
(4 position-level values) with the angular velocity of M relative to F,
expressed in M, as its speeds ``JOINT.angular_velocity`` (3), so
``qdot = q (x) (0, omega) / 2``.  Default coordinate names are prefixed with
the joint's name (``elbow_theta``); pass ``coordinates=`` to name them.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .coordinates import ROTATIONAL, TRANSLATIONAL, Coordinate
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
    def transform(self, values, quaternion=None):
        """``(p_FM, R_FM)`` (3x1 and 3x3 SX) from the coordinate values (a list of
        SX scalars) and, for quaternion joints, the quaternion (4x1 SX)."""
        raise NotImplementedError

    # -- quaternion state (SphericalJoint, FreeJoint) ----------------------------------
    def set_orientation(self, orientation):
        """Rotation of M relative to F: a quaternion (w, x, y, z) or rotation matrix."""
        self._orientation = _as_orientation(orientation)

    def get_orientation(self) -> np.ndarray:
        return self._orientation.copy()

    def set_angular_velocity(self, angular_velocity):
        """Angular velocity of M relative to F, in M coordinates."""
        self._angular_velocity = as_vector3(angular_velocity, f"{self.name}.angular_velocity")

    def get_angular_velocity(self) -> np.ndarray:
        return self._angular_velocity.copy()

    @staticmethod
    def quaternion_rate(quaternion, angular_velocity):
        """qdot of the joint quaternion for the angular velocity in M."""
        return quaternion_rate(quaternion, angular_velocity)

    def coordinate(self, name) -> Coordinate:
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

    def transform(self, values, quaternion=None):
        return ca.SX.zeros(3), _rotation_about(2, values[0])


class SliderJoint(Joint):
    """Prismatic joint: translation ``z`` along the z axis of the joint frame."""

    COORDINATES = (("z", TRANSLATIONAL),)

    def transform(self, values, quaternion=None):
        return ca.vertcat(0, 0, values[0]), ca.SX.eye(3)


class UniversalJoint(Joint):
    """Two rotations: ``roll`` about z, then ``pitch`` about the rotated y."""

    COORDINATES = (("roll", ROTATIONAL), ("pitch", ROTATIONAL))

    def transform(self, values, quaternion=None):
        return ca.SX.zeros(3), ca.mtimes(_rotation_about(2, values[0]),
                                         _rotation_about(1, values[1]))


class PlanarJoint(Joint):
    """Motion in the x-y plane of the joint frame: translation ``x``, ``y``
    (in F) and rotation ``theta`` about z."""

    COORDINATES = (("x", TRANSLATIONAL), ("y", TRANSLATIONAL), ("theta", ROTATIONAL))

    def transform(self, values, quaternion=None):
        return ca.vertcat(values[0], values[1], 0), _rotation_about(2, values[2])


class SphericalJoint(Joint):
    """Ball joint: any rotation, as a unit quaternion (singularity-free)."""

    HAS_QUATERNION = True

    def transform(self, values, quaternion=None):
        return ca.SX.zeros(3), rotation_matrix(quaternion)


class FreeJoint(Joint):
    """Six degrees of freedom: translation ``x, y, z`` in F and a quaternion rotation."""

    COORDINATES = (("x", TRANSLATIONAL), ("y", TRANSLATIONAL), ("z", TRANSLATIONAL))
    HAS_QUATERNION = True

    def transform(self, values, quaternion=None):
        return ca.vertcat(*values), rotation_matrix(quaternion)


class SolidJoint(Joint):
    """Weld: the child is rigidly fixed to the parent."""

    def transform(self, values, quaternion=None):
        return ca.SX.zeros(3), ca.SX.eye(3)


JOINT_TYPES = {cls.__name__: cls for cls in (HingeJoint, SliderJoint, UniversalJoint,
                                             PlanarJoint, SphericalJoint, FreeJoint, SolidJoint)}
