"""Rigid bodies in 3-D: pose, velocities, mass and inertia, and the
Newton-Euler equations as a CasADi residual.

The body frame's origin is the centre of mass.  Orientation is a unit
quaternion ``q = (w, x, y, z)`` (body-to-world rotation ``R(q)``).  In a model's
state a body carries

* ``position`` p (world, 3), ``orientation`` q (4),
* ``velocity`` v (world, 3) and ``angular_velocity`` omega in *body*
  coordinates (3), so the inertia ``J`` is constant in Euler's equation.

The user-facing API (``set_velocity``, ``get_angular_velocity``) uses world
coordinates, as ArtiSynth does.  Equations (residual form, all zero):

* ``pdot - v``
* ``qdot - q (x) (0, omega) / 2``  (quaternion kinematics; keeps |q| in exact arithmetic)
* ``m vdot - f``  (f: world force incl. gravity)
* ``J omegadot + omega x (J omega) - R^T tau``  (tau: world torque about the centre of mass)

The rotation is built from ``q / |q|``, so a slightly non-unit quaternion
(discretization error) never distorts the geometry; the simulator also
renormalizes after every step.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..attributes import CheckedAttributes
from ..evaluation import Symbolic
from .points import as_vector3


def _rotation_entries(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def rotation_matrix(q: ArrayLike | Symbolic) -> np.ndarray | Symbolic:
    """Rotation matrix of the quaternion ``q = (w, x, y, z)`` (normalized first).

    NumPy in, NumPy out; CasADi in, CasADi 3x3 out.
    """
    if isinstance(q, (ca.SX, ca.MX)):
        q = q / ca.norm_2(q)
        return ca.blockcat(_rotation_entries(q[0], q[1], q[2], q[3]))
    q = np.asarray(q, dtype=float).reshape(4)
    q = q / np.linalg.norm(q)
    return np.array(_rotation_entries(*q))


def quaternion_from_rotation(R: ArrayLike) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a proper rotation matrix."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) \
            or np.linalg.det(R) < 0:
        raise ValueError(f"orientation must be a 3x3 rotation matrix (orthonormal, det +1), "
                         f"got {R.tolist()}")
    # Shepperd: start from the largest of the four squared components
    diag = np.array([np.trace(R), R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(diag))
    q = np.empty(4)
    if k == 0:
        q[0] = np.sqrt(1 + np.trace(R)) / 2
        q[1:] = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (4 * q[0])
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        v = np.empty(3)
        v[i] = np.sqrt(1 + 2 * R[i, i] - np.trace(R)) / 2
        v[j] = (R[j, i] + R[i, j]) / (4 * v[i])
        v[m] = (R[m, i] + R[i, m]) / (4 * v[i])
        q[0] = (R[m, j] - R[j, m]) / (4 * v[i])
        q[1:] = v
    return q if q[0] >= 0 else -q


def quaternion_rate(q: Symbolic, omega_body: Symbolic) -> Symbolic:
    """qdot = q (x) (0, omega) / 2 for a body-frame angular velocity."""
    w, v = q[0], q[1:4]
    return 0.5 * ca.vertcat(-ca.dot(v, omega_body), w * omega_body + ca.cross(v, omega_body))


def _as_orientation(orientation) -> np.ndarray:
    if orientation is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    array = np.asarray(orientation, dtype=float)
    if array.shape == (3, 3):
        return quaternion_from_rotation(array)
    if array.size == 4:
        norm = np.linalg.norm(array)
        if not np.isfinite(norm) or norm == 0:
            raise ValueError("orientation quaternion must be finite and non-zero, "
                             f"got {orientation!r}")
        return array.reshape(4) / norm
    raise ValueError("orientation must be a quaternion (w, x, y, z) or a 3x3 rotation matrix, "
                     f"got shape {array.shape}")


def _as_inertia(inertia) -> np.ndarray:
    J = np.asarray(inertia, dtype=float)
    if J.size == 3:
        J = np.diag(J.reshape(3))
    if J.shape != (3, 3) or not np.allclose(J, J.T) or not np.all(np.isfinite(J)):
        raise ValueError(f"RigidBody.inertia must be 3 principal moments or a symmetric 3x3 "
                         f"matrix, got {inertia!r}")
    if np.min(np.linalg.eigvalsh(J)) <= 0:
        raise ValueError(f"RigidBody.inertia must be positive definite, got {J.tolist()}")
    return J


class RigidBody(CheckedAttributes):
    """A rigid body: ``RigidBody(name=None, mass=1, inertia=(1, 1, 1))``.

    ``inertia`` (about the centre of mass, body coordinates) is 3 principal
    moments or a symmetric positive definite 3x3 matrix.  Use
    :meth:`create_box` for a uniform box.
    """

    def __init__(self, name=None, mass=1.0, inertia=(1.0, 1.0, 1.0)):
        self.name = name
        self.set_inertia(mass, inertia)
        self._position = np.zeros(3)
        self._orientation = np.array([1.0, 0.0, 0.0, 0.0])
        self._velocity = np.zeros(3)
        self._angular_velocity = np.zeros(3)
        self._dynamic = True

    @classmethod
    def create_box(cls, name: str | None, wx: float, wy: float, wz: float,
                   density: float) -> RigidBody:
        """A uniform box of widths ``wx, wy, wz`` centred on the body origin."""
        widths = np.array([wx, wy, wz], dtype=float)
        if not np.all(np.isfinite(widths)) or np.any(widths <= 0):
            raise ValueError(f"box widths wx, wy, wz must be in (0, inf), got {widths.tolist()}")
        density = float(density)
        if not np.isfinite(density) or density <= 0:
            raise ValueError(f"density must be in (0, inf), got {density!r}")
        mass = density * float(np.prod(widths))
        sq = widths ** 2
        moments = mass / 12 * np.array([sq[1] + sq[2], sq[0] + sq[2], sq[0] + sq[1]])
        return cls(name, mass, moments)

    # -- inertia ---------------------------------------------------------------
    def set_inertia(self, mass: float, inertia: ArrayLike) -> None:
        """The mass, in (0, inf) (kg), and the inertia about the centre of mass
        (principal moments or a 3x3 matrix, body frame)."""
        mass = float(mass)
        if not np.isfinite(mass) or mass <= 0:
            raise ValueError(f"RigidBody.mass must be in (0, inf), got {mass!r}")
        self.mass = mass
        self.inertia = _as_inertia(inertia)

    def get_mass(self) -> float:
        """The mass (kg)."""
        return self.mass

    def get_inertia(self) -> np.ndarray:
        """The 3x3 inertia about the centre of mass (body frame)."""
        return self.inertia.copy()

    # -- state -----------------------------------------------------------------
    def set_dynamic(self, dynamic: bool) -> None:
        """``False``: the body is fixed, or driven by whoever sets its pose."""
        self._dynamic = bool(dynamic)

    def is_dynamic(self) -> bool:
        """True when forces move the body."""
        return self._dynamic

    def set_pose(self, position: ArrayLike, orientation: ArrayLike | None = None) -> None:
        """Position of the centre of mass (world) and orientation (quaternion
        (w, x, y, z) or 3x3 rotation matrix; identity if omitted)."""
        self._position = as_vector3(position, "RigidBody position")
        self._orientation = _as_orientation(orientation)

    def set_position(self, position: ArrayLike) -> None:
        """Position of the centre of mass (world)."""
        self._position = as_vector3(position, "RigidBody position")

    def get_position(self) -> np.ndarray:
        """Position of the centre of mass (world)."""
        return self._position.copy()

    def set_orientation(self, orientation: ArrayLike | None) -> None:
        """Orientation: a quaternion (w, x, y, z) or a 3x3 rotation matrix (None: identity)."""
        self._orientation = _as_orientation(orientation)

    def get_orientation(self) -> np.ndarray:
        """Unit quaternion (w, x, y, z)."""
        return self._orientation.copy()

    def get_rotation(self) -> np.ndarray:
        """The 3x3 rotation matrix of the orientation (columns = body axes in world)."""
        return rotation_matrix(self._orientation)

    def set_velocity(self, velocity: ArrayLike,
                     angular_velocity: ArrayLike | None = None) -> None:
        """Linear velocity of the centre of mass and (optionally) angular
        velocity, both in world coordinates."""
        self._velocity = as_vector3(velocity, "RigidBody velocity")
        if angular_velocity is not None:
            self.set_angular_velocity(angular_velocity)

    def get_velocity(self) -> np.ndarray:
        """Linear velocity of the centre of mass (world)."""
        return self._velocity.copy()

    def set_angular_velocity(self, angular_velocity: ArrayLike) -> None:
        """Angular velocity in world coordinates."""
        self._angular_velocity = as_vector3(angular_velocity, "RigidBody angular_velocity")

    def get_angular_velocity(self) -> np.ndarray:
        """Angular velocity (world)."""
        return self._angular_velocity.copy()

    # -- mechanics -------------------------------------------------------------
    def kinetic_energy(self, velocity: Symbolic, omega_body: Symbolic) -> Symbolic:
        """m |v|^2 / 2 + omega^T J omega / 2 (body-frame omega)."""
        J = ca.DM(self.inertia)
        return 0.5 * self.mass * ca.dot(velocity, velocity) \
            + 0.5 * ca.dot(omega_body, ca.mtimes(J, omega_body))

    def newton_euler_residual(self, rates: Sequence[Symbolic], state: Sequence[Symbolic],
                              force: Symbolic, torque: Symbolic) -> Symbolic:
        """The 13 residual rows of the body (module docstring).

        ``rates`` and ``state`` are (position, orientation, velocity,
        angular_velocity) tuples of CasADi columns (``rates`` their time
        derivatives); ``force`` and ``torque`` are world-frame totals about the
        centre of mass.
        """
        pdot, qdot, vdot, wdot = rates
        p, q, v, w = state
        J = ca.DM(self.inertia)
        R = rotation_matrix(q)
        return ca.vertcat(
            pdot - v,
            qdot - quaternion_rate(q, w),
            self.mass * vdot - force,
            ca.mtimes(J, wdot) + ca.cross(w, ca.mtimes(J, w)) - ca.mtimes(R.T, torque))

    def __repr__(self):
        return f"RigidBody({self.name!r}, mass={self.mass!r}, " \
               f"position={self._position.tolist()}, orientation={self._orientation.tolist()})"
