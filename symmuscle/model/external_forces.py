"""Forces and torques on a rigid body given as functions of time: measured loads.

:class:`ExternalForce` is OpenSim's ExternalForce (ground reaction forces of
gait data): a force vector, optionally its point of application, and
optionally a torque, each tabulated against time and splined as OpenSim does
(:class:`~symmuscle.model.tabulated.TabulatedFunction`), applied to one body.

Frames: the force and the torque are expressed in the axes of
``force_frame``, the point in ``point_frame``; each frame is ``None``
(ground, the default), a :class:`~symmuscle.model.RigidBody` (its frame: origin
at the mass centre, the body's axes), or any frame fixed in a body with
attributes ``body`` (a RigidBody or ``None`` for ground), ``rotation`` (3x3,
columns = the frame's axes in the body's axes) and ``translation`` (its
origin in the body frame), such as
:meth:`OsimFrames.resolve <symmuscle.opensim_io.OsimFrames.resolve>`'s
frames of OpenSim bodies, whose origins are not their mass centres.  The
body the load acts on may be given as such a frame too: without a point the
force acts at that frame's origin (OpenSim: the body's origin).

With ``f`` the force, ``p`` the point and ``tau`` the torque, all in ground,
the body gets the force ``f`` at its mass centre and the torque
``(p - c) x f + tau`` about it (``c`` its mass centre): a point force plus a
free torque, as OpenSim's ``consumePointForce`` and ``consumeTorque``.

The loads are functions of the DAE's time ``t``, so they enter the model's
residual (``model.dae()``) and with it :func:`~symmuscle.simulation.simulate`,
optimal control and :class:`ocp.inverse.MuscleRedundancyProblem`.  Outside
the table's time range the functions continue as straight lines;
:meth:`ExternalForce.check_times` rejects such times where a caller knows
them (the inverse problem checks its time range).  Outputs ``NAME.force``,
``NAME.point`` and ``NAME.torque`` (all in ground; the point is the body
frame's origin when none is given).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .components import ComponentGroup
from .rigid_body import RigidBody
from .tabulated import TabulatedFunction

if TYPE_CHECKING:
    from .residual import _Builder as Builder


@dataclass(frozen=True)
class BodyFrame:
    """A frame fixed in ``body`` (``None``: ground): axes ``rotation``, origin
    ``translation`` in the body frame."""

    body: RigidBody | None
    rotation: np.ndarray
    translation: np.ndarray

    @classmethod
    def of(cls, spec: object, what: str) -> BodyFrame:
        """The frame of ``spec``: ``None`` (ground), a RigidBody, or an object
        with ``body``, ``rotation`` and ``translation``."""
        if spec is None:
            return cls(None, np.eye(3), np.zeros(3))
        if isinstance(spec, RigidBody):
            return cls(spec, np.eye(3), np.zeros(3))
        try:
            body, rotation, translation = spec.body, spec.rotation, spec.translation
        except AttributeError:
            raise ValueError(f"{what} must be None (ground), a RigidBody or a frame with body, "
                             f"rotation and translation, got {type(spec).__name__}") from None
        rotation = np.asarray(rotation, dtype=float)
        translation = np.asarray(translation, dtype=float).reshape(-1)
        if body is not None and not isinstance(body, RigidBody):
            raise ValueError(f"{what}.body must be None or a RigidBody, got "
                             f"{type(body).__name__}")
        if rotation.shape != (3, 3) or translation.shape != (3,) or \
                not np.all(np.isfinite(rotation)) or not np.all(np.isfinite(translation)):
            raise ValueError(f"{what} needs a finite 3x3 rotation and a 3-vector translation")
        return cls(body, rotation, translation)

    def name(self) -> str:
        return "ground" if self.body is None else self.body.name


def _samples(values, rows: int, what: str) -> np.ndarray | None:
    if values is None:
        return None
    array = np.asarray(values, dtype=float)
    if array.ndim == 1 and array.size == 3:
        array = np.tile(array, (rows, 1))
    if array.shape != (rows, 3):
        raise ValueError(f"{what} must be (times, 3) = ({rows}, 3) samples, got shape "
                         f"{array.shape}")
    return array


class ExternalForce:
    """``ExternalForce(body, time, force=None, point=None, torque=None, *,
    force_frame=None, point_frame=None, name=None)``: the tabulated load on
    ``body`` (module docstring).

    ``time``: the table's times (strictly increasing); ``force``, ``point``,
    ``torque``: (times, 3) samples (a 3-vector: constant), at least one of
    force and torque; a point needs a force.  ``force_frame`` (force and
    torque axes) and ``point_frame`` default to ground."""

    def __init__(self, body, time: ArrayLike, force: ArrayLike | None = None,
                 point: ArrayLike | None = None, torque: ArrayLike | None = None, *,
                 force_frame=None, point_frame=None, name: str | None = None):
        self.name = name
        label = f"ExternalForce {name!r}" if name else "ExternalForce"
        self.frame = BodyFrame.of(body, f"{label}: body")
        if self.frame.body is None:
            raise ValueError(f"{label}: body must be a rigid body (a load on ground does "
                             "nothing)")
        self.body = self.frame.body
        self.force_frame = BodyFrame.of(force_frame, f"{label}: force_frame")
        self.point_frame = BodyFrame.of(point_frame, f"{label}: point_frame")
        time = np.asarray(time, dtype=float).reshape(-1)
        if force is None and torque is None:
            raise ValueError(f"{label}: give a force, a torque or both")
        if point is not None and force is None:
            raise ValueError(f"{label}: a point of application needs a force")
        blocks = {k: _samples(v, time.size, f"{label}: {k}")
                  for k, v in (("force", force), ("point", point), ("torque", torque))}
        self.parts = [k for k, v in blocks.items() if v is not None]
        self.table = TabulatedFunction(time, np.hstack([blocks[k] for k in self.parts]),
                                       name=_function_name(name))

    @property
    def time_range(self) -> tuple[float, float]:
        """The table's first and last time."""
        return self.table.time_range

    def check_times(self, times: ArrayLike, what: str = "times") -> np.ndarray:
        """``times`` as an array; ``ValueError`` if any lies outside the table."""
        return self.table.check_times(times, f"ExternalForce {self.name!r}: {what}")

    def local_values(self, t: float | ca.SX | ca.MX) -> dict:
        """``{'force', 'point', 'torque'}`` (those given) at time ``t`` (symbolic or
        a number), in their frames' axes."""
        values = self.table.symbolic(t)
        return {k: values[3 * i:3 * i + 3] for i, k in enumerate(self.parts)}

    def __repr__(self):
        return (f"ExternalForce({self.name!r} on {self.body.name!r}: {', '.join(self.parts)}; "
                f"force in {self.force_frame.name()}, point in {self.point_frame.name()}; "
                f"{self.table.time.size} times)")


