"""Multi-point paths: :class:`MultiPointSpring` and :class:`MultiPointMuscle`.

A path is an ordered list of points (ArtiSynth's ``MultiPointSpring``; OpenSim's
``GeometryPath``), optionally wrapping over surfaces
(:mod:`symmuscle.model.wrapping`).  Its length is the sum of the distances
between consecutive *active* points, where a wrapped segment is replaced by
its path over the surface.  Any material of the project acts along the path:
the tension is ``material.compute_f(length, lengthening_speed, ...)`` exactly
as for a two-point :class:`~symmuscle.model.AxialSpring`.

Points (:mod:`symmuscle.model.path_points`):

* a :class:`~symmuscle.model.Particle` or :class:`~symmuscle.model.FrameMarker`;
* :class:`PathPoint` ``(frame, location)``: fixed in a rigid body (``None`` = ground);
* :class:`ConditionalPathPoint` ``(frame, location, coordinate, range)``: part of the
  path only while ``lo - 1e-5 <= q <= hi + 1e-5`` (OpenSim's ConditionalPathPoint,
  the coordinate value itself, not clamped);
* :class:`MovingPathPoint` ``(frame, coordinate, fx, fy, fz)``: local position
  ``(fx(qc), fy(qc), fz(qc))`` with ``qc`` the coordinate value clamped to the
  coordinate's range (OpenSim's MovingPathPoint).

Geometry comes from a *kinematics* object, so a path can be evaluated on any
symbolic model: ``kinematics.frame_pose(frame) -> (p, R)`` (3x1 world position
of the frame origin and 3x3 rotation; ``frame=None`` is ground),
``kinematics.coordinate_value(coordinate)`` and
``kinematics.point_position(point)`` (for Particles and FrameMarkers).
:meth:`MultiPointSpring.path_length` returns one CasADi SX expression; the
lengthening speed is its time derivative (forward AD) and the moment arms are
``-dl/dq`` (:func:`moment_arms`).  Switches (conditional points, wrap / no
wrap) are ``casadi.if_else``, so the expression has no Python branch on values
and generates C code.

Wrapping follows OpenSim's PathWrap: ``add_wrappable(surface, range)`` with
``range`` 1-based indices into the point list (inactive points count), a value
< 1 meaning the first / last point.  Among the segments between the first
active point at or after ``range[0]`` and the last active point at or before
``range[1]``, a surface wraps the first whose straight line crosses it; if
none does, the one with the smallest length increase among those that the
quadrant forces the long way round; a segment with an end point inside the
surface is skipped.  Each surface wraps at most one segment of a path, chosen
on the straight segments.

Several surfaces on one segment: the path goes over them in the order they were
added.  Each surface wraps the piece between its neighbours' tangent points (or
the segment's end points), and ``multi_wrap_sweeps`` Gauss-Seidel sweeps of
that update give the shortest path over all of them (converged to 1e-15 m in
four sweeps in the tests; the length is a smooth expression of the sweeps, so
-dl/dq stays its exact derivative).  A surface the updated piece no longer
touches drops out.  This replaces OpenSim's iteration, which stops at a 0.5 mm
length change and reads stale tangent-point positions (opensim-models.md 6);
unlike OpenSim, a surface that only a piece created by another surface would
touch is not picked up.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .axial_spring import AxialSpring, Muscle
from .path_points import (CONDITIONAL_RANGE_TOLERANCE, ConditionalPathPoint,  # noqa: F401
                          Kinematics, MovingPathPoint, PathPoint, Symbolic, point_position)
from .points import Point
from .wrapping import WrapSurface, safe_norm

def _all(conditions):
    """AND of symbolic conditions; ``None`` entries are "always true"."""
    conditions = [c for c in conditions if c is not None]
    if not conditions:
        return None
    result = conditions[0]
    for c in conditions[1:]:
        result = ca.logic_and(result, c)
    return result


def _where(condition, value, otherwise):
    return value if condition is None else ca.if_else(condition, value, otherwise)


def _selected(segments, results):
    """Which segment a surface wraps (OpenSim's rule): the first whose straight line
    crosses it, else the forced one with the smallest length increase (the first of
    equals); one condition per segment."""
    mandatory, forced, increase = [], [], []
    for (_, _, consecutive), result in zip(segments, results):
        mandatory.append(_all([consecutive, result.mandatory]))
        forced.append(_all([consecutive, result.forced]))
        increase.append(result.wrapped - result.straight)
    any_mandatory = _any(mandatory)
    chosen = []
    for j in range(len(results)):
        first_mandatory = _all([mandatory[j]] + [ca.logic_not(m) for m in mandatory[:j]])
        smallest = _all([forced[j], ca.logic_not(any_mandatory)] +
                        [ca.logic_or(ca.logic_not(forced[k]), increase[j] < increase[k])
                         for k in range(j)] +
                        [ca.logic_or(ca.logic_not(forced[k]), increase[j] <= increase[k])
                         for k in range(j + 1, len(results))])
        chosen.append(ca.logic_or(first_mandatory, smallest))
    return chosen


def _any(conditions):
    result = conditions[0]
    for c in conditions[1:]:
        result = ca.logic_or(result, c)
    return result


class PathWrap:
    """A surface a path may wrap over, restricted to the points in ``range``
    (1-based, inclusive; a value < 1 means the first / last point)."""

    def __init__(self, surface: WrapSurface, range=(-1, -1)):
        if not isinstance(surface, WrapSurface):
            raise ValueError(f"wrap surface must be a RigidCylinder or RigidSphere, "
                             f"got {surface!r}")
        try:
            start, end = (int(v) for v in range)
        except (TypeError, ValueError):
            raise ValueError(f"wrap range must be two integers, got {range!r}") from None
        self.surface = surface
        self.range = (start, end)

    def point_indices(self, num_points: int, path_name: str) -> tuple[int, int]:
        """0-based first and last point index of the range."""
        start, end = self.range
        first = 0 if start < 1 else start - 1
        last = num_points - 1 if end < 1 else end - 1
        if first >= num_points or last >= num_points or first > last:
            raise ValueError(f"path {path_name!r}: wrap range {self.range} over "
                             f"{self.surface.name!r} must lie in 1..{num_points} "
                             f"(values < 1 mean first / last) with start <= end")
        return first, last

    def __repr__(self):
        return f"PathWrap({self.surface!r}, range={self.range})"


class MultiPointSpring(AxialSpring):
    """A spring acting along a path of any number of points, with wrapping.

    ``MultiPointSpring(name=None, rest_length=0, material=None, points=(), wraps=())``;
    ``points`` in path order (see the module docstring for the point kinds),
    ``wraps`` surfaces or ``(surface, range)`` pairs.  Build ArtiSynth-style
    with :meth:`add_point` and :meth:`add_wrappable`.
    """

    def __init__(self, name=None, rest_length=0.0, material=None, points=(), wraps=()):
        self._path_points = []
        self._wraps = []
        super().__init__(name, rest_length, material)
        for point in points:
            self.add_point(point)
        for wrap in wraps:
            if isinstance(wrap, (tuple, list)):
                self.add_wrappable(*wrap)
            else:
                self.add_wrappable(wrap)

    # -- points ------------------------------------------------------------------
    def add_point(self, point: Point | PathPoint) -> None:
        """Append a point (Particle, FrameMarker, PathPoint, ConditionalPathPoint,
        MovingPathPoint) to the path."""
        if not isinstance(point, (Point, PathPoint)):
            raise ValueError(f"path {self.name!r}: a path point must be a Particle, "
                             f"FrameMarker or PathPoint, got {point!r}")
        if any(point is p for p in self._path_points):
            raise ValueError(f"path {self.name!r}: point {point!r} is already on the path")
        self._path_points.append(point)

    def set_points(self, p0: Point | PathPoint, p1: Point | PathPoint) -> None:
        """Make the path the two points ``p0``, ``p1`` (as AxialSpring)."""
        if p0 is None or p1 is None or p0 is p1:
            raise ValueError("set_points needs two distinct points")
        self._path_points = []
        self.add_point(p0)
        self.add_point(p1)

    def num_points(self) -> int:
        """The number of points on the path."""
        return len(self._path_points)

    def get_point(self, index: int) -> Point | PathPoint:
        """The path point at ``index``."""
        return self._path_points[index]

    @property
    def points(self) -> tuple:
        """The path points, in order."""
        return tuple(self._path_points)

    def get_first_point(self) -> Point | PathPoint | None:
        """The first path point (None on an empty path)."""
        return self._path_points[0] if self._path_points else None

    def get_second_point(self) -> Point | PathPoint | None:
        """The last path point (None with fewer than two)."""
        return self._path_points[-1] if len(self._path_points) > 1 else None

    # -- wrapping --------------------------------------------------------------------
    def add_wrappable(self, surface: WrapSurface, range: tuple[int, int] = (-1, -1)) -> None:
        """Let the path wrap over ``surface`` between the points of ``range``
        (OpenSim's PathWrap range: 1-based, < 1 = first / last)."""
        self._wraps.append(PathWrap(surface, range))

    @property
    def wraps(self) -> tuple:
        """The :class:`PathWrap` s of the path."""
        return tuple(self._wraps)

    # -- geometry ---------------------------------------------------------------------
    def _segments(self, kinematics):
        """Possible consecutive pairs (i, j) of active points with the condition
        that they are consecutive (``None`` = always)."""
        active = [p.active(kinematics) if isinstance(p, PathPoint) else None
                  for p in self._path_points]
        segments = []
        n = len(active)
        for i in range(n):
            for j in range(i + 1, n):
                skipped = active[i + 1:j]
                segments.append((i, j, _all([active[i], active[j]] +
                                            [ca.logic_not(c) for c in skipped])))
                if active[j] is None:
                    break
        return segments

    #: Default Gauss-Seidel sweeps that solve a segment over several surfaces
    MULTI_WRAP_SWEEPS = 12

    @property
    def multi_wrap_sweeps(self) -> int:
        """Gauss-Seidel sweeps over the surfaces of a segment that several
        select (default :data:`MULTI_WRAP_SWEEPS`; 0: each surface wraps once,
        in order, from the segment's end points and its predecessor's tangent
        point).  :func:`symmuscle.model.path_lengths.fit_multi_wrap_sweeps`
        fits it to a problem's coordinate bounds."""
        return getattr(self, "_multi_wrap_sweeps", self.MULTI_WRAP_SWEEPS)

    @multi_wrap_sweeps.setter
    def multi_wrap_sweeps(self, value: int) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"multi_wrap_sweeps of path {self.name!r} must be a non-negative "
                             f"integer, got {value!r}")
        self._multi_wrap_sweeps = int(value)

    def path_length(self, kinematics: Kinematics) -> Symbolic:
        """Path length as a CasADi SX expression of the kinematics' variables."""
        if len(self._path_points) < 2:
            raise ValueError(f"path {self.name!r} needs at least 2 points, has "
                             f"{len(self._path_points)}")
        positions = [point_position(p, kinematics) for p in self._path_points]
        segments = self._segments(kinematics)
        claims = {(i, j): [] for i, j, _ in segments}
        for wrap in self._wraps:
            first, last = wrap.point_indices(len(positions), self.name)
            if not wrap.surface.active:
                continue
            own = [(i, j, c) for i, j, c in segments if first <= i and j <= last]
            results = [wrap.surface.wrap_segment(kinematics, positions[i], positions[j])
                       for i, j, _ in own]
            for (i, j, _), selected, result in zip(own, _selected(own, results), results):
                claims[(i, j)].append((wrap.surface, selected, result))
        length = 0
        for i, j, consecutive in segments:
            claimed = claims[(i, j)]
            if not claimed:
                segment = safe_norm(positions[j] - positions[i])
            elif len(claimed) == 1:
                _, selected, result = claimed[0]
                segment = ca.if_else(selected, result.wrapped, result.straight)
            else:
                segment = self._over_surfaces(kinematics, positions[i], positions[j], claimed)
            length += _where(consecutive, segment, 0)
        return length

    def _over_surfaces(self, kinematics, p, q, claimed):
        """Length of the segment p -> q over the surfaces that selected it, met in the
        order they were added: each surface wraps the piece between its neighbours'
        tangent points (or p, q), updated in ``multi_wrap_sweeps`` Gauss-Seidel sweeps;
        a surface the piece no longer touches drops out."""
        surfaces = [surface for surface, _, _ in claimed]
        selected = [flag for _, flag, _ in claimed]
        count = len(surfaces)
        on, r1, r2, arc = [None] * count, [None] * count, [None] * count, [None] * count

        def neighbours(m):
            before = p
            for n in range(m):
                if on[n] is not None:
                    before = ca.if_else(on[n], r2[n], before)
            after = q
            for n in reversed(range(m + 1, count)):
                if on[n] is not None:
                    after = ca.if_else(on[n], r1[n], after)
            return before, after

        for _ in range(self.multi_wrap_sweeps + 1):
            for m, surface in enumerate(surfaces):
                result = surface.wrap_segment(kinematics, *neighbours(m))
                on[m] = ca.logic_and(selected[m], result.wraps)
                r1[m], r2[m], arc[m] = result.r1, result.r2, result.arc
        length, before = 0, p
        for m in range(count):
            length += ca.if_else(on[m], safe_norm(r1[m] - before) + arc[m], 0)
            before = ca.if_else(on[m], r2[m], before)
        return length + safe_norm(q - before)

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r}, points={len(self._path_points)}, " \
               f"wraps={len(self._wraps)}, material={self.material!r})"


class MultiPointMuscle(MultiPointSpring, Muscle):
    """A muscle acting along a multi-point path; default material
    ``SimpleAxialMuscle(1, 0, 1)``.  ``MultiPointMuscle(name=None, rest_length=0,
    material=None, points=(), wraps=())``; excitation and activation as
    :class:`~symmuscle.model.Muscle`."""


def moment_arms(length: Symbolic, coordinates: Symbolic) -> Symbolic:
    """Moment arms ``-dl/dq`` (a row per length entry) of a symbolic length with
    respect to the symbolic coordinate values ``coordinates``."""
    return -ca.jacobian(length, coordinates)
