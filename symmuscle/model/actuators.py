"""Ideal actuators: a generalized force on a coordinate, or a force between two points.

Each actuator has a control input ``NAME.control`` (bounded to
``[min_control, max_control]``, by default [-1, 1], in optimal control) and an
``optimal_force``; its force is ``optimal_force * control``, with no dynamics.

* :class:`CoordinateActuator`: generalized force (a torque for a rotational
  coordinate, a force for a translational one) on one joint coordinate, as
  OpenSim's CoordinateActuator (reserves, torque-driven models);
* :class:`PointToPointActuator`: a force along the line between two points
  (particles or frame markers); a positive force pulls the points together,
  like a muscle's tension (OpenSim's PointToPointActuator convention).
"""

from __future__ import annotations

import math

from ..evaluation import Symbolic, Value
from .coordinates import Coordinate
from .points import positive_number
from .wrapping import safe_norm


class Actuator:
    """Base: ``name``, ``optimal_force``, control bounds and the current control."""

    def __init__(self, name=None, optimal_force=1.0, min_control=-1.0, max_control=1.0):
        self.name = name
        self.optimal_force = positive_number(optimal_force, "optimal_force")
        low, high = float(min_control), float(max_control)
        if math.isnan(low) or math.isnan(high) or low > high:
            raise ValueError(f"control bounds must satisfy min_control <= max_control, got "
                             f"({min_control!r}, {max_control!r})")
        self.control_bounds = (low, high)
        self._control = 0.0

    def set_control(self, control: float) -> None:
        """Set the current control (a finite number)."""
        control = float(control)
        if not math.isfinite(control):
            raise ValueError(f"actuator {self.name!r}: control must be finite, got {control!r}")
        self._control = control

    def get_control(self) -> float:
        """The current control."""
        return self._control

    def force(self, control: Value) -> Value:
        """``optimal_force * control`` (works on CasADi symbols)."""
        return self.optimal_force * control


class CoordinateActuator(Actuator):
    """``CoordinateActuator(coordinate, optimal_force=1, name=None, min_control=-1,
    max_control=1)``: generalized force ``optimal_force * control`` on ``coordinate``."""

    def __init__(self, coordinate, optimal_force=1.0, name=None, min_control=-1.0,
                 max_control=1.0):
        if not isinstance(coordinate, Coordinate):
            raise ValueError(f"CoordinateActuator needs a Coordinate, got "
                             f"{type(coordinate).__name__}")
        super().__init__(name, optimal_force, min_control, max_control)
        self.coordinate = coordinate

    def __repr__(self):
        return f"CoordinateActuator({self.name!r}, {self.coordinate.name!r}, " \
               f"optimal_force={self.optimal_force!r})"


class PointToPointActuator(Actuator):
    """``PointToPointActuator(point0, point1, optimal_force=1, name=None, ...)``:
    tension ``optimal_force * control`` between two points."""

    def __init__(self, point0, point1, optimal_force=1.0, name=None, min_control=-1.0,
                 max_control=1.0):
        if point0 is None or point1 is None or point0 is point1:
            raise ValueError("PointToPointActuator needs two distinct points")
        super().__init__(name, optimal_force, min_control, max_control)
        self.points = (point0, point1)

    @staticmethod
    def length(x0: Symbolic, x1: Symbolic) -> Symbolic:
        """The distance between the points at positions ``x0``, ``x1`` (symbolic),
        with a finite derivative (0) where they coincide."""
        return safe_norm(x1 - x0)

    def __repr__(self):
        return f"PointToPointActuator({self.name!r}, {[p.name for p in self.points]}, " \
               f"optimal_force={self.optimal_force!r})"