def _function_name(name):
    cleaned = "".join(c if c.isalnum() else "_" for c in (name or "load"))
    return f"external_{cleaned}"


def _frame_in_ground(b: Builder, frame: BodyFrame):
    """World rotation of ``frame``'s axes and position of its origin."""
    origin, R = b.frame_pose(frame.body)
    return ca.mtimes(R, ca.DM(frame.rotation)), origin + ca.mtimes(R, ca.DM(frame.translation))


class ExternalForces(ComponentGroup):
    """The :class:`ExternalForce` loads: forces and torques on their bodies."""

    def __init__(self, loads):
        self.external = loads

    def check(self, b: Builder) -> None:
        bodies = {id(body) for body in b.model.rigid_bodies()}
        for load in self.external:
            for role, frame in (("body", load.frame), ("force_frame", load.force_frame),
                                ("point_frame", load.point_frame)):
                if frame.body is not None and id(frame.body) not in bodies:
                    raise ValueError(f"ExternalForce {load.name!r}: {role} "
                                     f"{frame.body.name!r} is not a rigid body of model "
                                     f"{b.model.name!r}")

    def forces(self, b: Builder) -> None:
        for load in self.external:
            local = load.local_values(b.t)
            R_force, _ = _frame_in_ground(b, load.force_frame)
            centre = b.frame_pose(load.body)[0]
            force = ca.mtimes(R_force, local["force"]) if "force" in local else ca.SX.zeros(3)
            if "point" in local:
                R_point, origin = _frame_in_ground(b, load.point_frame)
                point = origin + ca.mtimes(R_point, local["point"])
            else:
                point = _frame_in_ground(b, load.frame)[1]
            free_torque = ca.mtimes(R_force, local["torque"]) if "torque" in local \
                else ca.SX.zeros(3)
            b.apply_body_force(load.body, point - centre, force, free_torque)
            b.add_outputs(load, force=force, point=point, torque=free_torque)
