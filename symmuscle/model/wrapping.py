"""Wrap surfaces for muscle paths: :class:`RigidCylinder` and :class:`RigidSphere`.

A straight path segment that would pass through a surface is replaced by the
shortest path over it: straight to a tangent point, along the surface, straight
from a second tangent point.  On a cylinder that is a helix (unrolled, the whole
wrapped segment is a straight line); on a sphere a great-circle arc in the plane
through the centre and both end points.  Both reduce to one planar problem, a
path around a circle of radius R (:class:`CircleWrap`), solved in closed form:

* end point i at distance d_i > R from the centre: tangent length
  t_i = sqrt(d_i^2 - R^2), tangent angle alpha_i = atan2(t_i, R);
* delta = angle between the two end points seen from the centre, in [0, pi];
* the path passing the short way round wraps through theta = delta - alpha_1 - alpha_2
  (it wraps iff theta > 0, i.e. iff the straight segment crosses the circle) and has
  length t_1 + t_2 + R theta, else the chord; the path forced the long way round has
  t_1 + t_2 + R (2 pi - delta - alpha_1 - alpha_2);
* cylinder: with S that planar length and dz the rise between the end points, the
  length is sqrt(S^2 + dz^2) (the helix unrolled); the tangent points sit at the
  heights z_1 + dz t_1/S and z_2 - dz t_2/S.

At theta = 0 the straight segment is tangent, both formulas give the same length
and the same slope (the difference grows like theta^3), so the length is C1
across the wrap / no-wrap transition; the choice is a ``casadi.if_else``.

**Quadrants** (OpenSim's ``quadrant``: ``"x"``, ``"-y"``, ...; ``"all"`` =
unconstrained) restrict the side the path may pass: the active half-space
sign(v_a) = s of the surface frame (sign(0) = +1, as OpenSim).

* Cylinder: the path takes the short way round if the short-way path passes the
  axis on the active side, judged at its *passing point* (the arc midpoint if it
  wraps, else the point of the straight segment nearest to the axis); otherwise
  it is forced the long way round, over the active side, whether or not the
  straight segment touches the cylinder (OpenSim's WRAPPED status).  At the
  wrap / no-wrap transition the passing point is the tangent point in both
  cases, so the choice does not switch there and the length stays C1; it jumps
  only where the passing point crosses the plane v_a = 0 (the path flips to the
  other side).  With both end points on the active side this is OpenSim's rule
  (wrap iff the segment crosses); with both on the inactive side the path always
  wraps over the active side, as in OpenSim; with one on each side OpenSim
  decides by the sign of the line's closest point to the axis (no crossing) or
  by sign tests of its tangent points (crossing), which agree with the passing
  point except near the flip.
* Sphere (as OpenSim): a wrap happens only if the straight segment crosses the
  sphere (a path outside a ball can always be moved round it, so no side is
  forced); if an end point is on the inactive side the path goes the long way
  round iff the sum of the two long-way tangent directions (r_1 - p_1) +
  (r_2 - p_2) points into the active half-space.

Differences from OpenSim 4.6, by choice (consistent, differentiable geometry):

* Cylinder: OpenSim puts the tangent points at the end points' heights and then
  slides them axially with a plane heuristic; here the tangent points are those
  of the true helix geodesic (equal slope on both straight parts), so the length
  is the exact shortest path (never longer than OpenSim's; 0.3 mm shorter at
  most in the reference cases, more for OpenSim's long-way wraps, which can even
  exceed a full turn) and the moment arm is exactly -dL/dq.
* Sphere: OpenSim's far-side (long way round) arc is negative; here it has its
  true, positive length.  OpenSim's reuse of the previous tangent points when the
  end points are nearly collinear with the centre (a state-dependent rule) is not
  reproduced.
* Finite cylinder length: as OpenSim, no wrap if both tangent points lie beyond
  the ends (|z| > length/2); this is a jump in length inherent to a finite
  surface.  An end point on or inside the surface (at most R from the axis / centre)
  gives no wrap, as OpenSim's INSIDE status.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..evaluation import Symbolic
from .points import as_rotation, as_vector3, positive_number

if TYPE_CHECKING:
    from .path_points import Kinematics


def body_xyz_rotation(angles: ArrayLike) -> np.ndarray:
    """Body-fixed XYZ rotation R = Rx(a) Ry(b) Rz(c) (OpenSim's ``xyz_body_rotation``)."""
    a, b, c = as_vector3(angles, "xyz_body_rotation")
    ca_, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), \
        math.cos(c), math.sin(c)
    rx = np.array([[1, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rx @ ry @ rz


def parse_quadrant(quadrant: str | None) -> tuple[int, float] | None:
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


class CircleWrap:
    """Planar paths between two points outside a circle of ``radius`` at the origin.

    ``d1``, ``d2``: distances of the end points from the centre (> radius);
    ``delta``: angle between them seen from the centre, in [0, pi]; ``chord``:
    their distance.  Attributes (CasADi expressions): ``t1``, ``t2`` tangent
    lengths, ``alpha1``, ``alpha2`` tangent angles, ``crosses`` (the chord
    crosses the circle), ``short`` (the shortest length passing the short way
    round: the chord unless it crosses) and ``long`` (forced the long way round).
    """

    def __init__(self, d1, d2, delta, chord, radius):
        self.t1 = ca.sqrt(d1 * d1 - radius * radius)
        self.t2 = ca.sqrt(d2 * d2 - radius * radius)
        self.alpha1 = ca.atan2(self.t1, radius)
        self.alpha2 = ca.atan2(self.t2, radius)
        tangents = self.t1 + self.t2
        theta = delta - self.alpha1 - self.alpha2
        self.crosses = theta > 0
        self.short = ca.if_else(self.crosses, tangents + radius * theta, chord)
        self.long = tangents + radius * (2 * math.pi - delta - self.alpha1 - self.alpha2)


class SegmentWrap:
    """The result of wrapping one straight segment over one surface (CasADi expressions).

    ``straight``: the segment's length; ``wrapped``: its length over the surface;
    ``mandatory``: the straight segment crosses the surface (OpenSim's
    MANDATORY); ``forced``: the quadrant forces the path the long way round
    (OpenSim's WRAPPED).  The path uses ``wrapped`` where either holds.
    ``r1``, ``r2``: the tangent points (3x1, in the frame the end points were
    given in) and ``arc`` the length over the surface between them, meaningful
    where the segment wraps.
    """

    def __init__(self, straight, wrapped, mandatory, forced, r1, r2, arc):
        self.straight = straight
        self.wrapped = wrapped
        self.mandatory = mandatory
        self.forced = forced
        self.r1, self.r2, self.arc = r1, r2, arc

    @property
    def wraps(self) -> Symbolic:
        """Condition: the path goes over the surface (mandatory or forced)."""
        return ca.logic_or(self.mandatory, self.forced)


class WrapSurface:
    """Common part of the wrap surfaces: name, radius, frame, pose and quadrant.

    ``frame`` is the :class:`~symmuscle.model.RigidBody` the surface moves with
    (``None`` = ground).  The surface frame W sits at ``translation`` in that
    frame, rotated by the body-fixed XYZ angles ``xyz_body_rotation`` (radians),
    or by a 3x3 ``rotation`` matrix instead.  ``active = False`` makes every path
    ignore the surface (OpenSim's ``active`` property).
    """

    def __init__(self, name, radius, frame=None, translation=(0.0, 0.0, 0.0),
                 xyz_body_rotation=(0.0, 0.0, 0.0), quadrant="all", rotation=None):
        self.name = name
        self.radius = positive_number(radius, f"{type(self).__name__}.radius")
        self.frame = frame
        self.translation = as_vector3(translation, f"{type(self).__name__}.translation")
        if rotation is not None:
            self.rotation = as_rotation(rotation, f"{type(self).__name__}.rotation")
        else:
            self.rotation = body_xyz_rotation(xyz_body_rotation)
        self.quadrant = parse_quadrant(quadrant)
        #: an inactive surface is ignored by every path (OpenSim's ``active``)
        self.active = True

    def pose(self, kinematics: Kinematics) -> tuple[Symbolic, Symbolic]:
        """(origin, rotation) of the surface frame W in the world."""
        p, R = kinematics.frame_pose(self.frame)
        return p + R @ ca.DM(self.translation), R @ ca.DM(self.rotation)

    def plane_long_way(self, p1: Symbolic, p2: Symbolic, long_r1: Symbolic,
                       long_r2: Symbolic) -> Symbolic:
        """OpenSim's side choice for a wrap in the plane through the centre (sphere,
        ellipsoid): when an end point is on the inactive side, the long way round iff
        its two tangent directions, summed, point into the active half-space."""
        if self.quadrant is None:
            return _false_like(p1)
        an_end_inactive = ca.logic_or(self._on_inactive_side(p1), self._on_inactive_side(p2))
        directions = (long_r1 - p1) + (long_r2 - p2)
        return ca.logic_and(an_end_inactive, ca.logic_not(self._on_inactive_side(directions)))

    def _on_inactive_side(self, v):
        """sgn(v_a) != s (OpenSim's sign test: 0 counts as +)."""
        axis, sign = self.quadrant
        return ca.if_else(v[axis] >= 0, 1, -1) != sign

    def wrap_segment(self, kinematics: Kinematics, x1: Symbolic, x2: Symbolic) -> SegmentWrap:
        """Wrap the segment between world points ``x1`` and ``x2`` (3x1 SX); the
        tangent points of the result are world points."""
        origin, R_w = self.pose(kinematics)
        result = self.local_wrap(R_w.T @ (x1 - origin), R_w.T @ (x2 - origin))
        result.r1, result.r2 = origin + R_w @ result.r1, origin + R_w @ result.r2
        return result

    def wrap_local(self, p1: Symbolic, p2: Symbolic) -> SegmentWrap:
        """The wrap of the segment ``p1 -> p2`` given in the surface frame."""
        raise NotImplementedError

    def geometry_key(self) -> tuple:
        """What :meth:`wrap_local` depends on besides the end points."""
        return (self.radius, self.quadrant)

    def local_wrap(self, p1: Symbolic, p2: Symbolic) -> SegmentWrap:
        """:meth:`wrap_local` through a CasADi function of the end points built
        once per geometry: with SX points its expression is copied in (the
        same expression, built without Python's per-operation cost, which
        dominated building paths over many segments); with MX points it is a
        call."""
        key = self.geometry_key()
        if getattr(self, "_local_key", None) != key:
            a, b = ca.SX.sym("p1", 3), ca.SX.sym("p2", 3)
            wrap = self.wrap_local(a, b)
            label = "".join(ch if ch.isalnum() else "_" for ch in self.name)
            self._local_function = ca.Function(
                f"wrap_{label}", [a, b], [wrap.straight, wrap.wrapped, wrap.mandatory,
                                          wrap.forced, wrap.r1, wrap.r2, wrap.arc])
            self._local_key = key
        if isinstance(p1, ca.SX) or isinstance(p2, ca.SX):
            values = self._local_function.call([ca.SX(p1), ca.SX(p2)])
        else:
            values = self._local_function(p1, p2)
        return SegmentWrap(*values)


def safe_norm(v: "ca.SX | ca.MX") -> "ca.SX | ca.MX":
    """|v| with a finite derivative everywhere (0 at v = 0, where |v| has none), so
    that no branch of an ``if_else`` holds NaN (CasADi's masks multiply by 0)."""
    v2 = ca.dot(v, v)
    positive = v2 > 0
    return ca.if_else(positive, ca.sqrt(ca.if_else(positive, v2, 1)), 0)


def _perpendicular(e):
    """A unit vector perpendicular to the unit vector ``e`` (smooth where used)."""
    other = ca.if_else(ca.fabs(e[0]) < 0.9, ca.DM([1, 0, 0]), ca.DM([0, 1, 0]))
    w = ca.cross(e, other)
    return w / safe_norm(w)


def _false_like(x):
    """A constant false of the symbolic type of ``x`` (SX, MX or DM)."""
    return type(x)(0) if isinstance(x, (ca.SX, ca.MX, ca.DM)) else ca.DM(0)


def _rotate(v, angle):
    """A planar vector rotated by ``angle`` (counter-clockwise)."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1])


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
        self.length = positive_number(length, "RigidCylinder.length")
        if self.quadrant is not None and self.quadrant[0] == 2:
            raise ValueError(f"RigidCylinder.quadrant must be about x or y (z is the cylinder "
                             f"axis), got {quadrant!r}")

    def geometry_key(self) -> tuple:
        return (self.radius, self.length, self.quadrant)

    def wrap_local(self, p1: Symbolic, p2: Symbolic) -> SegmentWrap:
        """The helical wrap over the cylinder (surface frame, axis z)."""
        R = self.radius
        dz = p2[2] - p1[2]
        straight = safe_norm(p2 - p1)
        inside = ca.logic_or(safe_norm(p1[:2]) <= R, safe_norm(p2[:2]) <= R)
        # inside, every branch is evaluated on stand-in points, so none holds NaN
        a = ca.if_else(inside, ca.DM([2 * R, 0]), p1[:2])
        b = ca.if_else(inside, ca.DM([0, 2 * R]), p2[:2])
        d1s, d2s = safe_norm(a), safe_norm(b)
        chord = safe_norm(b - a)
        cross = a[0] * b[1] - a[1] * b[0]
        delta = ca.atan2(ca.fabs(cross), ca.dot(a, b))
        circle = CircleWrap(d1s, d2s, delta, chord, R)
        u1, u2 = a / d1s, b / d2s
        short_turn = ca.if_else(cross >= 0, 1, -1)   # direction of the short way round
        long_way = self._long_way(a, b, circle, R * _rotate(u1, short_turn * circle.alpha1)
                                  + R * _rotate(u2, -short_turn * circle.alpha2))
        planar = ca.if_else(long_way, circle.long, circle.short)
        wrapped = ca.sqrt(planar * planar + dz * dz)
        # tangent points of the helix (a straight line when unrolled)
        turn = ca.if_else(long_way, -short_turn, short_turn)
        rise = dz / ca.if_else(planar > 0, planar, 1)
        z1 = p1[2] + rise * circle.t1
        z2 = p2[2] - rise * circle.t2
        r1 = ca.vertcat(R * _rotate(u1, turn * circle.alpha1), z1)
        r2 = ca.vertcat(R * _rotate(u2, -turn * circle.alpha2), z2)
        angle = ca.if_else(long_way, 2 * math.pi - delta, delta) - circle.alpha1 - circle.alpha2
        arc = ca.sqrt((R * angle) ** 2 + (z2 - z1) ** 2)
        half = self.length / 2
        beyond_ends = ca.logic_and(ca.fabs(z1) > half, ca.fabs(z2) > half)
        valid = ca.logic_not(ca.logic_or(inside, beyond_ends))
        forced = ca.logic_and(valid, long_way)
        mandatory = ca.logic_and(valid, ca.logic_and(ca.logic_not(long_way), circle.crosses))
        return SegmentWrap(straight, wrapped, mandatory, forced, r1, r2, arc)

    def _long_way(self, a, b, circle, short_tangents):
        """Whether the quadrant forces the long way round: the short-way path would
        pass the axis on the inactive side, judged at its passing point: the arc
        midpoint (along ``short_tangents``, the sum of its two tangent points) if it
        wraps, else the segment's point nearest to the axis."""
        if self.quadrant is None:
            return _false_like(a)
        ab = b - a
        ab2 = ca.dot(ab, ab)
        t = -ca.dot(a, ab) / ca.if_else(ab2 > 0, ab2, 1)
        nearest = ca.if_else(t <= 0, a, ca.if_else(t >= 1, b, a + t * ab))
        passing = ca.if_else(circle.crosses, short_tangents, nearest)
        return self._on_inactive_side(passing)

    def __repr__(self):
        return f"RigidCylinder({self.name!r}, radius={self.radius!r}, length={self.length!r})"


class GreatCircleWrap:
    """The planar wrap over a sphere of radius R at the origin: the plane through the
    centre and both end points (basis ``e1`` = direction of p1, ``e2``), the chosen
    way round (``long_way``), the tangent-point angles ``psi1``, ``psi2`` in that
    plane (from ``e1`` towards ``e2``), and the status flags.  End points on or
    inside the sphere are replaced by stand-ins so that no branch holds NaN."""

    def __init__(self, surface, p1, p2, R):
        self.straight = safe_norm(p2 - p1)
        self.inside = ca.logic_or(safe_norm(p1) <= R, safe_norm(p2) <= R)
        p1 = ca.if_else(self.inside, ca.DM([2 * R, 0, 0]), p1)
        p2 = ca.if_else(self.inside, ca.DM([0, 2 * R, 0]), p2)
        self.p1, self.p2 = p1, p2
        d1, d2 = safe_norm(p1), safe_norm(p2)
        normal = ca.cross(p1, p2)
        # any plane through the line if the end points are collinear with the centre
        # (all give the same length)
        normal_length = safe_norm(normal)
        collinear = normal_length <= 1e-12 * d1 * d2
        delta = ca.atan2(normal_length, ca.dot(p1, p2))
        self.e1 = p1 / d1
        self.e2 = ca.if_else(collinear, _perpendicular(self.e1),
                             ca.cross(normal / ca.if_else(collinear, 1, normal_length),
                                      self.e1))
        self.circle = circle = CircleWrap(d1, d2, delta, self.straight, R)
        self.radius = R
        self.long_way = surface.plane_long_way(p1, p2, self.point(-circle.alpha1),
                                               self.point(delta + circle.alpha2))
        self.psi1 = ca.if_else(self.long_way, -circle.alpha1, circle.alpha1)
        # the long way goes round the other way, through more than the rest of the turn
        self.psi2 = ca.if_else(self.long_way, delta + circle.alpha2 - 2 * math.pi,
                               delta - circle.alpha2)
        self.length = ca.if_else(self.long_way, circle.long, circle.short)
        crosses = ca.logic_and(ca.logic_not(self.inside), circle.crosses)
        self.forced = ca.logic_and(crosses, self.long_way)
        self.mandatory = ca.logic_and(crosses, ca.logic_not(self.long_way))

    def point(self, angle: Symbolic) -> Symbolic:
        """The point of the circle at ``angle`` from ``e1`` towards ``e2``."""
        return self.radius * (ca.cos(angle) * self.e1 + ca.sin(angle) * self.e2)


class RigidSphere(WrapSurface):
    """A sphere of ``radius`` centred at its frame's origin (OpenSim's WrapSphere,
    ArtiSynth's RigidSphere as a wrappable).

    ``RigidSphere(name, radius, frame=None, translation=..., xyz_body_rotation=...,
    quadrant="all")``.
    """

    def wrap_local(self, p1: Symbolic, p2: Symbolic) -> SegmentWrap:
        """The great-circle wrap over the sphere (surface frame)."""
        wrap = GreatCircleWrap(self, p1, p2, self.radius)
        return SegmentWrap(wrap.straight, wrap.length, wrap.mandatory, wrap.forced,
                           wrap.point(wrap.psi1), wrap.point(wrap.psi2),
                           self.radius * ca.fabs(wrap.psi2 - wrap.psi1))

    def __repr__(self):
        return f"RigidSphere({self.name!r}, radius={self.radius!r})"
