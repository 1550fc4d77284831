"""Functions of time through tabulated samples, splined as OpenSim's ExternalForce does.

OpenSim's ``ExternalForce`` turns each column of its data table into a
function of time by the number ``n`` of samples: a constant for ``n = 1``, a
piecewise linear function for ``n = 2`` or ``3``, and else a ``GCVSpline`` of
degree 3 with zero error variance, which is the interpolating natural cubic
spline: piecewise cubic through every sample, twice continuously
differentiable, with zero second derivative at the first and last samples.
Beyond the table each function continues as the straight line of its end
(the natural spline's and the piecewise linear function's extension).

:class:`TabulatedFunction` holds the pieces of all columns of one table;
``evaluate(t)`` gives numbers (``ValueError`` for times outside the table)
and ``symbolic(t)`` a CasADi expression of a (scalar, SX or MX) time: one call
of a never-inlined function that finds the piece (``casadi.low``) and
evaluates its polynomial, so the expression's size does not grow with the
table, and its derivatives by time are the pieces' derivatives.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

#: Relative slack of the time-range check (times written with 16 digits).
TIME_SLACK = 1e-12


def times_within(times: ArrayLike, first: float, last: float, what: str,
                 range_name: str) -> np.ndarray:
    """``times`` as a flat array; ``ValueError`` (``"{what} must lie within
    {range_name} [first, last]"``) if any is not finite or lies outside
    ``[first, last]`` by more than :data:`TIME_SLACK` (relative)."""
    times = np.asarray(times, dtype=float).reshape(-1)
    slack = TIME_SLACK * max(1.0, abs(first), abs(last))
    if times.size and not (np.all(np.isfinite(times)) and times.min() >= first - slack
                           and times.max() <= last + slack):
        raise ValueError(f"{what} must lie within {range_name} [{first!r}, {last!r}], got "
                         f"[{np.min(times)!r}, {np.max(times)!r}]")
    return times


def natural_cubic_second_derivatives(time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The second derivatives at the samples of the interpolating natural cubic
    spline of each column of ``values`` (samples x columns): zero at both ends,
    continuity of the first derivative inside (a tridiagonal system, solved by
    elimination, all columns at once)."""
    n = time.size
    h = np.diff(time)
    second = np.zeros_like(values)
    if n < 3:
        return second
    slopes = np.diff(values, axis=0) / h[:, None]
    lower, diagonal, upper = h[:-1] / 6, (h[:-1] + h[1:]) / 3, h[1:] / 6
    rhs = slopes[1:] - slopes[:-1]
    # forward elimination, then back substitution (the system is diagonally dominant)
    diagonal, rhs = diagonal.copy(), rhs.copy()
    for i in range(1, n - 2):
        factor = lower[i] / diagonal[i - 1]
        diagonal[i] -= factor * upper[i - 1]
        rhs[i] -= factor * rhs[i - 1]
    inner = np.zeros_like(rhs)
    inner[-1] = rhs[-1] / diagonal[-1]
    for i in range(n - 4, -1, -1):
        inner[i] = (rhs[i] - upper[i] * inner[i + 1]) / diagonal[i]
    second[1:-1] = inner
    return second


class TabulatedFunction:
    """``TabulatedFunction(time, values, name="table")``: every column of
    ``values`` (samples x columns) as a function of time (module docstring).

    ``time`` must be finite and strictly increasing and ``values`` finite.
    ``kind`` is ``"constant"``, ``"linear"`` or ``"natural cubic"``;
    ``time_range`` the table's first and last time."""

    def __init__(self, time: ArrayLike, values: ArrayLike, name: str = "table"):
        time = np.asarray(time, dtype=float).reshape(-1)
        values = np.asarray(values, dtype=float)
        values = values.reshape(time.size, -1) if values.size else values.reshape(time.size, 0)
        if time.size == 0:
            raise ValueError(f"{name}: the table has no rows (times)")
        if values.shape[0] != time.size:
            raise ValueError(f"{name}: {values.shape[0]} rows of values for {time.size} times")
        if not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
            raise ValueError(f"{name}: times must be finite and strictly increasing")
        if not np.all(np.isfinite(values)):
            rows = sorted(set(np.nonzero(~np.isfinite(values))[0].tolist()))
            raise ValueError(f"{name}: values must be finite (not at rows {rows[:5]})")
        self.name, self.time, self.values = name, time, values
        self.kind = {1: "constant", 2: "linear", 3: "linear"}.get(time.size, "natural cubic")
        self.time_range = (float(time[0]), float(time[-1]))
        self._anchors, self._coefficients = self._pieces()
        self._function = None

    @property
    def columns(self) -> int:
        """The number of columns."""
        return self.values.shape[1]

    def _pieces(self):
        """Anchor times and (pieces, 4, columns) coefficients of
        ``c0 + c1 d + c2 d^2 + c3 d^3`` (``d`` = time - anchor): the left line,
        one piece per interval, the right line."""
        t, y = self.time, self.values
        zeros = np.zeros_like(y[:1])
        if t.size == 1:
            line = np.stack([y[:1], zeros, zeros, zeros], axis=1)
            return t[:1], line
        h = np.diff(t)[:, None]
        if self.kind == "linear":
            slope = np.diff(y, axis=0) / h
            inner = np.stack([y[:-1], slope, 0 * slope, 0 * slope], axis=1)
        else:
            m = natural_cubic_second_derivatives(t, y)
            slope = np.diff(y, axis=0) / h - h * (2 * m[:-1] + m[1:]) / 6
            inner = np.stack([y[:-1], slope, m[:-1] / 2, np.diff(m, axis=0) / (6 * h)], axis=1)
        first_slope = inner[0, 1]
        last = inner[-1]
        hl = h[-1]
        last_slope = last[1] + 2 * last[2] * hl + 3 * last[3] * hl ** 2
        left = np.stack([y[0], first_slope, zeros[0], zeros[0]])[None]
        right = np.stack([y[-1], last_slope, zeros[0], zeros[0]])[None]
        anchors = np.concatenate([t[:1], t[:-1], t[-1:]])
        return anchors, np.concatenate([left, inner, right])

    def check_times(self, times: ArrayLike, what: str = "times") -> np.ndarray:
        """``times`` as an array; ``ValueError`` naming ``what`` and the table's
        range if any lies outside it."""
        return times_within(times, *self.time_range, f"{self.name}: {what}",
                            "the table's time range")

    def _piece_index(self, times):
        breaks = self._breaks()
        return np.clip(np.searchsorted(breaks, times, side="right") - 1, 0,
                       len(self._anchors) - 1)

    def _breaks(self):
        """The piece boundaries for ``casadi.low``: the table's times with one
        extra time before and after (the end lines)."""
        t = self.time
        span = max(1.0, float(t[-1] - t[0]))
        return np.concatenate([[t[0] - span], t, [t[-1] + span]]) if t.size > 1 else \
            np.array([t[0] - span, t[0]])

    def evaluate(self, times: ArrayLike, derivative: int = 0) -> np.ndarray:
        """Values (``derivative`` 0), first or second time derivatives of every
        column at ``times`` inside the table: (len(times), columns)."""
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        times = self.check_times(times)
        piece = self._piece_index(times)
        d = (times - self._anchors[piece])[:, None]
        c = self._coefficients[piece]
        if derivative == 0:
            return c[:, 0] + d * (c[:, 1] + d * (c[:, 2] + d * c[:, 3]))
        if derivative == 1:
            return c[:, 1] + d * (2 * c[:, 2] + 3 * d * c[:, 3])
        return 2 * c[:, 2] + 6 * d * c[:, 3]

    def function(self) -> ca.Function:
        """The CasADi function ``t -> all columns`` (built once, never inlined)."""
        if self._function is None:
            t = ca.MX.sym("t")
            breaks = self._breaks()
            # piece k covers [breaks[k], breaks[k + 1]); low() clamps to the pieces
            piece = ca.low(ca.DM(breaks), t)
            n_pieces = len(self._anchors)
            anchors = ca.MX(ca.DM(self._anchors))
            d = t - anchors[piece]
            table = [ca.MX(ca.DM(self._coefficients[:, k, :].reshape(n_pieces, -1)))
                     for k in range(4)]
            rows = [ca.vertcat(*[c[piece, j] for j in range(self.columns)]) for c in table]
            value = rows[0] + d * (rows[1] + d * (rows[2] + d * rows[3]))
            self._function = ca.Function(self.name, [t], [value], ["t"], ["values"],
                                         {"never_inline": True})
        return self._function

    def symbolic(self, t: float | ca.SX | ca.MX) -> ca.DM | ca.SX | ca.MX:
        """All columns at the (scalar, symbolic or numeric) time ``t``."""
        return self.function()(t)

    def __repr__(self):
        return (f"TabulatedFunction({self.name!r}, {self.columns} columns, "
                f"{self.time.size} times in [{self.time_range[0]!r}, {self.time_range[1]!r}], "
                f"{self.kind})")
