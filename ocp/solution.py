"""The result of an optimal control solve: time grids, every variable, goal
values, solver statistics, plots and CSV export."""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from symmuscle.dae import variable_index
from symmuscle.simulation.results import with_unit

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .nlp import TranscribedNLP
    from .problem import OptimalControlProblem



class SolveError(RuntimeError):
    """The solve did not succeed: the solver did not converge, or its final
    iterate violates the constraints by more than the constraint tolerance.
    ``status`` is the solver's return status (with the violation where that
    is the reason) and ``solution`` the last iterate (a :class:`Solution`)."""

    def __init__(self, status, solution):
        self.status = status
        self.solution = solution
        stats = solution.stats
        violation = stats.get("constraint_violation", float("nan"))
        super().__init__(
            f"the optimal control solve did not succeed: {status} after "
            f"{stats.get('iter_count', '?')} iterations (objective {solution.objective:.6g}, "
            f"constraint violation {violation:.3g}); the last iterate is in .solution")


class VariableNames:
    """The names of a DAE's variables and outputs without its expressions
    (what a :class:`Solution` needs to be read, pickled or sent elsewhere)."""

    def __init__(self, dae):
        self.state_names = list(dae.state_names)
        self.algebraic_names = list(dae.algebraic_names)
        self.input_names = list(dae.input_names)
        self.parameter_names = list(dae.parameter_names)
        self.output_names = list(dae.output_names)

    def index(self, name: str) -> tuple[str, int | str]:
        """``(kind, i)`` of a named variable, as :meth:`symmuscle.dae.ImplicitDAE.index`."""
        return variable_index(self, name)


