"""symmuscle's variable names as OpenSim component paths, and simulation
results and optimal control solutions as OpenSim ``.sto`` files
(MocoTrajectory layout), plus tracking references read from ``.sto``/``.mot``.

symmuscle's variables map to OpenSim's state and control paths as
Moco and the GUI use them (:func:`opensim_paths`): ``COORD.value`` ->
``/jointset/JOINT/COORD/value``, ``COORD.speed`` -> ``.../speed``,
``MUSCLE.activation`` -> ``/forceset/MUSCLE/activation``,
``MUSCLE.normalized_tendon_force`` -> ``/forceset/MUSCLE/normalized_tendon_force``,
controls ``MUSCLE.excitation`` and ``ACTUATOR.control`` -> ``/forceset/NAME``.
The joint of each coordinate comes from a dict ``{coordinate: joint}`` or a
model (``joints()``, each with ``name`` and ``coordinates``).
:func:`write_simulation_sto` and :func:`write_solution_sto` write simulation
results and optimal control solutions as MocoTrajectory files (states, then
controls) that ``MocoTrajectory(file)`` and ``TimeSeriesTable(file)`` read;
:func:`read_tracking_reference` reads a ``.sto``/``.mot`` (e.g. an IK result
in degrees) as times and columns named like symmuscle's variables, for
tracking goals.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Union

import numpy as np

from .storage import (_TRANSLATION_NAME, MOCO_COUNTS, RotationalSelection, _coordinate_of,
                      read_storage, write_storage)

if TYPE_CHECKING:
    from ocp.solution import Solution

    from ..model.mech_model import MechModel
    from ..simulation.results import SimulationResult

#: Coordinates' joints: ``{coordinate: joint}``, a model (``joints()``) or None.
CoordinateJoints = Union[Mapping, "MechModel", None]

__all__ = ["opensim_paths", "symmuscle_names", "write_simulation_sto", "write_solution_sto",
           "read_tracking_reference"]

_MUSCLE_STATES = ("activation", "normalized_tendon_force")
_CONTROLS = ("excitation", "control")


def _coordinate_joints(coordinates) -> dict:
    """{coordinate: joint} from a dict or a model with ``joints()``."""
    if coordinates is None:
        return {}
    if hasattr(coordinates, "joints"):
        return {c.name: joint.name for joint in coordinates.joints()
                for c in getattr(joint, "coordinates", [])}
    if isinstance(coordinates, Mapping):
        return {str(c): str(j) for c, j in coordinates.items()}
    raise ValueError("coordinates must be a dict {coordinate: joint} or a model with "
                     f"joints(), got {type(coordinates).__name__}")


def opensim_paths(names: Iterable[str], coordinates: CoordinateJoints = None,
                  muscles: Iterable[str] | None = None,
                  rename: Mapping | None = None) -> dict:
    """{symmuscle name: OpenSim path} for the ``names`` that have one.

    ``coordinates``: ``{coordinate: joint}`` or a model (``joints()``);
    ``COORD.value``/``COORD.speed`` of a listed coordinate map to
    ``/jointset/JOINT/COORD/value``/``speed``.  ``NAME.activation`` and
    ``NAME.normalized_tendon_force`` map to ``/forceset/NAME/...`` and the
    controls ``NAME.excitation``/``NAME.control`` to ``/forceset/NAME``, for
    every ``NAME`` if ``muscles`` is None, else only for those listed.
    ``rename`` (symmuscle name -> path) takes precedence.  Names without a
    mapping are left out.
    """
    joints = _coordinate_joints(coordinates)
    allowed = None if muscles is None else set(muscles)
    rename = dict(rename or {})
    result = {}
    for name in names:
        if name in rename:
            result[name] = rename[name]
            continue
        owner, dot, quantity = name.rpartition(".")
        if not dot or not owner:
            continue
        if quantity in ("value", "speed") and owner in joints:
            result[name] = f"/jointset/{joints[owner]}/{owner}/{quantity}"
        elif allowed is None or owner in allowed:
            if quantity in _MUSCLE_STATES:
                result[name] = f"/forceset/{owner}/{quantity}"
            elif quantity in _CONTROLS:
                result[name] = f"/forceset/{owner}"
    paths = list(result.values())
    repeated = sorted({p for p in paths if paths.count(p) > 1})
    if repeated:
        raise ValueError(f"several names map to the same OpenSim path {repeated}: {result}")
    return result


def symmuscle_names(labels: Iterable[str], coordinates: Iterable[str] | Mapping | None = None,
                    control: str = "excitation") -> dict:
    """{label: symmuscle name} for OpenSim labels: ``/jointset/J/C/value`` ->
    ``C.value`` (``speed`` likewise), ``/forceset/M/activation`` ->
    ``M.activation``, ``/forceset/M/normalized_tendon_force`` likewise,
    ``/forceset/M`` -> ``M.<control>``, and a plain label that is one of
    ``coordinates`` (names, a dict or a model) -> ``label.value`` (as in IK
    files).  Other labels map to themselves."""
    if coordinates is None:
        known = set()
    elif hasattr(coordinates, "coordinates"):
        known = {c.name for c in coordinates.coordinates()}
    else:
        known = set(coordinates)
    result = {}
    for label in labels:
        parts = label.split("/")
        if len(parts) == 5 and parts[1] == "jointset" and parts[4] in ("value", "speed"):
            result[label] = f"{parts[3]}.{parts[4]}"
        elif len(parts) == 4 and parts[1] == "forceset" and parts[3] in _MUSCLE_STATES:
            result[label] = f"{parts[2]}.{parts[3]}"
        elif len(parts) == 3 and parts[1] == "forceset" and parts[2]:
            result[label] = f"{parts[2]}.{control}"
        elif label in known:
            result[label] = f"{label}.value"
        else:
            result[label] = label
    return result


# ---------------------------------------------------------------------------
# Trajectories: simulation results and optimal control solutions
# ---------------------------------------------------------------------------

def _trajectory_columns(states: dict, controls: dict, coordinates, muscles, rename,
                        unmapped) -> tuple[dict, int, int]:
    """(OpenSim label -> values, number of state columns, of control columns)."""
    if unmapped not in ("drop", "keep", "error"):
        raise ValueError(f"unmapped must be 'drop', 'keep' or 'error', got {unmapped!r}")
    paths = opensim_paths(list(states) + list(controls), coordinates, muscles, rename)
    missing = [n for n in list(states) + list(controls) if n not in paths]
    if missing and unmapped == "error":
        raise ValueError(f"no OpenSim path for {missing}; give coordinates (with their "
                         "joints), muscles or rename, or unmapped='drop'/'keep'")
    columns, counts = {}, []
    for group in (states, controls):
        before = len(columns)
        for name, values in group.items():
            if name in paths:
                columns[paths[name]] = values
            elif unmapped == "keep":
                columns[name] = values
        counts.append(len(columns) - before)
    return columns, counts[0], counts[1]


def _moco_metadata(n_states, n_controls) -> dict:
    counts = dict.fromkeys(MOCO_COUNTS, 0)
    counts.update(num_states=n_states, num_controls=n_controls)
    return {k: str(counts[k]) for k in MOCO_COUNTS}


def write_simulation_sto(path: str | os.PathLike, result: SimulationResult,
                         coordinates: CoordinateJoints = None, *,
                         muscles: Iterable[str] | None = None, rename: Mapping | None = None,
                         unmapped: str = "drop", in_degrees: bool = False,
                         rotational: RotationalSelection = None) -> Path:
    """Write a :class:`~symmuscle.simulation.SimulationResult` (its states,
    then its inputs as controls) as a MocoTrajectory ``.sto`` with OpenSim
    paths (:func:`opensim_paths`).  ``unmapped``: what to do with names
    without a path: ``"drop"`` (default), ``"keep"`` (written under their
    symmuscle names, counted as states/controls) or ``"error"``."""
    states = {n: result.states[:, i] for i, n in enumerate(result.state_names)}
    controls = {n: result.inputs[:, i] for i, n in enumerate(result.input_names)}
    columns, n_states, n_controls = _trajectory_columns(states, controls, coordinates,
                                                        muscles, rename, unmapped)
    return write_storage(path, result.t, columns, in_degrees=in_degrees,
                         rotational=rotational, metadata=_moco_metadata(n_states, n_controls))


def write_solution_sto(path: str | os.PathLike, solution: Solution,
                       coordinates: CoordinateJoints = None, *,
                       muscles: Iterable[str] | None = None, rename: Mapping | None = None,
                       unmapped: str = "drop", points: str = "nodes", in_degrees: bool = False,
                       rotational: RotationalSelection = None) -> Path:
    """Write an ``ocp`` Solution (states, then controls) as a MocoTrajectory
    ``.sto`` with OpenSim paths (:func:`opensim_paths`).

    ``points``: ``"nodes"`` (default: the mesh nodes) or ``"all"`` (every
    transcription point); a variable not defined at a written point is
    ``nan`` there.  ``unmapped`` as in :func:`write_simulation_sto`."""
    if points not in ("nodes", "all"):
        raise ValueError(f"points must be 'nodes' or 'all', got {points!r}")
    keep = np.asarray(solution.is_node, dtype=bool) if points == "nodes" else \
        np.ones(len(solution.time), dtype=bool)
    time = np.asarray(solution.time, dtype=float)

    def on_points(name):
        column = np.full(len(time), np.nan)
        column[_point_indices(time, solution.time_of(name), name)] = \
            np.asarray(solution[name], dtype=float)
        return column[keep]

    dae = solution.dae
    states = {n: on_points(n) for n in dae.state_names}
    controls = {n: on_points(n) for n in dae.input_names}
    columns, n_states, n_controls = _trajectory_columns(states, controls, coordinates,
                                                        muscles, rename, unmapped)
    return write_storage(path, time[keep], columns, in_degrees=in_degrees,
                         rotational=rotational, metadata=_moco_metadata(n_states, n_controls))


def _point_indices(time: np.ndarray, times, name: str) -> np.ndarray:
    """The indices of the points of ``time`` at ``times`` (a variable's times):
    the nearest point, within a rounding tolerance, so that times computed
    differently (0.1 + 0.2 and 0.3) still meet; ``ValueError`` when a time has
    no point or two times share one."""
    times = np.asarray(times, dtype=float).reshape(-1)
    order = np.argsort(time, kind="stable")
    ordered = time[order]
    right = np.clip(np.searchsorted(ordered, times), 0, len(time) - 1)
    left = np.clip(right - 1, 0, len(time) - 1)
    nearer = np.where(np.abs(ordered[left] - times) <= np.abs(ordered[right] - times),
                      left, right)
    indices = order[nearer]
    tolerance = 1e-9 * max(1.0, float(np.max(np.abs(time), initial=0.0)))
    far = np.abs(time[indices] - times) > tolerance
    if np.any(far) or len(np.unique(indices)) != len(indices):
        what = f"time {float(times[far][0])!r} is not one of them" if np.any(far) else \
            "two of its times fall on one point (the solution's times are not unique)"
        raise ValueError(f"cannot place {name!r} on the solution's points: {what}")
    return indices


def read_tracking_reference(path: str | os.PathLike, names: Iterable[str] | None = None,
                            coordinates: Iterable[str] | Mapping | MechModel | None = None,
                            rotational: RotationalSelection = None,
                            control: str = "excitation") -> tuple[np.ndarray, dict]:
    """``(times, {symmuscle name: values})`` from a ``.sto``/``.mot`` file, for
    tracking goals.

    Labels are renamed by :func:`symmuscle_names` (``coordinates``: names, a
    dict or a model; plain coordinate labels of IK files become
    ``COORD.value``); angles in degrees are converted to radians
    (``rotational`` as in :func:`read_storage`; with ``coordinates`` given
    and ``rotational`` None, the plain coordinate labels count as rotational
    unless a model says they are translational or their name ends in
    ``_tx``/``_ty``/``_tz``).  ``names``: only these columns (symmuscle
    names), in this order; ``KeyError`` for a missing one.
    """
    if rotational is None and coordinates is not None:
        rotational = coordinates if hasattr(coordinates, "coordinates") else \
            _rotational_by_name(set(coordinates))
    table = read_storage(path, rotational=rotational)
    renamed = symmuscle_names(table.labels, coordinates, control)
    columns = {renamed[label]: values for label, values in table.columns.items()}
    if names is not None:
        names = [names] if isinstance(names, str) else list(names)
        missing = [n for n in names if n not in columns]
        if missing:
            raise KeyError(f"{os.fspath(path)}: no column for {missing}; columns (as "
                           f"symmuscle names) are {list(columns)}")
        columns = {n: columns[n] for n in names}
    return table.time, columns


def _rotational_by_name(known: set) -> Callable[[str], bool]:
    """A label of one of the ``known`` coordinates (plain, path or symmuscle
    name) whose name does not end in _tx/_ty/_tz."""
    def test(label):
        coordinate = label if label in known else _coordinate_of(label)
        return coordinate is not None and not _TRANSLATION_NAME.search(coordinate)
    return test
