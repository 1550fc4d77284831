"""Simulation results and output probes: NumPy arrays, CSV files, PNG plots.

CSV headers and plot axes carry SI units (:mod:`symmuscle.simulation.units`),
by the last part of a quantity's name and, for quantities of joint
coordinates (rad or m), from the model the results came from: ``t (s)``,
``mus1.force_norm (N)``, ``mass.position.x (m)``.  ``force_norm`` is
ArtiSynth's ``forceNorm``: the magnitude of the tension in N, not F/Fo; the
OpenSim reading, tension over the maximum isometric force, is the muscle
output ``normalized_force`` (unit ``F/Fo``).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .units import UNITS, model_units, quantity_label, unit_of, with_unit  # noqa: F401

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_UNIT_SUFFIX = re.compile(r" \([^()]*\)$")


def expand_columns(values: dict) -> dict:
    """Flatten ``name -> (N,) or (N, k)`` arrays into 1-D columns; vector
    components get ``.x .y .z`` (3), ``.w .x .y .z`` (4) or ``[i]`` suffixes."""
    columns = {}
    for name, array in values.items():
        array = np.asarray(array)
        if array.ndim == 1:
            columns[name] = array
            continue
        k = array.shape[1]
        labels = {3: "xyz", 4: "wxyz"}.get(k)
        for i in range(k):
            columns[f"{name}.{labels[i]}" if labels else f"{name}[{i}]"] = array[:, i]
    return columns


def write_csv(path: str | Path, t: np.ndarray, values: Mapping[str, np.ndarray],
              units: Mapping[str, str] | None = None) -> Path:
    """Write a time column and ``values`` (see :func:`expand_columns`) as CSV;
    each header names its column and unit, e.g. ``t (s)``, ``mus.force (N)``
    (``units``: see :func:`~symmuscle.simulation.units.unit_of`).
    Numbers are written with 17 significant digits (exact round trip)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = expand_columns(values)
    table = np.column_stack([np.asarray(t)] + list(columns.values()))
    header = ",".join(with_unit(name, units) for name in ["t"] + list(columns))
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv` into ``name -> column`` (names
    without their units)."""
    with open(path) as f:
        names = [_UNIT_SUFFIX.sub("", name) for name in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(names)}


def plot_columns(path: str | Path | None, t: np.ndarray,
                 panels: Mapping[str, np.ndarray] | Sequence[Mapping[str, np.ndarray]],
                 title: str | None = None, ylabel: str | None = None,
                 units: Mapping[str, str] | None = None) -> Figure:
    """Plot columns against ``t`` (s); save PNG if ``path``; return the figure.

    ``panels`` is one dict ``label -> array`` (one axes) or a list of such
    dicts (one axes each, stacked, sharing the time axis); vector arrays are
    split by :func:`expand_columns`.  Without ``ylabel`` each axes is labelled
    with its quantities' unit when they share one (``units``: see
    :func:`~symmuscle.simulation.units.unit_of`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [panels] if isinstance(panels, dict) else list(panels)
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.2 + 1.8 * len(panels)),
                             sharex=True, squeeze=False)
    for ax, values in zip(axes[:, 0], panels):
        columns = expand_columns(values)
        for name, column in columns.items():
            ax.plot(t, column, label=name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        label = ylabel or quantity_label(list(columns), units)
        if label:
            ax.set_ylabel(label)
    axes[-1, 0].set_xlabel("time (s)")
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


class SimulationResult:
    """What :func:`~symmuscle.simulation.simulate` returns.

    * ``t`` (N+1,), ``states`` (N+1, n) with ``state_names``, ``inputs``
      (N+1, nu) with ``input_names``;
    * ``outputs``: ``name -> array`` for every named output of the model
      ((N+1,) for scalars, (N+1, k) for vectors), e.g. ``"mus1.force_norm"``,
      ``"box.position"``, ``"mech.energy"``;
    * ``stats``: integrator, stages, h, n_steps, and the wall times (s)
      build_time (DAE and step function construction), step_time (the
      steps), output_time (evaluating the outputs).

    ``units`` maps names to the units that depend on the model (coordinate
    values in rad or m: :func:`~symmuscle.simulation.units.model_units`).
    ``result[name]`` looks up an output, a state or an input by name.
    """

    def __init__(self, t, states, inputs, outputs, state_names, input_names, stats,
                 units=None):
        self.t = np.asarray(t)
        self.states = np.asarray(states)
        self.inputs = np.asarray(inputs)
        self.outputs = dict(outputs)
        self.state_names = list(state_names)
        self.input_names = list(input_names)
        self.stats = dict(stats)
        self.units = dict(units or {})

    def unit(self, name: str) -> str | None:
        """The unit of a named quantity (None when unknown)."""
        return unit_of(name, self.units)

    def names(self) -> list:
        """The names of the outputs."""
        return list(self.outputs)

    def __getitem__(self, name):
        if name in self.outputs:
            return self.outputs[name]
        if name in self.state_names:
            return self.states[:, self.state_names.index(name)]
        if name in self.input_names:
            return self.inputs[:, self.input_names.index(name)]
        raise KeyError(f"no output, state or input {name!r}; outputs are {self.names()}")

    def select(self, names: str | Sequence[str] | None = None) -> dict:
        """``name -> array`` of the named quantities (all outputs by default)."""
        names = self.names() if names is None else ([names] if isinstance(names, str) else names)
        return {name: self[name] for name in names}

    def index(self, time: float) -> int:
        """Index of the sample nearest to ``time``."""
        return int(np.argmin(np.abs(self.t - time)))

    def to_csv(self, path: str | Path, names: str | Sequence[str] | None = None) -> Path:
        """Write ``t`` and the named outputs (all by default) as CSV."""
        return write_csv(path, self.t, self.select(names), self.units)

    def plot(self, path: str | Path | None = None, names: str | Sequence | None = None,
             title: str | None = None, ylabel: str | None = None) -> Figure:
        """Plot the named outputs against time; save PNG if ``path``.

        ``names``: one name, a list of names (one axes), or a list of lists of
        names (one axes per inner list).
        """
        if names is not None and not isinstance(names, str) and \
                any(not isinstance(n, str) for n in names):
            return plot_columns(path, self.t, [self.select(group) for group in names], title,
                                ylabel, self.units)
        return plot_columns(path, self.t, self.select(names), title, ylabel, self.units)

    def __repr__(self):
        return f"SimulationResult({len(self.t) - 1} steps to t = {self.t[-1]:g}, " \
               f"{len(self.outputs)} outputs)"


class OutputProbe:
    """Records named quantities between ``start`` and ``stop`` (ArtiSynth's
    ``NumericOutputProbe``): ``OutputProbe(name, quantities, start=0, stop=inf)``.

    Add it with ``MechModel.add_output_probe``; after a simulation ``t`` and
    ``values`` (``quantity -> array``) hold the samples, and :meth:`to_csv` /
    :meth:`plot` export them.
    """

    def __init__(self, name, quantities, start=0.0, stop=math.inf):
        self.name = name
        self.quantities = [quantities] if isinstance(quantities, str) else list(quantities)
        if not self.quantities:
            raise ValueError("OutputProbe needs at least one quantity")
        if not start <= stop:
            raise ValueError(f"OutputProbe start must be <= stop, got {start!r} > {stop!r}")
        self.start, self.stop = float(start), float(stop)
        self.t = np.zeros(0)
        self.values = {q: np.zeros(0) for q in self.quantities}
        self.units = {}

    def record(self, result: SimulationResult) -> None:
        """Copy this probe's quantities from ``result`` (``KeyError`` if unknown)."""
        keep = (result.t >= self.start - 1e-12) & (result.t <= self.stop + 1e-12)
        self.t = result.t[keep]
        self.values = {q: np.asarray(result[q])[keep] for q in self.quantities}
        self.units = dict(result.units)

    def to_csv(self, path: str | Path) -> Path:
        """Write the probe's samples as CSV (see :func:`write_csv`)."""
        return write_csv(path, self.t, self.values, self.units)

    def plot(self, path: str | Path | None = None, title: str | None = None,
             ylabel: str | None = None) -> Figure:
        """Plot the probe's samples against time; save PNG if ``path``."""
        return plot_columns(path, self.t, self.values, title or self.name, ylabel, self.units)

    def __repr__(self):
        return f"OutputProbe({self.name!r}, {self.quantities}, {len(self.t)} samples)"
