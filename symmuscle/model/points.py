"""Points a spring can attach to: :class:`Particle` and :class:`FrameMarker`.

A point knows its current numeric position and velocity (what the user sets
and what a simulation writes back) and, when a model is turned into its DAE
residual, supplies its position and velocity as CasADi expressions of the
model's states, parameters and time (see :mod:`symmuscle.model.residual`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..attributes import CheckedAttributes
from ..evaluation import Symbolic
from ..materials.properties import Range, real_number

if TYPE_CHECKING:
    from .rigid_body import RigidBody

#: A motion: a function of time (a CasADi symbol) returning 3 components.
MotionFunction = Callable[[Symbolic], Any]


def checked_number(value: Any, name: str, lower: float = -math.inf,
                   low_open: bool = False) -> float:
    """``value`` as a finite float in ``[lower, inf)`` (``(lower, inf)`` with
    ``low_open``), or ``ValueError`` naming ``name`` and the range.  Strings,
    booleans, NaN and non-numbers are refused (as material properties are)."""
    allowed = Range(lower, low_open=low_open)
    number = real_number(value)
    if number is None or math.isnan(number):
        raise ValueError(f"{name} must be a number in {allowed}, got {value!r}")
    if not allowed.contains(number):
        raise ValueError(f"{name} must be in {allowed}, got {value!r}")
    return number


def finite_number(value: Any, name: str) -> float:
    """``value`` as a finite float (:func:`checked_number`)."""
    return checked_number(value, name)


def positive_number(value: Any, name: str) -> float:
    """``value`` as a float in (0, inf) (:func:`checked_number`)."""
    return checked_number(value, name, 0, low_open=True)


def as_vector3(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a float array of shape (3,), or ``ValueError`` naming ``name``."""
    try:
        vector = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers, got {value!r}") from None
    if vector.size != 3 or not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return vector.copy()


