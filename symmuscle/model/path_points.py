"""Points of a muscle path (OpenSim's PathPoint, ConditionalPathPoint and
MovingPathPoint), in addition to :class:`~symmuscle.model.Particle` and
:class:`~symmuscle.model.FrameMarker`.

A path point knows its frame and reads the coordinate values it depends on from
a *kinematics* object (see :mod:`symmuscle.model.paths`), so its world position
is a CasADi expression of the model's coordinates.
"""

from __future__ import annotations

from typing import Any, NoReturn, Protocol

import casadi as ca

from ..evaluation import Symbolic
from .path_functions import as_path_function
from .points import Point, as_rotation, as_vector3


class Kinematics(Protocol):
    """What a path reads its geometry from (a model's symbolic kinematics)."""

    def frame_pose(self, frame: Any) -> tuple:
        """(3x1 world position of the frame origin, 3x3 rotation); ``None`` = ground."""

    def coordinate_value(self, coordinate: Any) -> Symbolic:
        """The coordinate's value."""

    def point_position(self, point: Any) -> Symbolic:
        """3x1 world position of a Particle or FrameMarker."""


#: OpenSim's tolerance on a ConditionalPathPoint's range (radians or metres).
CONDITIONAL_RANGE_TOLERANCE = 1e-5


def _coordinate_range(coordinate, owner):
    try:
        lo, hi = (float(v) for v in coordinate.range)
    except (AttributeError, TypeError, ValueError):
        raise ValueError(f"{owner}.coordinate must have a range (lo, hi), got "
                         f"{coordinate!r}") from None
    if not lo <= hi:
        raise ValueError(f"{owner}.coordinate range must have lo <= hi, got ({lo}, {hi})")
    return lo, hi


class PathPoint:
    """A point fixed in ``frame`` (a RigidBody, ``None`` = ground) at ``location``
    (frame coordinates): ``PathPoint(frame, location, name=None)``."""

    def __init__(self, frame=None, location=(0.0, 0.0, 0.0), name=None):
        self.name = name
        self.frame = frame
        self.location = as_vector3(location, f"{type(self).__name__}.location")

    def local_location(self, kinematics: Kinematics) -> Symbolic:
        """Location in the frame (3x1)."""
        return ca.DM(self.location)

    def position(self, kinematics: Kinematics) -> Symbolic:
        """World position as a 3x1 SX."""
        p, R = kinematics.frame_pose(self.frame)
        return p + R @ self.local_location(kinematics)

    def active(self, kinematics: Kinematics) -> Symbolic | None:
        """``None`` (always part of the path) or a symbolic condition."""
        return None

    def __repr__(self):
        frame = getattr(self.frame, "name", self.frame)
        return f"{type(self).__name__}(frame={frame!r}, location={self.location.tolist()})"


class ConditionalPathPoint(PathPoint):
    """A fixed point that is part of the path only while its coordinate is in ``range``:
    ``ConditionalPathPoint(frame, location, coordinate, range, name=None)``.

    Active iff ``range[0] - 1e-5 <= q <= range[1] + 1e-5`` (as OpenSim).  The
    path length jumps where the point switches, as in OpenSim.
    """

    def __init__(self, frame, location, coordinate, range, name=None):
        super().__init__(frame, location, name)
        try:
            lo, hi = (float(v) for v in range)
        except (TypeError, ValueError):
            raise ValueError(f"ConditionalPathPoint.range must be two numbers (lo, hi), "
                             f"got {range!r}") from None
        if not lo <= hi:
            raise ValueError(f"ConditionalPathPoint.range must have lo <= hi, got {range!r}")
        self.coordinate = coordinate
        self.range = (lo, hi)

    def active(self, kinematics: Kinematics) -> Symbolic:
        """True while the coordinate is within the range (a symbolic condition)."""
        q = kinematics.coordinate_value(self.coordinate)
        lo, hi = self.range
        return ca.logic_and(q >= lo - CONDITIONAL_RANGE_TOLERANCE,
                            q <= hi + CONDITIONAL_RANGE_TOLERANCE)


class MovingPathPoint(PathPoint):
    """A point whose frame coordinates are functions of one coordinate:
    ``MovingPathPoint(frame, coordinate, fx, fy, fz, name=None, translation=(0, 0, 0),
    rotation=None)``.

    ``fx``, ``fy``, ``fz`` are numbers (constants) or CasADi-expressible
    callables of the coordinate value (:mod:`symmuscle.model.path_functions`).
    As in OpenSim they are evaluated at the coordinate value clamped to the
    coordinate's ``range``, so the point stops at the range ends.  The
    functions may be given in a frame offset from ``frame`` (an OpenSim offset
    frame, or a body frame whose origin is not the centre of mass): the
    location in ``frame`` is then ``translation + rotation @ f`` (``rotation``
    a 3x3 rotation matrix, default the identity).
    """

    def __init__(self, frame, coordinate, fx, fy, fz, name=None, translation=(0.0, 0.0, 0.0),
                 rotation=None):
        self.name = name
        self.frame = frame
        self.coordinate = coordinate
        self.coordinate_range = _coordinate_range(coordinate, "MovingPathPoint")
        self.functions = tuple(as_path_function(f, f"MovingPathPoint.f{axis}")
                               for f, axis in zip((fx, fy, fz), "xyz"))
        self.translation = as_vector3(translation, "MovingPathPoint.translation")
        self.rotation = None if rotation is None else as_rotation(rotation,
                                                                  "MovingPathPoint.rotation")

    @property
    def location(self) -> NoReturn:
        """Not defined (``AttributeError``): the location depends on the coordinate."""
        raise AttributeError("a MovingPathPoint's location depends on its coordinate; "
                             "use local_location(kinematics)")

    def local_location(self, kinematics: Kinematics) -> Symbolic:
        """The location in the frame: the functions of the (range-clamped) coordinate."""
        lo, hi = self.coordinate_range
        q = ca.fmin(ca.fmax(kinematics.coordinate_value(self.coordinate), lo), hi)
        local = ca.vertcat(*(f(q) for f in self.functions))
        if self.rotation is not None:
            local = ca.DM(self.rotation) @ local
        return ca.DM(self.translation) + local if self.translation.any() else local

    def __repr__(self):
        frame = getattr(self.frame, "name", self.frame)
        return f"MovingPathPoint(frame={frame!r}, functions={list(self.functions)!r})"


def point_position(point: PathPoint | Point, kinematics: Kinematics) -> Symbolic:
    """World position (3x1 SX) of any path point."""
    if isinstance(point, PathPoint):
        return point.position(kinematics)
    position = kinematics.point_position(point)
    if not isinstance(position, (ca.SX, ca.MX)):
        position = ca.SX(ca.DM(position))
    return ca.reshape(position, 3, 1)
