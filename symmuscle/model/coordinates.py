"""Generalized coordinates of joints.

A :class:`Coordinate` is one scalar degree of freedom of a joint (an angle of
a hinge, a displacement of a slider).  In a model's DAE a free coordinate
``c`` has the states ``c.value`` and ``c.speed`` (OpenSim's names, so that
``/jointset/elbow/r_elbow_flex/value`` maps to ``r_elbow_flex.value``).

* ``default_value`` / ``default_speed``: the initial state;
* ``range`` ``(min, max)``: the bounds an optimal control problem puts on the
  value.  As in OpenSim, the dynamics know no limit force; ``clamped`` makes
  :meth:`Coordinate.set_value` clamp a value into the range;
* ``locked``: the coordinate keeps its current value, has no state and no
  residual row (its joint acts as a weld in that direction);
* prescribed motion: the value is a symbolic function of time
  (:meth:`Coordinate.set_prescribed_motion`); speed and acceleration are its
  exact time derivatives unless given.  The coordinate has no state, and its
  equation of motion is dropped; the generalized force the motion needs is an
  output (``c.prescribed_force``);
* coupled: a :class:`CoordinateCoupler` (``MechModel.add_coordinate_coupler``)
  makes the coordinate a function of another one (OpenSim's
  CoordinateCouplerConstraint); it has no state and no residual row either.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import casadi as ca

from ..evaluation import Symbolic
from .points import finite_number

#: A function of time written with CasADi operations (called with a symbol).
TimeFunction = Callable[[Symbolic], Symbolic]

ROTATIONAL, TRANSLATIONAL = "rotational", "translational"


def _as_symbolic_scalar(value, name):
    value = ca.SX(value)
    if value.numel() != 1:
        raise ValueError(f"{name} must return a scalar, got shape {value.shape}")
    return value


class Coordinate:
    """A joint coordinate: ``Coordinate(name, kind="rotational", default_value=0,
    default_speed=0, range=(-inf, inf), clamped=False, locked=False)``.

    ``kind`` is ``"rotational"`` (radians) or ``"translational"`` (metres).
    The joint that owns the coordinate is :attr:`joint` (set by the joint).
    The current value and speed (:meth:`get_value`, :meth:`get_speed`) start
    at the defaults; a simulation writes its final state back into them.
    """

    def __init__(self, name, kind=ROTATIONAL, default_value=0.0, default_speed=0.0,
                 range=(-math.inf, math.inf), clamped=False, locked=False):
        if not isinstance(name, str) or not name:
            raise ValueError(f"Coordinate.name must be a non-empty string, got {name!r}")
        if kind not in (ROTATIONAL, TRANSLATIONAL):
            raise ValueError(f"Coordinate {name!r}: kind must be {ROTATIONAL!r} or "
                             f"{TRANSLATIONAL!r}, got {kind!r}")
        self.name = name
        self.kind = kind
        self.joint = None
        self._range = (-math.inf, math.inf)
        self.set_range(range)
        self.set_default_value(default_value)
        self.set_default_speed(default_speed)
        self.clamped = bool(clamped)
        self.locked = bool(locked)
        self._motion = None
        self.coupler = None             # the CoordinateCoupler making it dependent, if any

    # -- defaults and current state ------------------------------------------------
    def set_default_value(self, value: float) -> None:
        """Initial value (also resets the current value)."""
        self.default_value = finite_number(value, f"Coordinate {self.name!r} default_value")
        self._value = self.default_value

    def set_default_speed(self, speed: float) -> None:
        """Initial speed (also resets the current speed)."""
        self.default_speed = finite_number(speed, f"Coordinate {self.name!r} default_speed")
        self._speed = self.default_speed

    def set_value(self, value: float) -> None:
        """The current value (clamped into the range when ``clamped``)."""
        value = finite_number(value, f"Coordinate {self.name!r} value")
        if self.clamped:
            value = min(max(value, self._range[0]), self._range[1])
        self._value = value

    def get_value(self) -> float:
        """The current value."""
        return self._value

    def set_speed(self, speed: float) -> None:
        """The current speed (a finite number)."""
        self._speed = finite_number(speed, f"Coordinate {self.name!r} speed")

    def get_speed(self) -> float:
        """The current speed."""
        return self._speed

    # -- range, clamping, locking ----------------------------------------------------
    def set_range(self, range: Sequence[float]) -> None:
        """``(min, max)`` with ``min <= max`` (either may be infinite)."""
        try:
            low, high = (float(v) for v in range)
        except (TypeError, ValueError):
            raise ValueError(f"Coordinate {self.name!r}: range must be (min, max), "
                             f"got {range!r}") from None
        if math.isnan(low) or math.isnan(high) or low > high:
            raise ValueError(f"Coordinate {self.name!r}: range must be (min, max) with "
                             f"min <= max, got {range!r}")
        self._range = (low, high)

    @property
    def range(self) -> tuple:
        """``(min, max)`` of the value."""
        return self._range

    def set_clamped(self, clamped: bool) -> None:
        """Clamped: :meth:`set_value` keeps the value within the range."""
        self.clamped = bool(clamped)

    def set_locked(self, locked: bool) -> None:
        """Locked: constant at the current value (no state)."""
        self.locked = bool(locked)

    # -- prescribed motion -----------------------------------------------------------
    def set_prescribed_motion(self, value: TimeFunction | None,
                              speed: TimeFunction | None = None,
                              acceleration: TimeFunction | None = None) -> None:
        """Drive the coordinate along ``value(t)``.

        The callables take the time as a CasADi symbol and return a scalar
        written with CasADi operations.  Missing ``speed`` / ``acceleration``
        are the exact time derivatives of ``value`` / ``speed``.  ``None``
        removes the motion.
        """
        if value is None:
            self._motion = None
            return
        functions = (value, speed, acceleration)
        if not callable(value) or any(f is not None and not callable(f) for f in functions):
            raise ValueError(f"Coordinate {self.name!r}: prescribed motion value, speed and "
                             "acceleration must be callables of t")
        self._motion = functions
        self.prescribed_motion(ca.SX.sym("t"))  # checks the shapes now

    def has_prescribed_motion(self) -> bool:
        """True when the coordinate follows a prescribed motion."""
        return self._motion is not None

    @property
    def is_free(self) -> bool:
        """True when the coordinate is a state (neither locked, prescribed nor
        the dependent of a coupler)."""
        return not self.locked and self._motion is None and self.coupler is None

    def prescribed_motion(self, t: Symbolic) -> tuple[Symbolic, Symbolic, Symbolic]:
        """(value, speed, acceleration) of the prescribed motion at ``t`` (SX scalars)."""
        value_fn, speed_fn, acceleration_fn = self._motion
        value = _as_symbolic_scalar(value_fn(t), f"{self.name} prescribed value(t)")
        speed = ca.jacobian(value, t) if speed_fn is None else \
            _as_symbolic_scalar(speed_fn(t), f"{self.name} prescribed speed(t)")
        acceleration = ca.jacobian(speed, t) if acceleration_fn is None else \
            _as_symbolic_scalar(acceleration_fn(t), f"{self.name} prescribed acceleration(t)")
        return value, speed, acceleration

    def __repr__(self):
        state = "locked" if self.locked else "prescribed" if self._motion else \
            "coupled" if self.coupler else "free"
        joint = getattr(self.joint, "name", None)
        return f"Coordinate({self.name!r}, {self.kind}, value={self._value!r}, " \
               f"range={list(self._range)}, {state}, joint={joint!r})"


class CoordinateCoupler:
    """OpenSim's CoordinateCouplerConstraint:
    ``CoordinateCoupler(name, dependent, independent, function, scale_factor=1)``
    makes ``dependent = scale_factor * function(independent)``.

    ``dependent`` and ``independent`` are :class:`Coordinate` objects or
    coordinate names (resolved by ``MechModel.add_coordinate_coupler``);
    ``function`` a :mod:`~symmuscle.model.path_functions` function (or any
    callable on CasADi values).  The constraint is eliminated, not enforced
    by a force: the dependent coordinate has no state; its value, speed
    ``s f'(q) u`` and acceleration are expressions of the independent
    coordinate's, so the bodies it moves follow the independent speed and
    every generalized force on the dependent direction acts on the
    independent coordinate.  Its ``value`` and ``speed`` stay outputs;
    moment arms about the independent coordinate include the coupled motion
    (OpenSim's ``computeMomentArm``), and there is none about the dependent.
    """

    def __init__(self, name, dependent, independent, function, scale_factor=1.0):
        if not isinstance(name, str) or not name:
            raise ValueError(f"CoordinateCoupler.name must be a non-empty string, got {name!r}")
        for role, c in (("dependent", dependent), ("independent", independent)):
            if not isinstance(c, (Coordinate, str)):
                raise ValueError(f"CoordinateCoupler {name!r}: {role} must be a Coordinate or a "
                                 f"coordinate name, got {c!r}")
        if _name_of(dependent) == _name_of(independent):
            raise ValueError(f"CoordinateCoupler {name!r}: a coordinate cannot be coupled to "
                             f"itself ({_name_of(dependent)!r})")
        if not callable(function):
            raise ValueError(f"CoordinateCoupler {name!r}: function must be a function of the "
                             f"independent value, got {function!r}")
        self.name, self.dependent, self.independent = name, dependent, independent
        self.function = function
        self.scale_factor = finite_number(scale_factor, f"CoordinateCoupler {name!r} "
                                          "scale_factor")

    def motion(self, value: Symbolic, speed: Symbolic, acceleration: Symbolic
               ) -> tuple[Symbolic, Symbolic, Symbolic]:
        """(value, speed, acceleration) of the dependent coordinate from those of
        the independent one (SX scalars)."""
        dependent = self.scale_factor * _as_symbolic_scalar(
            self.function(value), f"CoordinateCoupler {self.name!r} function")
        rate = ca.jtimes(dependent, value, speed)
        return dependent, rate, ca.jtimes(rate, ca.vertcat(value, speed),
                                          ca.vertcat(speed, acceleration))

    def __repr__(self):
        return f"CoordinateCoupler({self.name!r}: {_name_of(self.dependent)} = " \
               f"{self.scale_factor!r} * {self.function!r}({_name_of(self.independent)}))"


def _name_of(coordinate):
    return coordinate.name if isinstance(coordinate, Coordinate) else coordinate