def as_rotation(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a 3x3 rotation matrix (orthonormal, det +1), or ``ValueError``
    naming ``name``."""
    try:
        matrix = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        matrix = np.zeros(0)
    if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)) \
            or not np.allclose(matrix.T @ matrix, np.eye(3), atol=1e-9) \
            or np.linalg.det(matrix) < 0:
        raise ValueError(f"{name} must be a 3x3 rotation matrix (orthonormal, det +1), "
                         f"got {value!r}")
    return matrix.copy()


def _as_symbolic_vector3(value, name):
    """A prescribed motion's result (SX, list of 3, ...) as a 3x1 SX column."""
    if isinstance(value, (list, tuple)):
        value = ca.vertcat(*value)
    value = ca.SX(value)
    if value.numel() != 3:
        raise ValueError(f"{name} must return 3 components, got shape {value.shape}")
    return ca.reshape(value, 3, 1)


class Point(CheckedAttributes):
    """Base of the points springs attach to."""

    name: str | None

    def get_position(self) -> np.ndarray:
        """The current world position (3,)."""
        raise NotImplementedError

    def get_velocity(self) -> np.ndarray:
        """The current world velocity (3,)."""
        raise NotImplementedError


class Particle(Point):
    """A point mass: ``Particle(name, mass, x, y, z)`` or, as in ArtiSynth,
    ``Particle(mass, x, y, z)`` without a name.

    A dynamic particle (the default) moves under the forces acting on it.
    ``set_dynamic(False)`` makes it fixed or driven: its position and velocity
    are then whatever was last set with :meth:`set_position` /
    :meth:`set_velocity` (for example by a controller's ``apply(t0, t1)``), or,
    after :meth:`set_prescribed_motion`, a symbolic function of time.
    """

    def __init__(self, name=None, mass=1.0, x=0.0, y=0.0, z=0.0):
        if name is not None and not isinstance(name, str):
            # ArtiSynth's unnamed constructor Particle(mass, x, y, z)
            name, mass, x, y, z = None, name, mass, x, y
        self.name = name
        self.set_mass(mass)
        self._position = as_vector3((x, y, z), "Particle position")
        self._velocity = np.zeros(3)
        self._dynamic = True
        self._motion = None

    # -- properties ----------------------------------------------------------
    def set_mass(self, mass: float) -> None:
        """The mass, in [0, inf) (kg)."""
        mass = float(mass)
        if not np.isfinite(mass) or mass < 0:
            raise ValueError(f"Particle.mass must be in [0, inf), got {mass!r}")
        self.mass = mass

    def get_mass(self) -> float:
        """The mass (kg)."""
        return self.mass

    def set_dynamic(self, dynamic: bool) -> None:
        """``False``: the particle is fixed or driven (not moved by forces)."""
        self._dynamic = bool(dynamic)

    def is_dynamic(self) -> bool:
        """True when forces move the particle."""
        return self._dynamic

    def set_position(self, position: ArrayLike) -> None:
        """The current position (3 finite numbers)."""
        self._position = as_vector3(position, "Particle position")

    def get_position(self) -> np.ndarray:
        """The current position (3,)."""
        return self._position.copy()

    def set_velocity(self, velocity: ArrayLike) -> None:
        """The current velocity (3 finite numbers)."""
        self._velocity = as_vector3(velocity, "Particle velocity")

    def get_velocity(self) -> np.ndarray:
        """The current velocity (3,)."""
        return self._velocity.copy()

    # -- prescribed motion ---------------------------------------------------
    def set_prescribed_motion(self, position: MotionFunction | None,
                              velocity: MotionFunction | None = None) -> None:
        """Drive this (non-dynamic) particle along ``position(t)``.

        ``position`` (and the optional ``velocity``) take the time as a CasADi
        symbol and return 3 components written with CasADi operations
        (``casadi.if_else`` for piecewise motions), so a whole simulation step
        stays one CasADi function.  Without ``velocity`` the velocity is the
        exact time derivative of ``position``.  ``None`` removes the motion.
        """
        if position is None:
            self._motion = None
            return
        if not callable(position) or (velocity is not None and not callable(velocity)):
            raise ValueError("prescribed motion position and velocity must be callables of t")
        t = ca.SX.sym("t")
        self._check_motion(position, velocity, t)
        self._motion = (position, velocity)
        self._dynamic = False

    @staticmethod
    def _check_motion(position, velocity, t):
        _as_symbolic_vector3(position(t), "prescribed motion position(t)")
        if velocity is not None:
            _as_symbolic_vector3(velocity(t), "prescribed motion velocity(t)")

    def has_prescribed_motion(self) -> bool:
        """True when the particle follows a prescribed motion."""
        return self._motion is not None

    def prescribed_motion(self, t: Symbolic) -> tuple[Symbolic, Symbolic]:
        """(position, velocity) of the prescribed motion at ``t`` as 3x1 SX."""
        position_fn, velocity_fn = self._motion
        position = _as_symbolic_vector3(position_fn(t), "prescribed motion position(t)")
        if velocity_fn is None:
            velocity = ca.jacobian(position, t)
        else:
            velocity = _as_symbolic_vector3(velocity_fn(t), "prescribed motion velocity(t)")
        return position, velocity

    def __repr__(self):
        kind = "dynamic" if self._dynamic else "driven" if self._motion else "fixed"
        return f"Particle({self.name!r}, mass={self.mass!r}, position={self._position.tolist()}, " \
               f"{kind})"


class FrameMarker(Point):
    """A point fixed in a rigid body's frame: ``FrameMarker(x, y, z)`` (body
    coordinates), attached with :meth:`set_frame` or
    ``MechModel.add_frame_marker(mkr, body, loc)``.  Also
    ``FrameMarker(name, x, y, z)``.
    """

    def __init__(self, *location, name=None):
        if location and isinstance(location[0], str):
            name, location = location[0], location[1:]
        if len(location) > 3:
            raise TypeError("FrameMarker takes at most 3 coordinates (x, y, z)")
        self.name = name
        self._location = as_vector3(tuple(location) + (0.0,) * (3 - len(location)),
                                    "FrameMarker location")
        self._frame = None

    def set_frame(self, frame: RigidBody) -> None:
        """Attach the marker to the rigid body ``frame``."""
        self._frame = frame

    def get_frame(self) -> RigidBody | None:
        """The rigid body the marker is fixed in (None before :meth:`set_frame`)."""
        return self._frame

    def set_location(self, location: ArrayLike) -> None:
        """Location in the body frame."""
        self._location = as_vector3(location, "FrameMarker location")

    def get_location(self) -> np.ndarray:
        """The location in the body frame (3,)."""
        return self._location.copy()

    def _require_frame(self):
        if self._frame is None:
            raise ValueError(f"FrameMarker {self.name!r} has no frame; call set_frame(body)")
        return self._frame

    def get_position(self) -> np.ndarray:
        """The current world position (3,), from the body's pose."""
        body = self._require_frame()
        return body.get_position() + body.get_rotation() @ self._location

    def get_velocity(self) -> np.ndarray:
        """The current world velocity (3,), from the body's motion."""
        body = self._require_frame()
        return body.get_velocity() + np.cross(body.get_angular_velocity(),
                                              body.get_rotation() @ self._location)

    def __repr__(self):
        frame = getattr(self._frame, "name", None)
        return f"FrameMarker({self.name!r}, location={self._location.tolist()}, frame={frame!r})"
