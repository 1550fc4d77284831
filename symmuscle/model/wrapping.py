"""Wrap surfaces for muscle paths: :class:`RigidCylinder` and :class:`RigidSphere`.

A straight path segment that would pass through a surface is replaced by the
shortest path over it: straight to a tangent point, along the surface, straight
from a second tangent point.  On a cylinder that is a helix (unrolled, the whole
wrapped segment is a straight line); on a sphere a great-circle arc in the plane
through the centre and both end points.  Both reduce to one planar problem, a
path around a circle of radius R (:func:`circle_wrap_lengths`), solved in closed
form:

* end point i at distance d_i > R from the centre: tangent length
  t_i = sqrt(d_i^2 - R^2), tangent angle alpha_i = atan2(t_i, R);
* delta = angle between the two end points seen from the centre, in [0, pi];
* the path passing the short way round wraps through theta = delta - alpha_1 - alpha_2
  (it wraps iff theta > 0, i.e. iff the straight segment crosses the circle) and has
  length t_1 + t_2 + R theta, else the chord; the path forced the long way round has
  t_1 + t_2 + R (2 pi - delta - alpha_1 - alpha_2).

At theta = 0 the straight segment is tangent, both formulas give the same length
and the same slope (the difference grows like theta^3), so the length is C1
across the wrap / no-wrap transition; the choice is a ``casadi.if_else``.

**Quadrants** (OpenSim's ``quadrant``: ``"x"``, ``"-y"``, ...; ``"all"`` =
unconstrained) restrict the side the path may pass: the half-space where
sign(v_a) = s of the surface frame.  The path passes the short way round if the
bisector of the end-point directions, u_1 + u_2, lies in the active half-space
(sign((u_1 + u_2)_a) = s, the same direction test OpenSim uses for spheres,
q = -(p_1 + p_2)), otherwise it is forced the long way round, over the active
side, whether or not the straight segment touches the surface.  With both end
points on the active side this is exactly OpenSim's rule (wrap iff the segment
crosses); with both on the inactive side the path always wraps over the active
side, as OpenSim's cylinder does.  The length jumps only where the bisector
crosses the plane v_a = 0 (the path flips to the other side of the surface).

Differences from OpenSim 4.6, by choice (consistent, differentiable geometry):

* Cylinder: OpenSim puts the tangent points at the end points' heights and then
  slides them axially with a plane heuristic; here the tangent points are those
  of the true helix geodesic (equal slope on both straight parts), so the length
  is the exact shortest path and the moment arm is exactly -dL/dq.  With end
  points on opposite sides of the quadrant plane OpenSim decides "wrap the long
  way" from the sign of the line's closest point to the axis; here the bisector
  decides (both agree except near the flip).
* Sphere: OpenSim wraps only if the straight segment crosses the sphere, even
  when the quadrant excludes the side the segment passes on, and its far-side
  (long way round) arcs are negative; here the long-way wrap is forced as for the
  cylinder, with its true (positive) length.
* Finite cylinder length: as OpenSim, no wrap if both tangent points lie beyond
  the ends (|z| > length/2); this is a jump in length inherent to a finite
  surface.  An end point inside the surface (closer to the axis / centre than R)
  gives no wrap, as OpenSim's INSIDE status.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .points import as_vector3


def body_xyz_rotation(angles) -> np.ndarray:
    """Body-fixed XYZ rotation R = Rx(a) Ry(b) Rz(c) (OpenSim's ``xyz_body_rotation``)."""
    a, b, c = as_vector3(angles, "xyz_body_rotation")
    ca_, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), \
        math.cos(c), math.sin(c)
    rx = np.array([[1, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rx @ ry @ rz


def parse_quadrant(quadrant):
    """``"all"`` / ``None`` -> ``None``; ``"x"``, ``"+x"``, ``"-X"``, ... -> (axis, sign)."""
    if quadrant is None:
        return None
    text = str(quadrant).strip().lower()
    if text == "all":
        return None
    sign = -1.0 if text.startswith("-") else 1.0
    axis = text.lstrip("+-")
    if axis not in ("x", "y", "z") or len(text) - len(axis) > 1:
        raise ValueError(f"quadrant must be 'all' or one of x, +x, -x, y, +y, -y, z, +z, -z, "
                         f"got {quadrant!r}")
    return "xyz".index(axis), sign


def _positive(value, name) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be in (0, inf), got {value!r}")
    return value


def circle_wrap_lengths(d1, d2, delta, chord, radius):
    """Planar path lengths between two points outside a circle (centre at the origin).

    ``d1``, ``d2``: distances of the end points from the centre (> radius);
    ``delta``: angle between them seen from the centre, in [0, pi]; ``chord``:
    their distance.  Returns ``(short, long, crosses)``: the shortest length
    passing the short way round (the chord unless the chord crosses the circle),
    the length forced the long way round, and whether the chord crosses.
    """
    t1 = ca.sqrt(d1 * d1 - radius * radius)
    t2 = ca.sqrt(d2 * d2 - radius * radius)
    tangent_angles = ca.atan2(t1, radius) + ca.atan2(t2, radius)
    theta = delta - tangent_angles
    crosses = theta > 0
    short = ca.if_else(crosses, t1 + t2 + radius * theta, chord)
    long = t1 + t2 + radius * (2 * math.pi - delta - tangent_angles)
    return short, long, crosses


class SegmentWrap:
    """The result of wrapping one straight segment over one surface (CasADi expressions).

    ``straight``: the segment's length; ``wrapped``: its length over the surface;
    ``mandatory``: the straight segment crosses the surface (OpenSim's
    MANDATORY); ``forced``: the quadrant forces the path the long way round
    (OpenSim's WRAPPED).  The path uses ``wrapped`` where either holds.
    """

    def __init__(self, straight, wrapped, mandatory, forced):
        self.straight = straight
        self.wrapped = wrapped
        self.mandatory = mandatory
        self.forced = forced


class WrapSurface:
    """Common part of the wrap surfaces: name, radius, frame, pose and quadrant.

    ``frame`` is the :class:`~symmuscle.model.RigidBody` the surface moves with
    (``None`` = ground).  The surface frame W sits at ``translation`` in that
    frame, rotated by the body-fixed XYZ angles ``xyz_body_rotation`` (radians),
    or by a 3x3 ``rotation`` matrix instead.
    """

    def __init__(self, name, radius, frame=None, translation=(0.0, 0.0, 0.0),
                 xyz_body_rotation=(0.0, 0.0, 0.0), quadrant="all", rotation=None):
        self.name = name
        self.radius = _positive(radius, f"{type(self).__name__}.radius")
        self.frame = frame
        self.translation = as_vector3(translation, f"{type(self).__name__}.translation")
        if rotation is not None:
            rotation = np.asarray(rotation, dtype=float)
            if rotation.shape != (3, 3) or not np.allclose(rotation.T @ rotation, np.eye(3),
                                                           atol=1e-9) \
                    or np.linalg.det(rotation) < 0:
                raise ValueError(f"{type(self).__name__}.rotation must be a 3x3 rotation "
                                 f"matrix, got {rotation.tolist()}")
            self.rotation = rotation
        else:
            self.rotation = body_xyz_rotation(xyz_body_rotation)
        self.quadrant = parse_quadrant(quadrant)

    def to_local(self, kinematics, points):
        """World points (3x1 SX each) expressed in the surface frame W."""
        p, R = kinematics.frame_pose(self.frame)
        origin = p + R @ ca.DM(self.translation)
        R_w = R @ ca.DM(self.rotation)
        return [R_w.T @ (x - origin) for x in points]

    def _pass_long_way(self, u_sum):
        """True where the quadrant forces the path the long way round."""
        if self.quadrant is None:
            return ca.SX(0)
        axis, sign = self.quadrant
        return sign * u_sum[axis] < 0

    def wrap_segment(self, kinematics, x1, x2) -> SegmentWrap:
        """Wrap the segment between world points ``x1`` and ``x2`` (3x1 SX)."""
        return self.wrap_local(*self.to_local(kinematics, [x1, x2]))

    def wrap_local(self, p1, p2) -> SegmentWrap:
        raise NotImplementedError


def _unit(v, length):
    return v / ca.if_else(length > 0, length, 1)


class RigidCylinder(WrapSurface):
    """An infinitely thin-walled cylinder of ``radius`` and ``length`` along the z axis
    of its frame, centred at its origin (OpenSim's WrapCylinder, ArtiSynth's
    RigidCylinder as a wrappable).

    ``RigidCylinder(name, radius, length, frame=None, translation=..., xyz_body_rotation=...,
    quadrant="all")``.  A quadrant must be about x or y (z is the axis).
    """

    def __init__(self, name, radius, length, frame=None, translation=(0.0, 0.0, 0.0),
                 xyz_body_rotation=(0.0, 0.0, 0.0), quadrant="all", rotation=None):
        super().__init__(name, radius, frame, translation, xyz_body_rotation, quadrant,
                         rotation)
        self.length = _positive(length, "RigidCylinder.length")
        if self.quadrant is not None and self.quadrant[0] == 2:
            raise ValueError(f"RigidCylinder.quadrant must be about x or y (z is the cylinder "
                             f"axis), got {quadrant!r}")

    def wrap_local(self, p1, p2) -> SegmentWrap:
        R = self.radius
        a, b = p1[:2], p2[:2]
        d1, d2 = ca.norm_2(a), ca.norm_2(b)
        dz = p2[2] - p1[2]
        chord = ca.norm_2(b - a)
        straight = ca.sqrt(chord * chord + dz * dz)
        inside = ca.logic_or(d1 < R, d2 < R)
        # keep every branch finite where it is not selected
        d1s, d2s = ca.if_else(inside, 2 * R, d1), ca.if_else(inside, 2 * R, d2)
        cross = a[0] * b[1] - a[1] * b[0]
        delta = ca.atan2(ca.fabs(cross), ca.dot(a, b))
        short, long, crosses = circle_wrap_lengths(d1s, d2s, delta, chord, R)
        long_way = self._pass_long_way(_unit(a, d1s) + _unit(b, d2s))
        planar = ca.if_else(long_way, long, short)
        wrapped = ca.sqrt(planar * planar + dz * dz)
        # tangent-point heights of the helix (straight line when unrolled)
        t1 = ca.sqrt(d1s * d1s - R * R)
        t2 = ca.sqrt(d2s * d2s - R * R)
        z1 = p1[2] + dz * t1 / planar
        z2 = p2[2] - dz * t2 / planar
        half = self.length / 2
        beyond_ends = ca.logic_and(ca.fabs(z1) > half, ca.fabs(z2) > half)
        valid = ca.logic_not(ca.logic_or(inside, beyond_ends))
        forced = ca.logic_and(valid, long_way)
        mandatory = ca.logic_and(valid, ca.logic_and(ca.logic_not(long_way), crosses))
        return SegmentWrap(straight, wrapped, mandatory, forced)

    def __repr__(self):
        return f"RigidCylinder({self.name!r}, radius={self.radius!r}, length={self.length!r})"


class RigidSphere(WrapSurface):
    """A sphere of ``radius`` centred at its frame's origin (OpenSim's WrapSphere,
    ArtiSynth's RigidSphere as a wrappable).

    ``RigidSphere(name, radius, frame=None, translation=..., xyz_body_rotation=...,
    quadrant="all")``.
    """

    def wrap_local(self, p1, p2) -> SegmentWrap:
        R = self.radius
        d1, d2 = ca.norm_2(p1), ca.norm_2(p2)
        straight = ca.norm_2(p2 - p1)
        inside = ca.logic_or(d1 < R, d2 < R)
        d1s, d2s = ca.if_else(inside, 2 * R, d1), ca.if_else(inside, 2 * R, d2)
        delta = ca.atan2(ca.norm_2(ca.cross(p1, p2)), ca.dot(p1, p2))
        short, long, crosses = circle_wrap_lengths(d1s, d2s, delta, straight, R)
        long_way = self._pass_long_way(_unit(p1, d1s) + _unit(p2, d2s))
        wrapped = ca.if_else(long_way, long, short)
        valid = ca.logic_not(inside)
        forced = ca.logic_and(valid, long_way)
        mandatory = ca.logic_and(valid, ca.logic_and(ca.logic_not(long_way), crosses))
        return SegmentWrap(straight, wrapped, mandatory, forced)

    def __repr__(self):
        return f"RigidSphere({self.name!r}, radius={self.radius!r})"