class Solution:
    """Trajectories at every transcription point.

    ``time`` holds the times of all points; ``states``, ``algebraics``,
    ``controls`` and ``outputs`` map names to arrays on the points where the
    variable exists (``time_of(name)`` gives the matching times).  ``nodes``
    marks the mesh nodes.  ``parameters`` maps each estimated parameter
    (``problem.estimate_parameter``) to its value.
    """

    def __init__(self, problem, time, tau, is_node, series, goals, objective, stats,
                 parameters=None):
        self.problem = problem
        self.dae = problem.dae
        self.units = dict(getattr(problem, "units", {}))
        self.time = time
        self.tau = tau
        self.is_node = is_node
        self._series = series            # kind -> (mask, array)
        self.goals = goals
        self.objective = objective
        self.stats = stats
        self.parameters = dict(parameters or {})
        self.t_final = float(time[-1])
        self.t_initial = float(time[0])

    # -- construction --------------------------------------------------------------
    @classmethod
    def from_nlp(cls, problem: OptimalControlProblem, nlp: TranscribedNLP, w_opt: np.ndarray,
                 p_values: np.ndarray, objective: float, stats: dict) -> Solution:
        """The solution at decision variables ``w_opt`` and NLP parameters
        ``p_values`` of a :class:`~ocp.nlp.TranscribedNLP`."""
        keys, evaluate = nlp.cached("solution_layout", lambda: cls._layout(problem, nlp))
        values = np.asarray(evaluate(w_opt, p_values)).ravel()
        results, offset = {}, 0
        for key, size in keys:
            results[key] = values[offset:offset + size]
            offset += size
        points = nlp.disc.points
        cls._evaluate_outputs(problem.dae, points, results)
        time = np.array([results[("t", k)][0] for k in range(len(points))])
        tau = np.array([pt.tau for pt in points])
        is_node = np.array([pt.is_node for pt in points])
        series = {}
        for kind in ("x", "xdot", "z", "u", "output"):
            mask = np.array([(kind, k) in results for k in range(len(points))])
            rows = [results[(kind, k)] for k in range(len(points)) if (kind, k) in results]
            series[kind] = (mask, np.array(rows).reshape(len(rows), -1) if rows
                            else np.zeros((0, 0)))
        goals = {goal.name: float(results[("goal", k)][0])
                 for k, goal in enumerate(problem.goals)}
        parameters = {name: float(results[("parameter", name)][0]) for name in nlp.parameters}
        return cls(problem, time, tau, is_node, series, goals, objective, stats, parameters)

    @staticmethod
    def _evaluate_outputs(dae, points, results):
        """The DAE's outputs at every point with rate and controls, by one
        numeric mapped call (stored as ``results[("output", k)]``)."""
        where = [k for k in range(len(points)) if ("u", k) in results and ("xdot", k) in results]
        if not dae.output_names or not where:
            return
        def column(kind, size):
            if size == 0 or any((kind, k) not in results for k in where):
                return np.zeros((size, len(where)))
            return np.column_stack([results[(kind, k)] for k in where])

        values = dae.output_function().map(len(where))(
            column("xdot", dae.nx), column("x", dae.nx), column("z", dae.nz),
            column("u", dae.nu),
            np.repeat(results[("p",)].reshape(-1, 1), len(where), axis=1),
            np.array([[results[("t", k)][0] for k in where]]))
        values = values if isinstance(values, (list, tuple)) else [values]
        rows = np.vstack([np.asarray(v).reshape(1, -1) for v in values])
        for j, k in enumerate(where):
            results[("output", k)] = rows[:, j]

    @staticmethod
    def _layout(problem, nlp):
        """Which values a solution reads (keys and sizes) and one function of
        ``(w, P)`` computing them all; built once per NLP."""
        points = nlp.disc.points
        pending = []          # (key, expression)
        sym = nlp.symbols

        def request(key, expr):
            pending.append((key, sym(expr)))

        for k, pt in enumerate(points):
            request(("t", k), pt.t)
            for kind in ("x", "xdot", "z", "u"):
                if getattr(pt, kind) is not None:
                    request((kind, k), getattr(pt, kind))
        request(("p",), nlp.trajectory.p)
        for k, value in enumerate(nlp.goal_values):
            request(("goal", k), value)
        for name, symbol in nlp.parameters.items():
            request(("parameter", name), symbol)
        evaluate = ca.Function("evaluate", [nlp.w, nlp.P],
                               [ca.vertcat(sym(0, 1), *[e for _, e in pending])])
        return [(key, expr.numel()) for key, expr in pending], evaluate

    def detached(self) -> "Solution":
        """A copy without the problem and its CasADi graphs (``problem`` is
        None), which pickles: what a batch sends back from its workers."""
        copy = object.__new__(type(self))
        copy.__dict__.update(self.__dict__)
        copy.problem = None
        copy.dae = VariableNames(self.dae)
        return copy

    def __getstate__(self):
        if self.problem is not None:
            return self.detached().__dict__
        return dict(self.__dict__)

    # -- access ----------------------------------------------------------------------
    def series(self, kind: str) -> np.ndarray | None:
        """The array of a kind ('x', 'xdot', 'z', 'u', 'output'), one row a point."""
        if kind not in self._series or self._series[kind][1].size == 0:
            return None
        return self._series[kind][1]

    def normalized_time(self, kind: str) -> np.ndarray:
        """The normalized times (in [0, 1]) of the points where a kind exists."""
        if kind not in self._series:
            return np.zeros(0)
        return self.tau[self._series[kind][0]]

    def _lookup(self, name):
        kind, i = self.dae.index(name)
        if kind == "output":
            kind, i = "output", self.dae.output_names.index(name)
        return kind, i

    def __getitem__(self, name):
        """Values of a state, algebraic, control or output at its points."""
        kind, i = self._lookup(name)
        return self._series[kind][1][:, i]

    def time_of(self, name: str) -> np.ndarray:
        """The times of the points where variable or output ``name`` exists."""
        kind, _ = self._lookup(name)
        return self.time[self._series[kind][0]]

    def derivative(self, name: str) -> np.ndarray:
        """Time derivative of a state at the points that have one."""
        kind, i = self.dae.index(name)
        if kind != "x":
            raise ValueError(f"{name!r} is not a state")
        return self._series["xdot"][1][:, i]

    @property
    def success(self) -> bool:
        """True when the solver reported success."""
        return bool(self.stats.get("success", False))

    @property
    def iterations(self) -> int | None:
        """The solver's iteration count (None if it reported none)."""
        return self.stats.get("iter_count")

    def summary(self) -> str:
        """Status, objective, final time, goals, parameters and wall time, one per line."""
        lines = [f"status: {self.stats.get('return_status')} after {self.iterations} iterations",
                 f"objective: {self.objective:.10g}", f"final time: {self.t_final:.10g}"]
        lines += [f"goal {name}: {value:.10g}" for name, value in self.goals.items()]
        lines += [f"parameter {name}: {value:.10g}" for name, value in self.parameters.items()]
        lines.append(f"wall time: {self.stats.get('wall_time', float('nan')):.3f} s")
        return "\n".join(lines)

    # -- export ----------------------------------------------------------------------
    def names(self) -> list[str]:
        """Every state, algebraic and control, then the outputs not named like one."""
        variables = self.dae.state_names + self.dae.algebraic_names + self.dae.input_names
        return variables + [name for name in self.dae.output_names if name not in set(variables)]

    def to_csv(self, path: str | os.PathLike) -> str | os.PathLike:
        """All variables at every point (empty where a variable is undefined);
        headers carry units where known (``time (s)``, ``mus.force (N)``)."""
        names = self.names()
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["time (s)", "is_node"]
                            + [with_unit(name, self.units) for name in names])
            columns = {}
            for name in names:
                kind, _ = self._lookup(name)
                mask = self._series[kind][0]
                column = np.full(len(self.time), np.nan)
                column[mask] = self[name]
                columns[name] = column
            for k, t in enumerate(self.time):
                row = [repr(float(t)), int(self.is_node[k])]
                row += ["" if np.isnan(columns[n][k]) else repr(float(columns[n][k])) for n in names]
                writer.writerow(row)
        return path

    def plot(self, path: str | os.PathLike | None = None, names: Iterable[str] | None = None,
             references: Mapping | None = None, title: str | None = None) -> Figure:
        """Plot variables against time, one panel each; ``references`` maps a
        name to (times, values) drawn as markers.  Saves to ``path`` if given."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(names) if names is not None else self.names()
        references = references or {}
        fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names)), sharex=True,
                                 squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            if name in references:
                times, values = (np.asarray(v, dtype=float) for v in references[name])
                every = max(1, len(times) // 80)
                ax.plot(times[::every], values[::every], "o", markersize=4, alpha=0.5,
                        color="tab:orange", label="reference")
            ax.plot(self.time_of(name), self[name], "-", label="solution", linewidth=1.5,
                    color="tab:blue")
            if name in references:
                ax.legend(loc="best", fontsize=8)
            ax.set_ylabel(with_unit(name, self.units), fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time (s)")
        fig.suptitle(title or f"optimal control solution ({self.stats.get('return_status')}, "
                              f"t_f = {self.t_final:.6g} s)", fontsize=11)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
            plt.close(fig)
        return fig
