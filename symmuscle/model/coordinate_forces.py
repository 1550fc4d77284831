"""Forces on joint coordinates: :class:`CoordinateLimitForce`.

As in OpenSim, a coordinate's ``range`` puts no force in the dynamics; a
``CoordinateLimitForce`` does (OpenSim's CoordinateLimitForce, in SI units).
Beyond a limit the coordinate meets a spring of stiffness ``stiffness`` (N m/rad
or N/m) that engages smoothly over ``transition``: with ``d`` the distance past
the limit, the spring force is ``stiffness * s(d)`` with

    s(d) = 0                     (d <= 0)
    s(d) = d^2 / (2 transition)  (0 < d < transition)
    s(d) = d - transition / 2    (d >= transition),

continuously differentiable, zero inside the range, and the gradient of the
potential ``stiffness * S(d)`` (``S' = s``), which the model's
``potential_energy`` includes.  A damping ``damping * w(d) * speed`` opposes
the motion past a limit, ``w`` rising smoothly (``3x^2 - 2x^3``,
``x = d / transition``) from 0 at the limit to 1 at ``transition`` past it.
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import Value
from .coordinates import Coordinate
from .points import checked_number, positive_number


def _ramp(d, transition):
    """s(d) of the module docstring."""
    return ca.if_else(d <= 0, 0, ca.if_else(d < transition, d * d / (2 * transition),
                                            d - transition / 2))


def _ramp_integral(d, transition):
    """S(d) = integral of s from 0 to d."""
    return ca.if_else(d <= 0, 0, ca.if_else(
        d < transition, d ** 3 / (6 * transition),
        d * d / 2 - transition * d / 2 + transition ** 2 / 6))


def _engagement(d, transition):
    x = ca.fmin(ca.fmax(d / transition, 0), 1)
    return x * x * (3 - 2 * x)


class CoordinateLimitForce:
    """``CoordinateLimitForce(coordinate, stiffness, damping=0, transition=0.05,
    lower=None, upper=None, name=None)``: springs past the coordinate's limits
    (by default its ``range``; an infinite limit has no spring)."""

    def __init__(self, coordinate, stiffness, damping=0.0, transition=0.05, lower=None,
                 upper=None, name=None):
        if not isinstance(coordinate, Coordinate):
            raise ValueError(f"CoordinateLimitForce needs a Coordinate, got "
                             f"{type(coordinate).__name__}")
        self.coordinate, self.name = coordinate, name
        self.stiffness = checked_number(stiffness, "CoordinateLimitForce.stiffness", 0)
        self.damping = checked_number(damping, "CoordinateLimitForce.damping", 0)
        self.transition = positive_number(transition, "CoordinateLimitForce.transition")
        low = coordinate.range[0] if lower is None else float(lower)
        high = coordinate.range[1] if upper is None else float(upper)
        if math.isnan(low) or math.isnan(high) or low > high:
            raise ValueError(f"CoordinateLimitForce limits must satisfy lower <= upper, got "
                             f"({low!r}, {high!r})")
        self.limits = (low, high)

    def _distances(self, q):
        low, high = self.limits
        return [(q - high, -1.0) if math.isfinite(high) else None,
                (low - q, 1.0) if math.isfinite(low) else None]

    def generalized_force(self, q: Value, u: Value) -> Value:
        """The force on the coordinate (positive along it) at value ``q``, speed ``u``."""
        total = 0
        for entry in self._distances(q):
            if entry is None:
                continue
            d, direction = entry
            total += direction * self.stiffness * _ramp(d, self.transition) \
                - self.damping * _engagement(d, self.transition) * u
        return total

    def potential_energy(self, q: Value) -> Value:
        """Elastic energy of the limit springs."""
        total = 0
        for entry in self._distances(q):
            if entry is not None:
                total += self.stiffness * _ramp_integral(entry[0], self.transition)
        return total

    def __repr__(self):
        return f"CoordinateLimitForce({self.name!r}, {self.coordinate.name!r}, " \
               f"limits={list(self.limits)}, stiffness={self.stiffness!r})"
