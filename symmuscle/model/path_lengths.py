"""Path lengths as functions of the coordinates, and the Gauss-Seidel sweeps
a path over several surfaces needs within given coordinate bounds.

:func:`path_length_function` gives a CasADi function of a model's
independent coordinate values (coupled coordinates follow their couplers)
to the lengths of its path springs, without building the model's DAE.

A segment that several wrap surfaces select is solved by
``multi_wrap_sweeps`` Gauss-Seidel sweeps (:mod:`symmuscle.model.paths`);
each sweep is part of the path's expression and of all its derivatives.
Where, within the coordinates a problem allows, the surfaces never wrap the
same segment together, the first pass already gives the length and further
sweeps change nothing but the cost.  :func:`fit_multi_wrap_sweeps` measures,
at sampled poses within the bounds, how many sweeps each such path needs to
reproduce the length of its full count, and sets that count (plus a margin)
on the path.  It is a measurement at samples, not a proof: poses outside the
bounds, or between samples, may need more; the count it sets is returned
and documented on the path.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .paths import MultiPointSpring, moment_arms as path_moment_arms

if TYPE_CHECKING:
    from .mech_model import MechModel


def _path_kinematics(model: MechModel):
    """``(builder, coordinate names, q)``: the model's kinematics without its
    DAE, and its independent coordinates and their symbols (a coupled
    coordinate's value is an expression of the others)."""
    from .residual import _Builder

    builder = _Builder(model)
    builder.kinematics()
    names, symbols = [], []
    for coordinate in model.coordinates():
        value = builder.coordinate_value(coordinate)
        if value.is_symbolic() and not any(ca.is_equal(value, s) for s in symbols):
            names.append(coordinate.name)
            symbols.append(value)
    return builder, names, ca.vertcat(*symbols)


def _length_function(builder, q, paths, moment_arms=False) -> ca.Function:
    lengths = ca.vertcat(*(ca.SX(s.path_length(builder)) for s in paths))
    outputs = [lengths] + ([path_moment_arms(lengths, q)] if moment_arms else [])
    return ca.Function("path_lengths", [q], outputs, ["q"],
                       ["lengths", "moment_arms"][:len(outputs)])


def path_length_function(model: MechModel, springs: Iterable[MultiPointSpring] | None = None,
                         moment_arms: bool = False) -> tuple[ca.Function, list[str]]:
    """``(f, names)``: ``f(q) -> lengths`` (and ``-dl/dq``, one row per spring,
    with ``moment_arms``), the lengths of ``springs`` (default: every path
    spring of ``model``) as one CasADi function of the independent coordinate
    values ``q``, whose names ``names`` gives in order."""
    springs = list(model.axial_springs() if springs is None else springs)
    paths = [s for s in springs if hasattr(s, "path_length")]
    if len(paths) != len(springs):
        names = [getattr(s, "name", repr(s)) for s in springs if not hasattr(s, "path_length")]
        raise ValueError(f"springs must be path springs of model {model.name!r}; these are "
                         f"not: {names}")
    builder, names, q = _path_kinematics(model)
    return _length_function(builder, q, paths, moment_arms), names


def _shared_segment_paths(model) -> list[MultiPointSpring]:
    """Paths with at least two active wrap surfaces (only these sweep)."""
    return [s for s in model.axial_springs() if isinstance(s, MultiPointSpring)
            and sum(w.surface.active for w in s.wraps) >= 2]


def _sample_poses(names, bounds, samples, seed):
    """Uniform samples in the box, its centre and (up to 8 coordinates) its corners."""
    low = np.array([bounds[n][0] for n in names], dtype=float)
    high = np.array([bounds[n][1] for n in names], dtype=float)
    rng = np.random.default_rng(seed)
    poses = [low + (high - low) * rng.random((samples, len(names))), [(low + high) / 2]]
    if len(names) <= 8:
        corners = np.array(np.meshgrid(*zip(low, high), indexing="ij")).reshape(len(names), -1)
        poses.append(corners.T)
    return np.vstack(poses)


def fit_multi_wrap_sweeps(model: MechModel, bounds: Mapping[str, tuple[float, float]] | None = None,
                          samples: int = 400, tolerance: float = 1e-12, margin: int = 1,
                          seed: int = 0) -> dict[str, dict]:
    """Set ``multi_wrap_sweeps`` of each path with two or more wrap surfaces to
    the fewest sweeps that reproduce its length with the current count to
    ``tolerance`` (m) at ``samples`` random poses within ``bounds`` (plus the
    box's centre and corners), plus ``margin``; never more than the current
    count.

    ``bounds`` maps coordinate names to ``(lower, upper)`` (radians or
    metres); a coordinate not named keeps its range (it must be finite).
    Returns ``{path: {"sweeps": set, "needed": fewest, "was": before,
    "largest_change_m": of the fewest}}``.  See the module for what the
    sampling does and does not guarantee."""
    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples!r}")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be positive and finite, got {tolerance!r}")
    if not (isinstance(margin, int) and margin >= 0):
        raise ValueError(f"margin must be a non-negative integer, got {margin!r}")
    paths = _shared_segment_paths(model)
    if not paths:
        return {}
    full = {p.name: p.multi_wrap_sweeps for p in paths}
    builder, names, q = _path_kinematics(model)       # one kinematics for every count
    reference_function = _length_function(builder, q, paths)
    box = _bounds_of(model, names, bounds or {})
    poses = _sample_poses(names, box, samples, seed).T
    reference = np.asarray(reference_function.map(poses.shape[1])(poses))
    needed, changes = {}, {}
    try:
        for count in range(max(full.values()) + 1):
            open_paths = [p for p in paths if p.name not in needed]
            if not open_paths:
                break
            for p in open_paths:
                p.multi_wrap_sweeps = min(count, full[p.name])
            lengths = np.asarray(_length_function(builder, q, open_paths)
                                 .map(poses.shape[1])(poses))
            for row, p in enumerate(open_paths):
                change = np.max(np.abs(lengths[row] - reference[paths.index(p)]))
                if change <= tolerance or count >= full[p.name]:
                    needed[p.name], changes[p.name] = min(count, full[p.name]), float(change)
    finally:
        for p in paths:
            p.multi_wrap_sweeps = full[p.name]
    report = {}
    for p in paths:
        sweeps = min(needed[p.name] + margin, full[p.name])
        p.multi_wrap_sweeps = sweeps
        report[p.name] = {"sweeps": sweeps, "needed": needed[p.name], "was": full[p.name],
                          "largest_change_m": changes[p.name]}
    return report


def _bounds_of(model, names, bounds):
    known = set(names)
    unknown = sorted(set(bounds) - known)
    if unknown:
        raise ValueError(f"bounds names coordinates that no path depends on or that model "
                         f"{model.name!r} does not have: {unknown}; coordinates: {names}")
    box = {}
    for coordinate in model.coordinates():
        if coordinate.name not in known:
            continue
        low, high = bounds.get(coordinate.name, coordinate.range)
        if not (np.isfinite(low) and np.isfinite(high) and low <= high):
            raise ValueError(f"bounds of {coordinate.name!r} must be finite with lower <= "
                             f"upper, got ({low!r}, {high!r})")
        box[coordinate.name] = (float(low), float(high))
    return box
