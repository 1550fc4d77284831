"""Hermite-Simpson in stage form, solved by CasADi's ``fatrop``
(``OptimalControlProblem.solve(solver='fatrop')``).

fatrop factorizes the KKT system by a Riccati recursion over the stages of
an optimal control problem, at a cost linear in the number of stages.  It
takes the NLP only as a chain of stages: the variables stage after stage,
each stage's states ``s_k`` first and then its controls ``q_k``; the
constraints stage after stage, first the dynamics ``s_{k+1} - F_k(s_k, q_k)
= 0`` (coefficient one on the next state) and then the stage's other
constraints, each a function of that stage's variables alone; a Lagrangian
Hessian without entries between stages.  ocp's Hermite-Simpson NLP is not in
that form (the Simpson defect uses the next node's rate, the residuals are
stacked after the defects); :class:`StageForm` writes the same NLP in it:

* stage ``k < N``: states ``x_k``, ``xdot_k`` (and ``u_k`` when midpoint
  controls are interpolated, and ``t_f`` when the final time is free);
  controls ``z_k`` (and ``u_k`` when not a state), the midpoint's ``x``,
  ``xdot``, ``z``, ``u``, and ``w_k``, a copy of the next node's rate;
* dynamics: ``x_{k+1} = x_k + h/6 (xdot_k + 4 xdot_m + w_k)`` (the Simpson
  defect), ``xdot_{k+1} = w_k``, ``u_{k+1} = 2 u_m - u_k`` (the midpoint
  control rule) and ``t_f`` constant;
* the stage's constraints: the DAE residual at its node and midpoint, the
  Hermite midpoint defect with ``x_{k+1}`` replaced by its dynamics (the
  defect plus half the Simpson one, so zero together with it), and the
  added path, initial and final constraints at its points;
* the goals, evaluated on these points, each point's time and quadrature
  weight from its own stage's copy of ``t_f``; the final time is the last
  stage's copy;
* stage ``N``: the final node's states and its ``z``, ``u``.

Each stage-form variable is one of ocp's variables (``w_k`` and the copies
of ``t_f`` repeat one, without bounds): the solution is mapped back onto
ocp's variables, and its constraint violation and objective are those of
ocp's own NLP.  Variables are divided by the nominal values of
``scaling`` (:mod:`ocp.scaling`); the dynamics rows by the next state's
nominal values (keeping the unit coefficient), the other rows, with
``'nominal+constraints'``, by their nominal sizes at the guess
(:func:`~ocp.scaling.constraint_nominal_values`).

Supported: the Hermite-Simpson transcription, fixed or free final time;
goals whose value is a sum of per-point terms (a tracking goal averaged over
a free duration couples all stages and is refused).  Not supported:
estimated parameters.

Measured (README, "fatrop on the stage form"): the same optimum as Ipopt,
but at tolerance 1e-6 fatrop stops at a barrier parameter of 1e-7, which on
the star's small objective is several percent above it; its dense
per-stage factorization grows with the cube of the stage size (many
muscles: slower per iteration than Ipopt from about 32 muscles); and it was
seen to spin without returning, which no fatrop option bounds.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .scaling import constraint_nominal_values
from .transcriptions import Discretization, HermiteSimpson, Point

if TYPE_CHECKING:
    from .nlp import TranscribedNLP
    from .problem import OptimalControlProblem
    from .settings import SolverSettings

#: The ``solver`` of ``OptimalControlProblem.solve`` that uses this stage form.
FATROP = "fatrop"

#: Positions of a point's blocks among ocp's variables (``Transcription._point_variables``).
_KINDS = ("x", "xdot", "z", "u")


def check_stage_form(problem: OptimalControlProblem) -> None:
    """``ValueError`` naming the parameter if ``problem`` cannot be solved
    in stage form."""
    if not isinstance(problem.transcription, HermiteSimpson):
        raise ValueError(f"solver='fatrop' needs transcription='hermite_simpson' (its stage "
                         f"form, ocp.stagewise), got transcription={problem.transcription!r}")
    if problem.estimated:
        raise ValueError(f"solver='fatrop' does not estimate parameters (estimate_parameter "
                         f"of {sorted(problem.estimated)}); use solver='ipopt'")


def stage_form(problem: OptimalControlProblem, nlp: TranscribedNLP) -> StageForm:
    """The stage form of ``nlp``, built on first use and kept with it."""
    check_stage_form(problem)
    return nlp.cached("stage_form", lambda: StageForm(problem, nlp))


class StageForm:
    """ocp's Hermite-Simpson NLP as fatrop's chain of stages (module docstring)."""

    def __init__(self, problem: OptimalControlProblem, nlp: TranscribedNLP):
        self.nlp, self.intervals = nlp, problem.intervals
        dae, n, sym = problem.dae, problem.intervals, nlp.symbols
        self.control_state = problem.transcription.interpolate_control_midpoints and dae.nu > 0
        self._lay_out(nlp, n)
        self.y_scaled = sym.sym("y_scaled", len(self.source))
        self.y_nominal = sym.sym("y_nominal", len(self.source))
        y = self.y_nominal * self.y_scaled
        stages = [{name: y[index] for name, index in entries.items()}
                  for entries in self._positions]
        duration = [self._duration(problem, stage) for stage in stages]
        points = self._points(problem, stages, duration)
        disc = Discretization(symbols=sym, points=points, residual_points=list(points))
        from .problem import Trajectory

        trajectory = Trajectory(dae, disc, duration[-1], sym(0, 1))
        trajectory.p = trajectory.parameter("dae_parameters", lambda: problem.parameter_values)
        disc.residual_constraints(dae, trajectory.p)
        added = problem._constraint_terms(trajectory)
        _, objective = problem._objective_terms(trajectory)
        P = ca.vertcat(sym(0, 1), *[symbol for symbol, _ in trajectory.parameters])
        if P.numel() != nlp.P.numel():
            raise RuntimeError("stage form: NLP parameters differ from the transcription's")
        hermite = [self._hermite_defect(stages[k], duration[k] / n) for k in range(n)]
        path = ca.vertcat(disc.residual, *hermite, *[expr for expr, _, _ in added])
        zeros = np.zeros(disc.residual.numel() + sum(h.numel() for h in hermite))
        self.path_lower = np.concatenate([zeros] + [lo for _, lo, _ in added])
        self.path_upper = np.concatenate([zeros] + [hi for _, _, hi in added])
        self.residual_block = (0, len(points), disc.residual_values.size1())
        self.path = path
        self.path_of_stage = self._assign_rows(path)
        self._check_objective(objective)
        self.row_nominal = sym.sym("row_nominal", path.numel())
        self.objective_scale = sym.sym("objective_scale")
        rows = []
        for k in range(n + 1):
            if k < n:
                rows.append(self._dynamics(stages[k], k + 1, duration[k] / n))
            chosen = self.path_of_stage[k]
            rows.append(path[chosen] / self.row_nominal[chosen])
        self.P = P
        self.problem = {"x": self.y_scaled, "f": self.objective_scale * objective,
                        "g": ca.vertcat(*rows),
                        "p": ca.vertcat(P, self.y_nominal, self.row_nominal,
                                        self.objective_scale)}
        self._solvers = {}

    # -- layout ------------------------------------------------------------------
    def _lay_out(self, nlp, n):
        """Each stage's variables as positions in ocp's ``w`` (``source``),
        the first occurrence of each ``w`` entry marked ``primary``."""
        offsets = np.cumsum([0] + [symbol.numel() for _, symbol, _ in nlp.blocks])
        block = lambda kind, j: np.arange(offsets[4 * j + _KINDS.index(kind)],  # noqa: E731
                                          offsets[4 * j + _KINDS.index(kind) + 1])
        tf = [offsets[-1]] if nlp.tf is not None else None
        source, primary, stage_of, positions, self.nx, self.nu = [], [], [], [], [], []
        self._state_names = []
        for k in range(n + 1):
            node = 2 * k
            states = [("x", block("x", node)), ("xdot", block("xdot", node))]
            controls = [("z", block("z", node))]
            (states if self.control_state else controls).append(("u", block("u", node)))
            if tf is not None:
                states.append(("tf", np.array(tf)))
            if k < n:
                controls += [(f"{kind}_mid", block(kind, node + 1)) for kind in _KINDS]
                controls.append(("next_rate", block("xdot", node + 2)))
            entries = {}
            for name, index in states + controls:
                start = len(source)
                entries[name] = slice(start, start + len(index))
                source += list(index)
                primary += [name != "next_rate" and not (name == "tf" and k > 0)] * len(index)
                stage_of += [k] * len(index)
            positions.append(entries)
            self._state_names.append([name for name, _ in states])
            self.nx.append(sum(len(index) for _, index in states))
            self.nu.append(sum(len(index) for _, index in controls))
        self.source, self.primary = np.array(source, dtype=int), np.array(primary)
        self.stage_of = np.array(stage_of, dtype=int)
        self._positions = positions
        covered = np.sort(self.source[self.primary])
        if not np.array_equal(covered, np.arange(nlp.w.numel())):
            raise RuntimeError("stage form: the stages do not cover ocp's variables once")

    @staticmethod
    def _duration(problem, stage):
        """The horizon's length as the stage sees it (its copy of a free t_f)."""
        if "tf" in stage:
            return stage["tf"] - problem.t_initial
        return problem.t_final - problem.t_initial

    def _points(self, problem, stages, duration):
        """The transcription's points, in time order, from the stages' variables."""
        n, t0 = self.intervals, problem.t_initial
        points = []
        for k, stage in enumerate(stages):
            h = duration[k] / n
            weight = h / 6 if k in (0, n) else 2 * h / 6
            tau = k / n
            points.append(Point(t0 + tau * duration[k], stage["x"], stage["xdot"], stage["z"],
                                stage["u"], weight, True, tau))
            if k < n:
                tau = (k + 0.5) / n
                points.append(Point(t0 + tau * duration[k], stage["x_mid"], stage["xdot_mid"],
                                    stage["z_mid"], stage["u_mid"], 4 * h / 6, False, tau))
        return points

    @staticmethod
    def _next_node(stage, h):
        """The Simpson rule's next node state."""
        return stage["x"] + h / 6 * (stage["xdot"] + 4 * stage["xdot_mid"] + stage["next_rate"])

    def _hermite_defect(self, stage, h):
        """The Hermite midpoint defect with the next node's state from the Simpson rule."""
        return stage["x_mid"] - (stage["x"] + self._next_node(stage, h)) / 2 - \
            h / 8 * (stage["xdot"] - stage["next_rate"])

    def _dynamics(self, stage, k_next, h):
        """``s_{k+1} / D - F_k / D``: the next stage's scaled states minus
        their dynamics, in the next stage's state order."""
        values = {"x": self._next_node(stage, h), "xdot": stage["next_rate"],
                  "u": 2 * stage["u_mid"] - stage["u"], "tf": stage.get("tf")}
        rows = []
        for name in self._state_names[k_next]:
            index = self._positions[k_next][name]
            rows.append(self.y_scaled[index] - values[name] / self.y_nominal[index])
        return ca.vertcat(*rows)

    def _assign_rows(self, path):
        """The rows of ``path`` of each stage, in their order; ``ValueError``
        for a row that depends on variables of several stages."""
        rows, columns = (np.asarray(i, dtype=int) for i in
                         ca.jacobian_sparsity(path, self.y_scaled).get_triplet())
        stages = self.stage_of[columns]
        first = np.full(path.numel(), self.intervals)
        last = np.full(path.numel(), -1)
        np.minimum.at(first, rows, stages)
        np.maximum.at(last, rows, stages)
        coupled = np.flatnonzero((last >= 0) & (first != last))
        if coupled.size:
            raise ValueError(f"solver='fatrop' needs each constraint to depend on one stage; "
                             f"{coupled.size} constraint rows couple stages (the first "
                             f"couples stages {first[coupled[0]]} and {last[coupled[0]]})")
        return [np.flatnonzero(first == k) for k in range(self.intervals + 1)]

    def _check_objective(self, objective):
        """``ValueError`` if the objective's Hessian couples two stages."""
        rows, columns = (np.asarray(i, dtype=int) for i in ca.jacobian_sparsity(
            ca.gradient(objective, self.y_scaled), self.y_scaled).get_triplet())
        coupled = self.stage_of[rows] != self.stage_of[columns]
        if np.any(coupled):
            i = np.flatnonzero(coupled)[0]
            raise ValueError(f"solver='fatrop' needs an objective that is a sum of terms of one "
                             f"stage each; the goals couple stages {self.stage_of[rows[i]]} and "
                             f"{self.stage_of[columns[i]]} (a tracking goal averaged over a free "
                             f"duration, say)")

    # -- solving -----------------------------------------------------------------
    def solver(self, settings: SolverSettings) -> tuple[ca.Function, float]:
        """fatrop for these settings, built on first use; ``(solver, build seconds)``."""
        key = settings.key()
        if key in self._solvers:
            return self._solvers[key], 0.0
        start = time.perf_counter()
        options = settings.nlpsol_options()
        options.update(structure_detection="manual", N=self.intervals, nx=self.nx, nu=self.nu,
                       ng=[len(rows) for rows in self.path_of_stage])
        solver = ca.nlpsol("ocp_stagewise", FATROP, self.problem, options)
        self._solvers[key] = solver
        return solver, time.perf_counter() - start

    def row_nominals(self, y0: np.ndarray, parameters: np.ndarray, nominal: np.ndarray,
                     scaling: str) -> np.ndarray:
        """The nominal size of each stage constraint that is not a dynamics row."""
        if scaling != "nominal+constraints":
            return np.ones(self.path.numel())
        jacobian = self.nlp.cached("stage_path_jacobian", lambda: ca.Function(
            "stage_path_jacobian", [self.y_scaled, self.P, self.y_nominal],
            [ca.jacobian(self.path, self.y_scaled)]))
        scaled = jacobian(y0, parameters, nominal)
        return constraint_nominal_values(scaled, np.ones(len(y0)), self.residual_block)

    def solve(self, solver: ca.Function, w0: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
              parameters: np.ndarray, nominal: np.ndarray, settings: SolverSettings
              ) -> tuple[np.ndarray, dict]:
        """Solve from ocp's guess ``w0`` and bounds; returns ocp's variables
        at fatrop's last iterate and its statistics."""
        y_nominal = nominal[self.source]
        y0 = w0[self.source] / y_nominal
        free = np.full(len(y0), np.inf)
        lby = np.where(self.primary, lbw[self.source] / y_nominal, -free)
        uby = np.where(self.primary, ubw[self.source] / y_nominal, free)
        rows = self.row_nominals(y0, parameters, y_nominal, settings.scaling)
        lbg, ubg = [], []
        for k, chosen in enumerate(self.path_of_stage):
            dynamics = np.zeros(self.nx[k + 1] if k < self.intervals else 0)
            lbg += [dynamics, self.path_lower[chosen] / rows[chosen]]
            ubg += [dynamics, self.path_upper[chosen] / rows[chosen]]
        result = solver(x0=y0, lbx=lby, ubx=uby, lbg=np.concatenate(lbg),
                        ubg=np.concatenate(ubg),
                        p=np.concatenate([parameters, y_nominal, rows,
                                          [settings.objective_scaling]]))
        y = np.asarray(result["x"]).ravel() * y_nominal
        w = np.empty(self.nlp.w.numel())
        w[self.source[self.primary]] = y[self.primary]
        stats = dict(solver.stats())
        # fatrop counts its initial point as an iteration; Ipopt does not
        stats["iter_count"] = max(int(stats.get("iter_count", 1)) - 1, 0)
        stats["return_status"] = (f"fatrop return flag {stats.get('return_status')} "
                                  f"({stats.get('unified_return_status', 'unknown')})")
        return w, stats
