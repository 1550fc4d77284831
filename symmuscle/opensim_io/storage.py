"""OpenSim ``.sto`` / ``.mot`` files: read, write, and name symmuscle's
variables as OpenSim component paths.

File formats (both are text, tab-separated columns, ``time`` first):

* **Storage** (OpenSim's older ``Storage`` class, ``version=1``; what the IK,
  CMC and analysis tools write, e.g. ``Coordinates`` or ``controls``)::

      Coordinates                 <- name line
      version=1
      nRows=4416
      nColumns=11                 <- columns including time
      inDegrees=yes
      (free text lines)
      endheader
      time<TAB>pelvis_tilt<TAB>...

  SIMM-era files may write ``datarows``/``datacolumns`` instead.
* **TimeSeriesTable** (``STOFileAdapter``, ``version=3``, what Moco and the
  Python/Matlab API write): ``key=value`` metadata lines (``inDegrees``,
  ``DataType=double``, ``version=3``, ``OpenSimVersion``, and for a
  ``MocoTrajectory`` ``num_states``, ``num_controls``, ``num_multipliers``,
  ``num_derivatives``, ``num_input_controls``, ``num_slacks``,
  ``num_parameters``), then ``endheader``; no name line.

:func:`read_storage` reads both (header lines may carry trailing tabs, blank
lines and free text) into a :class:`StorageTable`; :func:`write_storage`
writes either style.

**Degrees.** ``inDegrees=yes`` means that rotational coordinate values,
speeds and accelerations are in degrees; forces, activations and
translational coordinates are never affected.  Which columns are rotational
is not in the file, so :func:`read_storage` (``to_radians=True``) converts
only the columns that ``rotational`` selects:

* ``None`` (default): inferred from the names: coordinate columns, i.e.
  OpenSim paths ``/jointset/<joint>/<coordinate>/value`` (``/speed``,
  ``/acceleration``) and symmuscle names ``<coordinate>.value`` (``.speed``),
  are rotational unless the coordinate name ends in ``_tx``, ``_ty`` or
  ``_tz`` (OpenSim's convention for translations, e.g. ``pelvis_tx``).
  Plain labels (``knee_angle_r`` in an IK file, ``ground_force_vx``) are left
  as they are: pass ``rotational`` for those;
* an iterable of names: column labels or coordinate names that are rotational;
* a model (anything with a ``coordinates()`` method whose items have ``name``
  and ``kind`` ``"rotational"``/``"translational"``): its rotational
  coordinates, whether a column is a plain name, a path or a symmuscle name;
* a callable ``label -> bool``.

:attr:`StorageTable.converted` lists the columns converted.  Writing with
``in_degrees=True`` converts the same selection from radians.

symmuscle's variable names as OpenSim paths, and the writers of simulation
results and optimal control solutions, are in :mod:`symmuscle.opensim_io.trajectory`.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Union

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ..model.mech_model import MechModel

#: Which columns count as rotational (module docstring): names, a model, a
#: label test, or ``None`` (inferred from the names).
RotationalSelection = Union[Iterable[str], "MechModel", Callable[[str], bool], None]

__all__ = ["StorageTable", "read_storage", "parse_storage", "write_storage", "MOCO_COUNTS"]

#: Header counts of a MocoTrajectory file, in the order OpenSim writes them.
MOCO_COUNTS = ("num_controls", "num_derivatives", "num_input_controls", "num_multipliers",
               "num_parameters", "num_slacks", "num_states")

_COORDINATE_PATH = re.compile(r"^/jointset/[^/]+/([^/]+)/(value|speed|acceleration)$")
_COORDINATE_NAME = re.compile(r"^(.+)\.(value|speed)$")
_TRANSLATION_NAME = re.compile(r"_t[xyz]$")


# ---------------------------------------------------------------------------
# Table
# ---------------------------------------------------------------------------

@dataclass
class StorageTable:
    """A ``.sto``/``.mot`` file's contents.

    ``time`` (N,); ``columns``: label -> (N,) array, in file order (time
    excluded); ``name``: the name line of the Storage style ("" if none);
    ``metadata``: the ``key=value`` header lines as written (``inDegrees``,
    ``version``, ``nRows``, ``num_states``, ...); ``description``: the other
    header lines; ``in_degrees``: the file's ``inDegrees``; ``converted``: the
    columns converted from degrees to radians when read.
    """

    time: np.ndarray
    columns: dict
    name: str = ""
    metadata: dict = field(default_factory=dict)
    description: list = field(default_factory=list)
    in_degrees: bool = False
    converted: list = field(default_factory=list)

    @property
    def labels(self) -> list:
        """The column labels (without the time), in file order."""
        return list(self.columns)

    def __getitem__(self, label) -> np.ndarray:
        if label not in self.columns:
            raise KeyError(f"no column {label!r}; columns are {self.labels}")
        return self.columns[label]

    def __contains__(self, label) -> bool:
        return label in self.columns

    def __len__(self) -> int:
        return len(self.time)

    def moco_counts(self) -> dict:
        """The MocoTrajectory counts of the header (``num_states`` ...), as ints."""
        return {k: int(self.metadata[k]) for k in MOCO_COUNTS if k in self.metadata}


# ---------------------------------------------------------------------------
# Degrees
# ---------------------------------------------------------------------------

def _coordinate_of(label: str) -> str | None:
    """The coordinate a path or symmuscle name refers to, else None."""
    match = _COORDINATE_PATH.match(label) or _COORDINATE_NAME.match(label)
    return match.group(1) if match else None


def _rotational_test(rotational) -> Callable[[str], bool]:
    """label -> True if the column is a rotational coordinate quantity."""
    if rotational is None:
        return lambda label: _coordinate_of(label) is not None and \
            not _TRANSLATION_NAME.search(_coordinate_of(label))
    if callable(rotational) and not hasattr(rotational, "coordinates"):
        return lambda label: bool(rotational(label))
    if hasattr(rotational, "coordinates"):
        names = {c.name for c in rotational.coordinates()
                 if getattr(c, "kind", "rotational") == "rotational"}
    elif isinstance(rotational, str):
        raise ValueError(f"rotational must be None, an iterable of names, a model or a "
                         f"callable, got the string {rotational!r}")
    else:
        names = set(rotational)
    return lambda label: label in names or _coordinate_of(label) in names


def _scaled(columns: dict, test, factor) -> tuple[dict, list]:
    converted = [label for label in columns if test(label)]
    scaled = {label: (values * factor if label in converted else values)
              for label, values in columns.items()}
    return scaled, converted


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

def read_storage(path: str | os.PathLike, rotational: RotationalSelection = None,
                 to_radians: bool = True) -> StorageTable:
    """Read an OpenSim ``.sto`` or ``.mot`` file (either header style).

    With ``inDegrees=yes`` and ``to_radians`` (default), the columns that
    ``rotational`` selects (module docstring) are converted to radians.
    Raises ``ValueError`` naming the file and line for a malformed file
    (missing ``endheader``, a row with the wrong number of values, a
    non-number, counts that disagree with ``nRows``/``nColumns``).
    """
    source = os.fspath(path)
    with open(source, encoding="utf-8", errors="replace") as f:
        text = f.read()
    return parse_storage(text, source, rotational, to_radians)


def parse_storage(text: str, source: str = "<text>", rotational: RotationalSelection = None,
                  to_radians: bool = True) -> StorageTable:
    """:func:`read_storage` for the text of a file.  The first column is the
    time, whatever its label."""
    lines = text.lstrip("\ufeff").splitlines()
    end = next((i for i, line in enumerate(lines)
                if line.strip().lower() == "endheader"), None)
    if end is None:
        raise ValueError(f"{source}: no 'endheader' line: not an OpenSim .sto/.mot file")
    name, metadata, description = _read_header(lines[:end])
    label_index = next((i for i in range(end + 1, len(lines)) if lines[i].strip()), None)
    if label_index is None:
        raise ValueError(f"{source}: no column labels after 'endheader'")
    labels = _split_labels(lines[label_index])
    if len(set(labels)) != len(labels):
        repeated = sorted({x for x in labels if labels.count(x) > 1})
        raise ValueError(f"{source}: repeated column labels {repeated}")
    rows = []
    for number in range(label_index + 1, len(lines)):
        line = lines[number].strip()
        if not line:
            continue
        fields = line.split()
        if len(fields) != len(labels):
            raise ValueError(f"{source}, line {number + 1}: {len(fields)} values, expected "
                             f"{len(labels)} (one per column label)")
        try:
            rows.append([float(v) for v in fields])
        except ValueError:
            bad = next(v for v in fields if not _is_float(v))
            raise ValueError(f"{source}, line {number + 1}: {bad!r} is not a number") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(labels))
    _check_counts(source, metadata, data.shape)
    columns = {label: data[:, j].copy() for j, label in enumerate(labels[1:], start=1)}
    in_degrees = metadata.get("inDegrees", "no").strip().lower() == "yes"
    converted = []
    if in_degrees and to_radians:
        columns, converted = _scaled(columns, _rotational_test(rotational), math.pi / 180.0)
    return StorageTable(time=data[:, 0].copy(), columns=columns, name=name, metadata=metadata,
                        description=description, in_degrees=in_degrees, converted=converted)


def _read_header(lines):
    name, metadata, description = "", {}, []
    for i, raw in enumerate(lines):
        line = raw.strip()
        key, equals, value = line.partition("=")
        if equals and key and " " not in key.strip():
            metadata[key.strip()] = value.strip()
        elif i == 0 and line:
            name = line
        elif line:
            parts = line.split()
            if len(parts) == 2 and parts[0] in ("datarows", "datacolumns"):   # SIMM style
                metadata[parts[0]] = parts[1]
            else:
                description.append(line)
    return name, metadata, description


def _split_labels(line):
    stripped = line.strip("\r\n")
    parts = stripped.split("\t") if "\t" in stripped else stripped.split()
    labels = [p.strip() for p in parts]
    while labels and not labels[-1]:           # trailing tabs
        labels.pop()
    return labels


def _is_float(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def _check_counts(source, metadata, shape):
    for key, index, what in (("nRows", 0, "rows"), ("datarows", 0, "rows"),
                             ("nColumns", 1, "columns"), ("datacolumns", 1, "columns")):
        if key not in metadata:
            continue
        try:
            expected = int(metadata[key])
        except ValueError:
            raise ValueError(f"{source}: header {key}={metadata[key]!r} is not an "
                             "integer") from None
        if expected != shape[index]:
            raise ValueError(f"{source}: header says {key}={expected} but the file has "
                             f"{shape[index]} {what}")


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------

def write_storage(path: str | os.PathLike, time: ArrayLike, columns: Mapping, *,
                  in_degrees: bool = False, rotational: RotationalSelection = None,
                  style: str = "table", name: str | None = None,
                  metadata: Mapping | None = None, description: Iterable[str] = ()) -> Path:
    """Write a ``.sto``/``.mot`` file: ``time`` (N,) and ``columns`` (label ->
    (N,) values, in order).

    ``style``: ``"table"`` (TimeSeriesTable, ``version=3``) or ``"storage"``
    (``version=1`` with a name line, ``nRows``, ``nColumns``).
    ``in_degrees``: write the columns that ``rotational`` selects (module
    docstring) in degrees and say ``inDegrees=yes``.  ``metadata``: extra
    ``key=value`` header lines (e.g. MocoTrajectory counts); ``description``:
    free text lines (Storage style only).  Times must be finite and
    nondecreasing; labels non-empty, unique, without tabs or line breaks.
    Values are written as the shortest text that reads back to the same
    double (``nan``/``inf`` allowed).
    """
    if style not in ("table", "storage"):
        raise ValueError(f"style must be 'table' or 'storage', got {style!r}")
    t = np.asarray(time, dtype=float).ravel()
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("time must be finite and nondecreasing")
    table = {}
    for label, values in columns.items():
        _check_label(label)
        array = np.asarray(values, dtype=float).ravel()
        if array.shape != t.shape:
            raise ValueError(f"column {label!r} has {array.size} values, time has {t.size}")
        table[label] = array
    if in_degrees:
        table, _ = _scaled(table, _rotational_test(rotational), 180.0 / math.pi)
    header = _header_lines(style, name, len(t), len(table) + 1, in_degrees,
                           dict(metadata or {}), list(description))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([t] + list(table.values())) if t.size else np.zeros((0, 1))
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(header) + "\n")
        f.write("\t".join(["time"] + list(table)) + "\n")
        for row in data:
            f.write("\t".join(_number(v) for v in row) + "\n")
    return path


def _check_label(label):
    if not isinstance(label, str) or not label.strip() or any(c in label for c in "\t\r\n"):
        raise ValueError(f"column labels must be non-empty strings without tabs or line "
                         f"breaks, got {label!r}")
    if label.strip().lower() == "time":
        raise ValueError("'time' is written as the first column; it cannot be a column label")


def _header_lines(style, name, n_rows, n_columns, in_degrees, metadata, description):
    degrees = "yes" if in_degrees else "no"
    for key, value in metadata.items():
        if not isinstance(key, str) or not key or any(c in key for c in "=\t\r\n ") or \
                any(c in str(value) for c in "\r\n"):
            raise ValueError(f"metadata must map names (no spaces, '=', tabs or line "
                             f"breaks) to one-line values, got {key!r}: {value!r}")
    reserved = {"inDegrees", "version", "nRows", "nColumns", "DataType"} & set(metadata)
    if reserved:
        raise ValueError(f"metadata {sorted(reserved)} are written by write_storage itself")
    extra = [f"{k}={v}" for k, v in metadata.items()]
    if style == "storage":
        first = (name or "symmuscle").strip()
        if not first or "=" in first or first.lower() == "endheader":
            raise ValueError(f"name must be a non-empty line without '=', got {name!r}")
        return ([first, "version=1", f"nRows={n_rows}", f"nColumns={n_columns}",
                 f"inDegrees={degrees}"] + extra + list(description) + ["endheader"])
    if description:
        raise ValueError("description lines are only written in the 'storage' style")
    lines = [name.strip()] if name else []
    return lines + [f"inDegrees={degrees}"] + extra + ["DataType=double", "version=3",
                                                       "endheader"]


def _number(value) -> str:
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return repr(float(value))                 # the shortest text that reads back exactly
