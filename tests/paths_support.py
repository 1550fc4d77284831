"""Hand-built kinematics for path tests: a chain of hinges with symbolic angles.

Implements the kinematics protocol of :mod:`symmuscle.model.paths` without the
model's joints: ``frame_pose(frame)``, ``coordinate_value(coordinate)`` and
``point_position(point)``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class Coordinate:
    """Stand-in for a model coordinate: a name and a range."""

    def __init__(self, name, range=(-10.0, 10.0)):
        self.name = name
        self.range = tuple(range)

    def __repr__(self):
        return f"Coordinate({self.name!r})"


class Frame:
    def __init__(self, name):
        self.name = name

    def __repr__(self):
        return f"Frame({self.name!r})"


def rotation_about(axis, angle):
    """Rodrigues rotation (3x3 SX) about a unit ``axis`` by ``angle``."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    K = ca.DM([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return ca.DM.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


class HingeChain:
    """Frames that rotate about fixed axes, each hinge at ``location`` in its
    parent frame (``None`` = ground); one coordinate per hinge."""

    def __init__(self, sym=ca.SX):
        self.sym = sym
        self.coordinates = []
        self.q = sym.zeros(0)
        self._hinges = {}
        self._points = {}

    def add_hinge(self, name, parent=None, location=(0, 0, 0), axis=(0, 0, 1),
                  range=(-10.0, 10.0)):
        frame = Frame(name)
        coordinate = Coordinate(f"{name}_angle", range)
        symbol = self.sym.sym(coordinate.name)
        self.coordinates.append(coordinate)
        self.q = ca.vertcat(self.q, symbol)
        self._hinges[id(frame)] = (parent, np.asarray(location, float), axis, symbol)
        self._hinges[id(coordinate)] = symbol
        return frame, coordinate

    def frame_pose(self, frame):
        if frame is None:
            return self.sym.zeros(3), self.sym.eye(3)
        parent, location, axis, angle = self._hinges[id(frame)]
        p_parent, R_parent = self.frame_pose(parent)
        return p_parent + R_parent @ ca.DM(location), R_parent @ rotation_about(axis, angle)

    def coordinate_value(self, coordinate):
        return self._hinges[id(coordinate)]

    def set_point_position(self, point, position):
        self._points[id(point)] = position

    def point_position(self, point):
        return self._points[id(point)]

    def function(self, expression):
        """``f(q) -> value`` as a NumPy-returning callable."""
        f = ca.Function("f", [self.q], [expression])
        return lambda q: np.array(f(np.atleast_1d(np.asarray(q, float)))).squeeze()


def central_difference(f, q, h=1e-6):
    """Gradient of a scalar f at q by central differences."""
    q = np.asarray(q, dtype=float)
    g = np.zeros_like(q)
    for k in range(q.size):
        e = np.zeros_like(q)
        e[k] = h
        g[k] = (f(q + e) - f(q - e)) / (2 * h)
    return g


def coordinate_state(dae, values, speeds):
    """A state vector of ``dae`` with the coordinates at ``values`` and ``speeds``
    (dicts by coordinate name) and every other state 0."""
    x = np.zeros(dae.states.size)
    for name, value in values.items():
        x[dae.states.slice(name, "value")] = value
        x[dae.states.slice(name, "speed")] = speeds[name]
    return x
