"""Prescribed kinematics as MocoInverse builds them from a table.

MocoInverse (OpenSim 4.6) reads the coordinate values of a kinematics table,
optionally low-pass filters them (``TabOpLowPassFilter``), and prescribes
each coordinate by a ``PositionMotion``: a ``GCVSpline`` of degree 5 with
zero error variance through the samples, whose first and second derivatives
are the coordinate's speed and acceleration (the table's speeds are not
used).  This module does the same:

* :func:`lowpass_filter`: OpenSim's filter: the samples padded by odd
  reflection about each end (half their number on each side), a 3rd-order
  Butterworth IIR run forwards and backwards (so without phase lag), then
  trimmed back to the original times; uniform sampling is required;
* :class:`QuinticSpline`: the interpolating natural spline of degree 5 (the
  smoothing spline of GCVSPL with zero smoothing): the interpolant that
  minimizes the integral of the squared third derivative, piecewise quintic
  and four times continuously differentiable, with vanishing 3rd and 4th
  derivatives at the end samples (a quadratic beyond them);
* :class:`PrescribedKinematics`: one spline per coordinate, evaluated as
  values, speeds and accelerations at any times inside the table.

Checked against OpenSim by ``tools/opensim_prescribed_kinematics.py``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from symmuscle.model.tabulated import times_within

#: The order of the spline's natural end conditions: derivatives 3 and 4 vanish.
HALF_ORDER = 3


def _uniform_step(time: np.ndarray, what: str) -> float:
    steps = np.diff(time)
    if np.any(steps <= 0):
        raise ValueError(f"{what}: times must increase strictly")
    if np.ptp(steps) > 1e-9 * max(1.0, float(np.max(np.abs(time)))):
        raise ValueError(f"{what}: the low-pass filter needs uniformly sampled times "
                         f"(steps from {steps.min()!r} to {steps.max()!r})")
    return float(np.mean(steps))


def _butterworth3(step: float, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of OpenSim's 3rd-order Butterworth low-pass
    (bilinear transform with frequency warping); a cutoff at or above half
    the sampling frequency is lowered to 0.49 of it, as OpenSim does."""
    cutoff = min(cutoff, 0.49 / step)
    w = math.tan(math.pi * cutoff * step)
    denominator = (w + 1) * (w * w + w + 1)
    numerator = np.array([1.0, 3.0, 3.0, 1.0]) * w ** 3 / denominator
    feedback = np.array([1.0, (3 * w ** 3 + 2 * w ** 2 - 2 * w - 3) / denominator,
                         (3 * w ** 3 - 2 * w ** 2 - 2 * w + 3) / denominator,
                         (w - 1) * (w * w - w + 1) / denominator])
    return numerator, feedback


def _filter_pass(signal: np.ndarray, numerator: np.ndarray, feedback: np.ndarray) -> np.ndarray:
    """One causal pass; the first three samples are copied unfiltered."""
    out = signal.copy()
    for i in range(3, len(signal)):
        out[i] = numerator @ signal[i - 3:i + 1][::-1] - feedback[1:] @ out[i - 3:i][::-1]
    return out


def _odd_padding(signal: np.ndarray, pad: int) -> np.ndarray:
    """The signal with ``pad`` samples before and after, reflected through its ends."""
    before = 2 * signal[0] - signal[pad:0:-1]
    after = 2 * signal[-1] - signal[-2:-2 - pad:-1]
    return np.concatenate([before, signal, after])


def lowpass_filter(time: ArrayLike, values: ArrayLike, cutoff: float) -> np.ndarray:
    """``values`` (samples x columns, or one column) filtered as OpenSim's
    ``TabOpLowPassFilter(cutoff)`` does (module docstring): same shape."""
    time = np.asarray(time, dtype=float).reshape(-1)
    values = np.asarray(values, dtype=float)
    cutoff = float(cutoff)
    if not (cutoff > 0 and math.isfinite(cutoff)):
        raise ValueError(f"cutoff must be a frequency in (0, inf) Hz, got {cutoff!r}")
    if values.shape[0] != time.size:
        raise ValueError(f"values have {values.shape[0]} rows for {time.size} times")
    if time.size < 4:
        raise ValueError(f"the low-pass filter needs at least 4 samples, got {time.size}")
    step = _uniform_step(time, "lowpass_filter")
    numerator, feedback = _butterworth3(step, cutoff)
    pad = time.size // 2
    columns = values.reshape(time.size, -1)
    out = np.empty_like(columns)
    for j in range(columns.shape[1]):
        padded = _odd_padding(columns[:, j], pad)
        forward = _filter_pass(padded, numerator, feedback)
        both = _filter_pass(forward[::-1], numerator, feedback)[::-1]
        out[:, j] = both[pad:pad + time.size]
    return out.reshape(values.shape)


