"""Goals: the terms of the objective.

A goal turns a transcribed trajectory into a scalar cost.  Integral goals
use the transcription's own quadrature weights, so that ``integral(f dt)``
is computed with the same accuracy as the dynamics.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from symmuscle.evaluation import Symbolic, Value

if TYPE_CHECKING:
    from .problem import Trajectory


class Goal:
    """Base class. ``weight`` multiplies the goal's value in the objective."""

    name = "goal"

    def __init__(self, weight=1.0, name=None):
        if not np.isfinite(weight) or weight < 0:
            raise ValueError(f"goal weight must be in [0, inf), got {weight!r}")
        self.weight = float(weight)
        if name is not None:
            self.name = name

    def value(self, trajectory: Trajectory) -> Value:
        """The goal's unweighted value as an expression of the decision variables."""
        raise NotImplementedError

    def structure_key(self) -> Hashable:
        """What the goal's expression depends on besides NLP parameters (a
        change means the NLP must be built again)."""
        return (self.weight,)


class FinalTime(Goal):
    """The duration of the motion, ``t_f - t_0``."""

    name = "final_time"

    def value(self, trajectory: Trajectory) -> Value:
        """The duration (a number, or an expression of the free final time)."""
        return trajectory.duration


class Integral(Goal):
    """``integral of integrand(point) dt`` over the horizon, divided by the
    duration when ``average`` (a mean instead of a sum)."""

    name = "integral"

    def __init__(self, integrand, weight=1.0, name=None, average=False):
        super().__init__(weight, name)
        self.integrand = integrand
        self.average = average

    def value(self, trajectory: Trajectory) -> Value:
        """The quadrature of the integrand over the trajectory's points."""
        total = 0
        for point in trajectory.quadrature_points():
            total = total + point.weight * self.integrand(trajectory.at(point))
        return total / trajectory.duration if self.average else total


class Effort(Integral):
    """Sum over controls of the integral of u^2 (Moco's MocoControlGoal)."""

    name = "effort"

    def __init__(self, controls=None, weight=1.0, name=None):
        self.controls = controls
        super().__init__(self._integrand, weight, name)

    def _integrand(self, values):
        names = self.controls if self.controls is not None else values.dae.input_names
        return sum(values[name] ** 2 for name in names)


class Tracking(Integral):
    """Integral of ``(y(t) - y_ref(t))^2`` for a state, control or output ``y``
    against reference samples (linear interpolation between samples; the
    reference is held constant outside them).  With ``average`` (default),
    divided by the duration: a mean squared error.

    The sample values enter the NLP as parameters: :meth:`set_reference` with
    the same times changes them without rebuilding the problem."""

    name = "tracking"

    def __init__(self, variable, times, values, weight=1.0, name=None, average=True):
        self.variable = variable
        self.set_reference(times, values)
        super().__init__(self._integrand, weight, name or f"track_{variable}", average)
        self._reference_symbol = None

    def set_reference(self, times: ArrayLike, values: ArrayLike) -> None:
        """New reference samples (strictly increasing ``times``, finite ``values``)."""
        times = np.asarray(times, dtype=float).reshape(-1)
        values = np.asarray(values, dtype=float).reshape(-1)
        if times.size != values.size or times.size < 2:
            raise ValueError("tracking needs matching times and values, at least 2 samples")
        if np.any(np.diff(times) <= 0):
            raise ValueError("tracking times must be strictly increasing")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"tracking values for {self.variable!r} must be finite")
        self.times, self.values = times, values

    def structure_key(self) -> Hashable:
        """Weight, averaging, the tracked variable and the sample times."""
        return (self.weight, self.average, self.variable, self.times.tobytes())

    def reference(self, t: Value, values: ArrayLike | Symbolic | None = None) -> Value:
        """The interpolated reference at time ``t`` (number, SX or MX);
        ``values`` (default the samples) may be a symbol of their size."""
        values = self.values if values is None else values
        if isinstance(t, (ca.SX, ca.MX)):
            return _interpolate_symbolic(t, self.times, values)
        k = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0,
                        len(self.times) - 2))
        share = float(np.clip((t - self.times[k]) / (self.times[k + 1] - self.times[k]), 0, 1))
        return (1 - share) * values[k] + share * values[k + 1]

    def value(self, trajectory: Trajectory) -> Value:
        """The tracking integral, with the reference samples as NLP parameters."""
        self._reference_symbol = trajectory.parameter(f"reference_{self.name}",
                                                      lambda: self.values)
        return super().value(trajectory)

    def _integrand(self, values):
        reference = self.reference(values.t, self._reference_symbol)
        return (values[self.variable] - reference) ** 2


def _interpolate_symbolic(t, times, values):
    """Piecewise-linear interpolation of samples at a symbolic time (constant
    outside the samples); ``values`` numbers or a symbol of their size."""
    result = values[0] + 0 * t
    for k in range(len(times) - 1):
        slope = (values[k + 1] - values[k]) / (times[k + 1] - times[k])
        segment = values[k] + slope * (t - times[k])
        result = ca.if_else(t >= times[k], segment, result)
    return ca.if_else(t >= times[-1], values[-1], result)


class Endpoint(Goal):
    """``function(values)`` at the initial (``at='initial'``) or final point."""

    name = "endpoint"

    def __init__(self, function, at="initial", weight=1.0, name=None):
        if at not in ("initial", "final"):
            raise ValueError(f"at must be 'initial' or 'final', got {at!r}")
        super().__init__(weight, name)
        self.function, self.at = function, at

    def value(self, trajectory: Trajectory) -> Value:
        """``function`` of the values at the initial or final point."""
        return self.function(trajectory.initial() if self.at == "initial" else trajectory.final())


class StateRateEffort(Integral):
    """Integral of ``sum_i c_i (dx_i/dt)^2`` over named states ``x_i``: a
    list of names (factors 1) or ``{name: factor c_i}``.  With the speeds,
    Moco's ``minimize_implicit_multibody_accelerations``; with normalized
    tendon forces, its ``minimize_implicit_auxiliary_derivatives``."""

    name = "state_rate_effort"

    def __init__(self, states, weight=1.0, name=None):
        factors = dict(states) if isinstance(states, dict) else {s: 1.0 for s in states}
        for state, factor in factors.items():
            if not (math.isfinite(factor) and factor >= 0):
                raise ValueError(f"factor of {state!r} must be in [0, inf), got {factor!r}")
        self.factors = factors
        super().__init__(self._integrand, weight, name)

    def _integrand(self, values):
        return sum(factor * values.derivative(state) ** 2
                   for state, factor in self.factors.items())

    def structure_key(self) -> Hashable:
        """The weight and the states' factors."""
        return (self.weight, tuple(sorted(self.factors.items())))