class QuinticSpline:
    """The interpolating natural quintic spline through ``(x, y)`` (module
    docstring): ``spline(x, derivative=0)`` for derivative 0, 1 or 2.

    Written as ``s(x) = sum_j c_j |x - x_j|^5 + a_0 + a_1 x + a_2 x^2`` with
    ``sum_j c_j x_j^k = 0`` for k = 0, 1, 2 (the representation of natural
    splines of half order 3), on x scaled to [0, 1]."""

    def __init__(self, x: ArrayLike, y: ArrayLike):
        x = np.asarray(x, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
        if x.size != y.size:
            raise ValueError(f"x has {x.size} samples and y {y.size}")
        if x.size < HALF_ORDER:
            raise ValueError(f"a quintic spline needs at least {HALF_ORDER} samples, "
                             f"got {x.size}")
        if np.any(np.diff(x) <= 0) or not np.all(np.isfinite(x)) or \
                not np.all(np.isfinite(y)):
            raise ValueError("spline samples must be finite with strictly increasing x")
        self.x, self.y = x, y
        self._origin, self._scale = x[0], x[-1] - x[0]
        u = self._scaled(x)
        n = x.size
        system = np.zeros((n + HALF_ORDER, n + HALF_ORDER))
        system[:n, :n] = np.abs(u[:, None] - u[None, :]) ** 5
        powers = u[:, None] ** np.arange(HALF_ORDER)[None, :]
        system[:n, n:] = powers
        system[n:, :n] = powers.T
        coefficients = np.linalg.solve(system, np.concatenate([y, np.zeros(HALF_ORDER)]))
        self._c, self._a = coefficients[:n], coefficients[n:]
        self._u = u

    def _scaled(self, x):
        return (np.asarray(x, dtype=float) - self._origin) / self._scale

    def __call__(self, x: ArrayLike, derivative: int = 0) -> np.ndarray:
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        u = np.atleast_1d(self._scaled(x))
        d = u[:, None] - self._u[None, :]
        if derivative == 0:
            kernel = np.abs(d) ** 5
            polynomial = self._a[0] + self._a[1] * u + self._a[2] * u ** 2
        elif derivative == 1:
            kernel = 5 * d * np.abs(d) ** 3
            polynomial = self._a[1] + 2 * self._a[2] * u
        else:
            kernel = 20 * np.abs(d) ** 3
            polynomial = 2 * self._a[2] + 0 * u
        value = (kernel @ self._c + polynomial) / self._scale ** derivative
        return value.reshape(np.shape(x))


class PrescribedKinematics:
    """Coordinates prescribed by splines through tabulated values.

    ``PrescribedKinematics(time, {coordinate: values}, lowpass_cutoff=None)``
    (``values`` in rad or m; the filter, when a cutoff in Hz is given, as
    :func:`lowpass_filter`); :meth:`from_table` reads a ``.sto``/``.mot``.
    :meth:`evaluate` gives values, speeds and accelerations."""

    def __init__(self, time: ArrayLike, values: Mapping[str, ArrayLike],
                 lowpass_cutoff: float | None = None):
        time = np.asarray(time, dtype=float).reshape(-1)
        if not values:
            raise ValueError("kinematics: no coordinate values given")
        names = list(values)
        table = np.column_stack([np.asarray(values[n], dtype=float).reshape(-1) for n in names]) \
            if all(np.size(values[n]) == time.size for n in names) else None
        if table is None:
            sizes = {n: int(np.size(values[n])) for n in names}
            raise ValueError(f"kinematics: {time.size} times but value counts {sizes}")
        if lowpass_cutoff is not None:
            table = lowpass_filter(time, table, lowpass_cutoff)
        self.time, self.names, self.lowpass_cutoff = time, names, lowpass_cutoff
        self.samples = {n: table[:, i] for i, n in enumerate(names)}
        self.splines = {n: QuinticSpline(time, table[:, i]) for i, n in enumerate(names)}

    @classmethod
    def from_table(cls, path: str | os.PathLike, coordinates: Iterable[str] | None = None,
                   lowpass_cutoff: float | None = None) -> PrescribedKinematics:
        """The coordinate values (``/jointset/J/C/value``, ``C.value`` or plain
        ``C`` columns; degrees converted) of a ``.sto``/``.mot`` file; other
        columns are ignored.  ``coordinates``: the names to read (all value
        columns when None); ``ValueError`` naming any the file lacks."""
        from symmuscle.opensim_io import read_tracking_reference

        wanted = None if coordinates is None else list(coordinates)
        time, columns = read_tracking_reference(path, coordinates=wanted)
        values = {name[:-len(".value")]: v for name, v in columns.items()
                  if name.endswith(".value")}
        if wanted is not None:
            missing = [c for c in wanted if c not in values]
            if missing:
                raise ValueError(f"kinematics: {os.fspath(path)} has no values of the "
                                 f"coordinates {missing} (columns: {list(columns)})")
            values = {c: values[c] for c in wanted}
        return cls(time, values, lowpass_cutoff)

    def check_times(self, times: ArrayLike, what: str = "times") -> np.ndarray:
        """``times`` as an array, ``ValueError`` naming ``what`` if any is not
        finite or lies outside the table's time range."""
        return times_within(times, float(self.time[0]), float(self.time[-1]), what,
                            "the kinematics' time range")

    def evaluate(self, times: ArrayLike, names: Iterable[str] | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qdot, qddot)``, each (len(times), len(names)), of the
        coordinates ``names`` (all, in table order, when None)."""
        times = self.check_times(times)
        names = self.names if names is None else list(names)
        missing = [n for n in names if n not in self.splines]
        if missing:
            raise ValueError(f"kinematics has no coordinates {missing}; it has {self.names}")
        return tuple(np.column_stack([self.splines[n](times, k) for n in names])
                     for k in range(3))
