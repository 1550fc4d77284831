"""The optimal control problem: a model's DAE, a horizon, bounds, goals, and a
transcription solved by Ipopt."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from symmuscle.evaluation import Symbolic, Value
from symmuscle.simulation.units import model_units

from .goals import Effort, Endpoint, FinalTime, Goal, Integral, Tracking
from .nlp import TranscribedNLP
from .scaling import constraint_nominal_values, nominal_values, residual_rows
from .stagewise import FATROP, check_stage_form, stage_form
from .static_guess import StaticGuess, static_optimization_guess
from .active_set import polished_stats
from .settings import SolverSettings, check_nominal
from .solution import Solution, SolveError
from .transcriptions import Point, make_transcription, map_over_points

if TYPE_CHECKING:
    from symmuscle.dae import ImplicitDAE
    from symmuscle.model.mech_model import MechModel


#: A goal's or constraint's expression of the values at a point (:class:`PointValues`).
PointFunction = Callable[["PointValues"], Value]


class FreeTime:
    """A free final time ``t_f`` in ``[lower, upper]`` with an initial ``guess``.

    A lower bound equal to the start time (``FreeTime(0, 5)`` from t = 0)
    means ``t_f > t_0``: the duration is kept above ``MIN_DURATION_FRACTION``
    of the longest allowed one."""

    #: The shortest duration allowed when ``lower`` is the start time, as a
    #: fraction of ``upper - t_initial``.
    MIN_DURATION_FRACTION = 1e-6

    def __init__(self, lower, upper, guess=None):
        lower, upper = float(lower), float(upper)
        if not (0 <= lower < upper < math.inf):
            raise ValueError(f"FreeTime needs 0 <= lower < upper < inf, got [{lower}, {upper}]")
        self.lower, self.upper = lower, upper
        self.guess = float(guess) if guess is not None else 0.5 * (lower + upper)
        if not lower <= self.guess <= upper:
            raise ValueError(f"FreeTime guess {self.guess} is outside [{lower}, {upper}]")

    def bounds(self, t_initial: float) -> tuple[float, float]:
        """NLP bounds of ``t_f`` for a horizon starting at ``t_initial``."""
        floor = t_initial + self.MIN_DURATION_FRACTION * (self.upper - t_initial)
        return max(self.lower, floor), self.upper

    def __repr__(self):
        return f"FreeTime({self.lower!r}, {self.upper!r}, guess={self.guess!r})"


class PointValues:
    """Named access to the variables and outputs of a model at one point:
    ``values['height']``, ``values['excitation']``, ``values.t``."""

    def __init__(self, dae, point, p, outputs):
        self.dae, self.point, self.p, self._outputs = dae, point, p, outputs
        self.t = point.t

    def __getitem__(self, name):
        kind, i = self.dae.index(name)
        if kind == "x":
            return self.point.x[i]
        if kind == "output":
            return self._outputs(self.point, name)
        part = self.point.z if kind == "z" else self.point.u
        if part is None:
            raise ValueError(f"{name!r} is not defined at the initial point of this "
                             "transcription")
        return part[i]

    def derivative(self, name: str) -> Symbolic:
        """d/dt of a state at this point."""
        kind, i = self.dae.index(name)
        if kind != "x" or self.point.xdot is None:
            raise ValueError(f"no derivative of {name!r} at this point")
        return self.point.xdot[i]


class Trajectory:
    """The transcribed trajectory, as goals and constraints see it.

    Named outputs are evaluated for all points at once, by one mapped call of
    the DAE's output function, the first time a goal asks for one."""

    def __init__(self, dae, disc, duration, p):
        self.dae, self.disc, self.duration, self.p = dae, disc, duration, p
        self._output_columns = {}
        self.parameters = []        # [(symbol, function returning its current value)]
        self.symbols = type(p) if isinstance(p, (ca.SX, ca.MX)) else ca.MX

    def parameter(self, name: str, value: Callable[[], ArrayLike]) -> Symbolic:
        """A symbol of the NLP's parameter vector whose numeric value,
        ``value()``, is read at each solve: what changes between solves
        without rebuilding (tracking references, say)."""
        size = np.asarray(value(), dtype=float).size
        symbol = self.symbols.sym(name, size)
        self.parameters.append((symbol, value))
        return symbol

    def _complete(self, point):
        """``point`` with rate, algebraics and controls (from the next point
        where the transcription has none, as at Radau's initial point)."""
        if point.xdot is not None and point.u is not None:
            return point
        follower = self.disc.points[self.disc.points.index(point) + 1]
        xdot = follower.xdot if point.xdot is None else point.xdot
        return type(point)(point.t, point.x, xdot, follower.z, follower.u,
                           point.weight, point.is_node, point.tau)

    def _output_column(self, name):
        """Output ``name`` at every point, from one mapped call of a function
        of that output alone (computed once, on first request)."""
        if name not in self._output_columns:
            points = [self._complete(pt) for pt in self.disc.points]
            values = map_over_points(self.dae.output_function([name]), points, self.p)[0]
            self._output_columns[name] = values
        return self._output_columns[name]

    def _outputs(self, point, name):
        """Output ``name`` at a point of the discretization (a column of the
        mapped call)."""
        return self._output_column(name)[:, self._point_index[id(point)]]

    def _endpoint_outputs(self, point, name):
        """Output ``name`` at one endpoint: from the column if it exists, else
        by one call at that point alone."""
        if name in self._output_columns and id(point) in self._point_index:
            return self._outputs(point, name)
        point = self._complete(point)
        return self.dae.output_function([name])(point.xdot, point.x, point.z, point.u, self.p,
                                                point.t)

    @property
    def _point_index(self):
        if getattr(self, "_index", None) is None or len(self._index) != len(self.disc.points):
            self._index = {id(pt): k for k, pt in enumerate(self.disc.points)}
        return self._index

    def at(self, point: Point) -> PointValues:
        """The values at ``point`` (outputs from the mapped call over all points)."""
        return PointValues(self.dae, point, self.p, self._outputs)

    def quadrature_points(self) -> list[Point]:
        """The points with a nonzero quadrature weight."""
        return [pt for pt in self.disc.points if not _is_zero(pt.weight)]

    def initial(self) -> PointValues:
        """Values at t0; controls and algebraics from the first point that has
        them (Radau's initial point has none; its rate is the state polynomial's)."""
        first = self.disc.points[0]
        if first.u is None:
            follower = next(pt for pt in self.disc.points if pt.u is not None)
            first = type(first)(first.t, first.x, first.xdot, follower.z, follower.u, 0.0, True,
                                0.0)
        return PointValues(self.dae, first, self.p, self._endpoint_outputs)

    def final(self) -> PointValues:
        """Values at the final time."""
        return PointValues(self.dae, self.disc.points[-1], self.p, self._endpoint_outputs)


def _is_zero(value):
    return isinstance(value, (int, float)) and value == 0


def as_implicit_dae(model: MechModel | ImplicitDAE) -> ImplicitDAE:
    """The :class:`~symmuscle.dae.ImplicitDAE` of a MechModel (``model.dae()``),
    or the given one."""
    if hasattr(model, "dae") and callable(model.dae):
        model = model.dae()
    if not hasattr(model, "residual_function"):
        raise ValueError(f"expected a MechModel or an ImplicitDAE, got {type(model).__name__}")
    return model


class OptimalControlProblem:
    """An optimal control problem on a model's implicit DAE.

    Parameters
    ----------
    model : MechModel or ImplicitDAE
    t_final : float or FreeTime
        Fixed final time, or a free one with bounds.
    intervals : int
        Number of mesh intervals.
    transcription : str or Transcription
        'hermite_simpson' (default), 'trapezoidal', 'radau' (degree 3),
        'multiple_shooting', or Moco's 'hermite-simpson' and
        'legendre-gauss-radau-N'.
    t_initial : float
        Start time.

    The transcribed NLP and its solver are kept: solving again after changing
    only numbers (bounds, initial and final values, guesses, tracking
    references of the same sample times, fixed parameter values, the free
    final time's bounds) reuses them; adding goals or constraints, estimating
    a parameter or changing the mesh builds anew.
    """

    def __init__(self, model, t_final=1.0, intervals=50, transcription="hermite_simpson",
                 t_initial=0.0):
        self.dae = as_implicit_dae(model)
        #: units of the model's coordinate quantities (CSV headers, plot axes)
        self.units = model_units(model) if callable(getattr(model, "coordinates", None)) \
            else {}
        if isinstance(intervals, bool) or int(intervals) != intervals or intervals < 1:
            raise ValueError(f"intervals must be an integer >= 1, got {intervals!r}")
        self.intervals = int(intervals)
        self.transcription = make_transcription(transcription)
        self.t_initial = float(t_initial)
        if isinstance(t_final, FreeTime):
            if t_final.lower < self.t_initial:
                raise ValueError(f"FreeTime lower bound {t_final.lower} is before t_initial "
                                 f"({self.t_initial})")
            self.t_final = t_final
        else:
            if not float(t_final) > self.t_initial:
                raise ValueError(f"t_final must be greater than t_initial ({self.t_initial}), "
                                 f"got {t_final!r}")
            self.t_final = float(t_final)
        self.physical_bounds = {name: self._interval(bounds, f"physical range of {name!r}")
                                for name, bounds in self.dae.input_bounds.items()}
        self.bounds = {}
        self.initial_bounds = {}
        self.final_bounds = {}
        self.guesses = {}
        self.nominals = {}        # name or ("rate", name) -> nominal value (set_nominal)
        self.parameter_values = np.array(self.dae.p0, dtype=float)
        self.estimated = {}       # parameter name -> (lower, upper, guess)
        self.goals = []
        self.constraints = []     # (where, function, lower, upper)
        self._nlp = None
        for name, (lo, hi) in self.dae.state_bounds.items():
            self.set_bounds(name, lo, hi)

    # -- bounds and guesses -------------------------------------------------------
    def _check_variable(self, name):
        kind, _ = self.dae.index(name)
        if kind == "output":
            raise ValueError(f"{name!r} is an output; bound it with add_path_constraint")
        return kind

    @staticmethod
    def _interval(value, what):
        lo, hi = (value, value) if np.isscalar(value) else value
        lo = -math.inf if lo is None else float(lo)
        hi = math.inf if hi is None else float(hi)
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise ValueError(f"{what}: lower bound {lo} exceeds upper bound {hi}")
        return lo, hi

    def _within_physical_range(self, name, interval, what):
        """``interval`` intersected with the physical range of ``name`` (an
        excitation's [0, 1]); a disjoint one raises."""
        if name not in self.physical_bounds:
            return interval
        low, high = self.physical_bounds[name]
        lo, hi = max(interval[0], low), min(interval[1], high)
        if lo > hi:
            raise ValueError(f"{what} [{interval[0]}, {interval[1]}] lies outside the physical "
                             f"range [{low}, {high}] of {name!r}")
        return lo, hi

    def set_bounds(self, name: str, lower: float | None = None,
                   upper: float | None = None) -> OptimalControlProblem:
        """Bounds on a state, algebraic or control over the whole horizon
        (a control's bounds are intersected with its physical range)."""
        self._check_variable(name)
        interval = self._interval((lower, upper), f"bounds of {name!r}")
        self.bounds[name] = self._within_physical_range(name, interval, f"bounds of {name!r}")
        return self

    def set_initial(self, name: str,
                    value: float | tuple[float | None, float | None]) -> OptimalControlProblem:
        """Initial value (a number) or bounds ``(lower, upper)`` of a variable."""
        self._check_variable(name)
        interval = self._interval(value, f"initial value of {name!r}")
        self.initial_bounds[name] = self._within_physical_range(
            name, interval, f"initial value of {name!r}")
        return self

    def set_final(self, name: str,
                  value: float | tuple[float | None, float | None]) -> OptimalControlProblem:
        """Final value (a number) or bounds ``(lower, upper)`` of a variable."""
        self._check_variable(name)
        interval = self._interval(value, f"final value of {name!r}")
        self.final_bounds[name] = self._within_physical_range(
            name, interval, f"final value of {name!r}")
        return self

    def set_guess(self, name: str, value: ArrayLike,
                  times: ArrayLike | None = None) -> OptimalControlProblem:
        """Initial guess of a variable: a constant, or samples at ``times``."""
        self._check_variable(name)
        values = np.asarray(value, dtype=float).reshape(-1)
        if times is None:
            if values.size != 1:
                raise ValueError("give times with a guess of several values")
            times = np.array([self.t_initial, self._final_time_guess()])
            values = np.repeat(values, 2)
        self.guesses[name] = (np.asarray(times, dtype=float).reshape(-1), values)
        return self

    def set_nominal(self, name: str, value: float,
                    rate: float | None = None) -> OptimalControlProblem:
        """The typical magnitude of a state, algebraic or control (and of a
        state's rate) for ``solve(scaling='nominal')``, instead of the one
        derived from the guess and bounds (:mod:`ocp.scaling`); both must be
        in (0, inf).  Numbers only: no rebuild is needed."""
        kind = self._check_variable(name)
        value = check_nominal(name, value)
        if rate is not None:
            if kind != "x":
                raise ValueError(f"{name!r} is not a state: it has no rate to scale")
            self.nominals[("rate", name)] = check_nominal(f"rate of {name}", rate)
        self.nominals[name] = value
        return self

    def set_parameter(self, name: str, value: float) -> OptimalControlProblem:
        """The value of a fixed DAE parameter (a fixed point's coordinate, a
        material property symbol not estimated); no rebuild is needed."""
        names = self.dae.parameter_names
        if name not in names:
            raise ValueError(f"unknown parameter {name!r}; parameters are {names}")
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
        self.parameter_values[names.index(name)] = value
        return self

    def estimate_parameter(self, name: str, lower: float, upper: float,
                           guess: float | None = None) -> OptimalControlProblem:
        """Make the DAE parameter ``name`` (e.g. a material property symbol) a
        decision variable in ``[lower, upper]``; ``guess`` defaults to the
        model's value, clamped to the bounds.  ``solution.parameters[name]``
        holds the estimate."""
        names = self.dae.parameter_names
        if name not in names:
            raise ValueError(f"unknown parameter {name!r}; parameters are {names}")
        lo, hi = self._interval((lower, upper), f"bounds of parameter {name!r}")
        if guess is None:
            guess = min(max(float(self.parameter_values[names.index(name)]), lo), hi)
        elif not lo <= float(guess) <= hi:
            raise ValueError(f"guess {guess!r} of parameter {name!r} is outside [{lo}, {hi}]")
        self.estimated[name] = (lo, hi, float(guess))
        return self

    # -- goals and constraints --------------------------------------------------
    def add_goal(self, goal: Goal) -> Goal:
        """Add ``goal`` to the objective; returns it."""
        self.goals.append(goal)
        return goal

    def minimize_final_time(self, weight: float = 1.0) -> FinalTime:
        """Add the duration (free final time only) to the objective."""
        if not isinstance(self.t_final, FreeTime):
            raise ValueError("minimize_final_time needs a free final time (t_final=FreeTime(...))")
        return self.add_goal(FinalTime(weight))

    def minimize_effort(self, weight: float = 1.0,
                        controls: Iterable[str] | None = None) -> Effort:
        """Add the integral of the squared ``controls`` (default: all) to the objective."""
        return self.add_goal(Effort(controls, weight))

    def track(self, name: str, times: ArrayLike, values: ArrayLike,
              weight: float = 1.0) -> Tracking:
        """Track a state, control (e.g. an excitation from EMG) or output;
        :meth:`set_reference` changes the values later without a rebuild."""
        self.dae.index(name)
        return self.add_goal(Tracking(name, times, values, weight))

    def set_reference(self, name: str | Tracking, values: ArrayLike,
                      times: ArrayLike | None = None) -> Tracking:
        """New reference ``values`` of the tracking goal of ``name`` (or the
        goal itself): at the same sample times, no rebuild is needed; with
        other ``times`` the next solve rebuilds."""
        goals = [g for g in self.goals if isinstance(g, Tracking) and (g is name or
                                                                       g.variable == name)]
        if len(goals) != 1:
            tracked = [g.variable for g in self.goals if isinstance(g, Tracking)]
            raise ValueError(f"{len(goals)} tracking goals of {name!r}; tracked are {tracked}")
        goals[0].set_reference(goals[0].times if times is None else times, values)
        return goals[0]

    def add_integral_cost(self, integrand: PointFunction, weight: float = 1.0,
                          name: str = "integral") -> Integral:
        """``integrand(values)`` integrated over the horizon."""
        return self.add_goal(Integral(integrand, weight, name))

    def add_endpoint_cost(self, function: PointFunction, at: str = "initial",
                          weight: float = 1.0, name: str = "endpoint") -> Endpoint:
        """Add ``function(values)`` at the ``at`` ('initial' or 'final') point to the
        objective."""
        return self.add_goal(Endpoint(function, at, weight, name))

    def add_path_constraint(self, function: PointFunction, lower: ArrayLike = 0.0,
                            upper: ArrayLike = 0.0) -> None:
        """``lower <= function(values) <= upper`` at every point that has
        controls (all but Radau's initial point).  An exception raised by
        ``function`` (a misspelled name, say) propagates."""
        self.constraints.append(("path", function, lower, upper))

    def add_initial_constraint(self, function: PointFunction, lower: ArrayLike = 0.0,
                               upper: ArrayLike = 0.0) -> None:
        """``lower <= function(values) <= upper`` at the initial point."""
        self.constraints.append(("initial", function, lower, upper))

    def add_final_constraint(self, function: PointFunction, lower: ArrayLike = 0.0,
                             upper: ArrayLike = 0.0) -> None:
        """``lower <= function(values) <= upper`` at the final point."""
        self.constraints.append(("final", function, lower, upper))

    # -- building ---------------------------------------------------------------
    def _final_time_guess(self):
        return self.t_final.guess if isinstance(self.t_final, FreeTime) else self.t_final

    def _structure_key(self):
        """What the symbolic NLP depends on; numbers that are only bounds,
        guesses or parameter values are not part of it."""
        fixed_time = None if isinstance(self.t_final, FreeTime) else self.t_final
        return (self.intervals, id(self.transcription), repr(self.transcription),
                self.t_initial, fixed_time, tuple(self.estimated),
                tuple((id(goal), goal.structure_key()) for goal in self.goals),
                tuple((where, id(function), np.asarray(lower).tobytes(),
                       np.asarray(upper).tobytes())
                      for where, function, lower, upper in self.constraints))

    def _transcribe(self):
        """The discretization; ``p`` holds the estimated parameters' symbols
        and, for the fixed ones, entries of the NLP's parameter vector."""
        sym = self.transcription.symbol_type(self.dae, self.intervals)
        self._parameter_symbols = {name: sym.sym(name) for name in self.estimated}
        if isinstance(self.t_final, FreeTime):
            tf = sym.sym("t_final")
            duration = tf - self.t_initial
        else:
            tf = None
            duration = self.t_final - self.t_initial
        trajectory = Trajectory(self.dae, None, duration, sym(0, 1))
        fixed = trajectory.parameter("dae_parameters", lambda: self.parameter_values)
        p = ca.vertcat(sym(0, 1), *[self._parameter_symbols.get(name, fixed[i])
                                      for i, name in enumerate(self.dae.parameter_names)])
        trajectory.p = p
        disc = self.transcription.discretize(self.dae, self.intervals, self.t_initial, duration, p)
        disc.residual_constraints(self.dae, p)
        trajectory.disc = disc
        return disc, tf, trajectory

    def _symbolic_nlp(self) -> TranscribedNLP:
        """The transcribed NLP, rebuilt only when its structure changed."""
        key = self._structure_key()
        if self._nlp is not None and self._nlp.structure_key == key:
            return self._nlp
        disc, tf, trajectory = self._transcribe()
        blocks = list(disc.variables)
        w = [b[1] for b in blocks]
        if tf is not None:
            w.append(tf)
        w += list(self._parameter_symbols.values())
        g = list(disc.constraints)
        lbg = [np.zeros(c.numel()) for c in g]
        ubg = [np.zeros(c.numel()) for c in g]
        for expr, lower, upper in self._constraint_terms(trajectory):
            g.append(expr), lbg.append(lower), ubg.append(upper)
        goal_values, objective = self._objective_terms(trajectory)
        self._nlp = TranscribedNLP(
            disc=disc, trajectory=trajectory, tf=tf, w=ca.vertcat(*w), g=ca.vertcat(*g),
            f=objective, lbg=np.concatenate(lbg) if lbg else np.zeros(0),
            ubg=np.concatenate(ubg) if ubg else np.zeros(0), goal_values=goal_values,
            blocks=blocks, parameters=dict(self._parameter_symbols), structure_key=key)
        return self._nlp

    def _constraint_terms(self, trajectory: Trajectory) -> list:
        """The added constraints on ``trajectory``'s points, as
        ``[(expression, lower bounds, upper bounds)]``, one per place."""
        sym = trajectory.symbols
        terms = []
        for where, function, lower, upper in self.constraints:
            if where == "initial":
                places = [trajectory.initial()]
            elif where == "final":
                places = [trajectory.final()]
            else:
                places = [trajectory.at(pt) for pt in trajectory.disc.points if pt.u is not None]
            for values in places:
                expr = sym(function(values))
                terms.append((expr, np.full(expr.numel(), lower, dtype=float),
                              np.full(expr.numel(), upper, dtype=float)))
        return terms

    def _objective_terms(self, trajectory: Trajectory) -> tuple[list, Symbolic]:
        """Each goal's value on ``trajectory`` and the weighted objective."""
        sym = trajectory.symbols
        goal_values = [sym(goal.value(trajectory)) for goal in self.goals]
        objective = sum((goal.weight * value for goal, value in zip(self.goals, goal_values)),
                        sym(0))
        return goal_values, objective

    def _variable_bounds(self, kind, tau, n):
        names = {"x": self.dae.state_names, "z": self.dae.algebraic_names,
                 "u": self.dae.input_names}.get(kind)
        lower, upper = np.full(n, -math.inf), np.full(n, math.inf)
        if names is None:
            return lower, upper
        for i, name in enumerate(names):
            for table, applies in ((self.physical_bounds, True), (self.bounds, True),
                                   (self.initial_bounds, tau == 0.0),
                                   (self.final_bounds, tau == 1.0)):
                if applies and name in table:
                    lower[i] = max(lower[i], table[name][0])
                    upper[i] = min(upper[i], table[name][1])
            if lower[i] > upper[i]:
                raise ValueError(f"bounds of {name!r} at tau = {tau} are empty: "
                                 f"[{lower[i]}, {upper[i]}]")
        return lower, upper

    def _default_guess(self, kind, tau, n):
        if kind == "xdot":
            return self._rate_guess(tau, n)
        names = {"x": self.dae.state_names, "z": self.dae.algebraic_names,
                 "u": self.dae.input_names}.get(kind)
        if names is None:
            return np.zeros(n)
        defaults = {"x": self.dae.x0, "z": self.dae.z0,
                    "u": np.zeros(self.dae.nu)}[kind]
        t = self.t_initial + tau * (self._final_time_guess() - self.t_initial)
        guess = np.array(defaults, dtype=float)
        lower, upper = self._variable_bounds(kind, tau, n)
        for i, name in enumerate(names):
            if name in self.guesses:
                times, values = self.guesses[name]
                guess[i] = np.interp(t, times, values)
                continue
            start = self.initial_bounds.get(name)
            end = self.final_bounds.get(name)
            if start and end and start[0] == start[1] and end[0] == end[1]:
                guess[i] = start[0] + tau * (end[0] - start[0])
            elif start and start[0] == start[1]:
                guess[i] = start[0]
            elif kind == "u" and np.isfinite(lower[i]) and np.isfinite(upper[i]):
                guess[i] = 0.5 * (lower[i] + upper[i])      # mid-range control
        return np.minimum(np.maximum(guess, lower), upper)

    def _rate_guess(self, tau, n):
        """The guessed rates: the time derivative of a state's ``set_guess``
        samples, 0 for the other states (a guess consistent with the guessed
        motion)."""
        rates = np.zeros(n)
        t = self.t_initial + tau * (self._final_time_guess() - self.t_initial)
        for i, name in enumerate(self.dae.state_names[:n]):
            if name in self.guesses and self.guesses[name][0].size > 1:
                times, values = self.guesses[name]
                rates[i] = np.interp(t, times, np.gradient(values, times))
        return rates

    def guess_from_static_optimization(self, motion: Iterable[str] | None = None,
                                       samples: int | None = None) -> StaticGuess:
        """Guess the states, algebraics and controls that are not part of
        the guessed ``motion`` (default: the states with a ``set_guess``) by
        the muscle-redundancy problem along it: least squares excitations
        with every muscle's equilibrium solved (:mod:`ocp.static_guess`).
        Sets those guesses and returns the :class:`~ocp.static_guess.StaticGuess`;
        raises :class:`~ocp.static_guess.StaticGuessError` (setting
        nothing) when it does not succeed."""
        return static_optimization_guess(self, motion, samples)

    def _numeric(self, nlp):
        """Bounds and default guess of the decision variables, from the
        problem's current numbers."""
        lbw, ubw, w0 = [], [], []
        for kind, symbol, tau in nlp.blocks:
            lo, hi = self._variable_bounds(kind, tau, symbol.numel())
            lbw.append(lo), ubw.append(hi)
            w0.append(self._default_guess(kind, tau, symbol.numel()))
        if nlp.tf is not None:
            lo, hi = self.t_final.bounds(self.t_initial)
            lbw.append([lo]), ubw.append([hi])
            w0.append([min(max(self.t_final.guess, lo), hi)])
        for name in nlp.parameters:
            lo, hi, guess = self.estimated[name]
            lbw.append([lo]), ubw.append([hi]), w0.append([guess])
        return np.concatenate(lbw), np.concatenate(ubw), np.concatenate(w0)

    def build(self) -> dict:
        """Transcribe the problem into an NLP (or reuse the kept one); returns
        the symbolic pieces with the current bounds (``lbw``, ``ubw``,
        ``lbg``, ``ubg``), default guess ``w0`` and parameter values ``p``."""
        nlp = self._symbolic_nlp()
        lbw, ubw, w0 = self._numeric(nlp)
        return dict(nlp=nlp, disc=nlp.disc, trajectory=nlp.trajectory, tf=nlp.tf, w=nlp.w,
                    g=nlp.g, f=nlp.f, lbw=lbw, ubw=ubw, w0=w0, lbg=nlp.lbg, ubg=nlp.ubg,
                    p=nlp.parameter_values(), goal_values=nlp.goal_values, blocks=nlp.blocks,
                    parameters=dict(nlp.parameters))

    # -- solving ---------------------------------------------------------------
    def solve(self, initial_guess: Solution | None = None, quiet: bool = False,
              tolerance: float = 1e-6, constraint_tolerance: float | None = None,
              max_iterations: int = 3000, solver: str = "ipopt", options: dict | None = None,
              raise_on_failure: bool = True, expand: bool = False,
              scaling: str = "none", derivatives: str = "auto", threads: int = 1,
              compiled: bool = False, barrier_update: str = "adaptive",
              polish: str = "none") -> Solution:
        """Solve with Ipopt (exact Hessian) and return a :class:`Solution`.

        ``tolerance`` is the optimality tolerance; ``constraint_tolerance``
        (default ``min(tolerance, 1e-6)``) the largest constraint or bound
        violation a solution may have: both must be in (0, inf)
        (:class:`~ocp.settings.SolverSettings`).  A solve counts as a success
        only when the solver reports success *and* the final iterate satisfies
        every constraint within ``constraint_tolerance``; otherwise
        :class:`SolveError` is raised with the status and the last iterate
        (``raise_on_failure=False`` returns it instead).

        The objective is scaled by the number of mesh intervals for the
        solver, so that the stopping test means the same on every mesh
        (:class:`~ocp.settings.SolverSettings`, ``objective_scaling``); the
        returned objective and goals are unscaled.

        ``initial_guess`` may be an earlier solution, also on another mesh or
        with another transcription: its trajectories are interpolated onto this
        mesh in normalized time.  Unless ``quiet``, Ipopt prints each iteration.
        The NLP and the solver are kept for the next solve (see the class);
        ``stats['build_time']`` is 0 when nothing had to be built.
        ``expand=True`` turns the problem's MX graph into one SX graph before
        solving; slower to build and, on the problems measured so far, not
        faster overall.  ``scaling='nominal'`` divides every variable by a
        nominal value for the solver (:mod:`ocp.scaling`,
        :meth:`set_nominal`); ``'nominal+constraints'`` also divides each
        constraint row by its nominal size (from the constraint Jacobian at
        the guess; Ipopt's constraint tolerance then applies to the scaled
        rows, and the returned solution is checked on the unscaled ones);
        'none' (default) leaves them as they are.
        ``derivatives='pointwise'`` gives Ipopt the Jacobian and Hessian
        assembled from the model residual's sparse per-point derivatives
        (:mod:`ocp.pointwise`; same solution, far fewer operations on large
        models), evaluated on ``threads`` threads and, with
        ``compiled=True``, as C compiled once and cached on disk
        (:mod:`ocp.compiled`); 'automatic' differentiates the whole NLP with
        CasADi; 'auto' (default) is 'pointwise' with Ipopt on a collocation
        transcription, else 'automatic'.
        ``solver='fatrop'`` solves the same NLP with CasADi's fatrop, a
        Riccati-based interior point solver, in stage form
        (:mod:`ocp.stagewise`): Hermite-Simpson only, no estimated
        parameters, goals that are sums of per-point terms, automatic
        derivatives; its iterate is mapped back onto this NLP's variables and
        checked there.  Other ``solver`` names go to ``casadi.nlpsol`` with the
        NLP as it is.
        ``barrier_update`` is Ipopt's barrier strategy: 'adaptive' (default),
        'probing', 'monotone' or 'predictor-corrector'
        (:data:`~ocp.settings.BARRIER_UPDATES`).
        ``polish='active-set'`` (Ipopt only; default 'none') finishes, once
        the set of variables at their bounds has settled, with those fixed
        and the other bounds dropped, and accepts that point only if it is a
        KKT point of the full problem (:mod:`ocp.active_set`; measured with
        ``barrier_update='predictor-corrector'``, README "Many muscles");
        ``stats['polish']`` reports the attempts, and ``iterations`` counts
        Ipopt's and the restricted solves' together.
        """
        settings = SolverSettings(tolerance, constraint_tolerance, max_iterations, solver, quiet,
                                  expand, options or {}, objective_scaling=self.intervals,
                                  scaling=scaling, derivatives=derivatives, threads=threads,
                                  compiled=compiled, barrier_update=barrier_update,
                                  polish=polish)
        start = time.perf_counter()
        stagewise = settings.solver == FATROP
        if stagewise:
            check_stage_form(self)
        nlp = self._symbolic_nlp()
        if stagewise:
            stages = stage_form(self, nlp)
            solver_fn, _ = stages.solver(settings)
        else:
            solver_fn, _ = nlp.solver(settings)
        build_time = time.perf_counter() - start
        lbw, ubw, w0 = self._numeric(nlp)
        if initial_guess is not None:
            w0 = self._guess_from(initial_guess, nlp)
        parameters = nlp.parameter_values()
        nominal = self._nominal_values(nlp, w0, lbw, ubw, settings.scaling)
        if stagewise:
            w_opt, stats = stages.solve(solver_fn, w0, lbw, ubw, parameters, nominal, settings)
            objective, g_opt = nlp.evaluate(w_opt, parameters)
        else:
            w_opt, objective, g_opt, stats = self._solve_transcribed(
                nlp, settings, solver_fn, w0, lbw, ubw, parameters, nominal)
        violation = TranscribedNLP.violation(w_opt, g_opt, lbw, ubw, nlp.lbg, nlp.ubg)
        stats.update(build_time=build_time, constraint_violation=violation,
                     constraint_tolerance=settings.constraint_tolerance,
                     solver_success=bool(stats.get("success", False)))
        if stats["solver_success"] and not violation <= settings.constraint_tolerance:
            stats["success"] = False
            stats["return_status"] = (f"{stats.get('return_status', 'unknown')}, but the "
                                      f"constraint violation {violation:.3g} exceeds "
                                      f"constraint_tolerance {settings.constraint_tolerance:.3g}")
        stats["wall_time"] = time.perf_counter() - start
        solution = Solution.from_nlp(self, nlp, w_opt, parameters, objective, stats)
        if not stats.get("success", False) and raise_on_failure:
            raise SolveError(stats.get("return_status", "unknown"), solution)
        return solution

    def _solve_transcribed(self, nlp, settings, solver_fn, w0, lbw, ubw, parameters, nominal):
        """Solve the transcribed NLP itself (every solver but fatrop); returns
        the variables, objective, constraint values and solver statistics."""
        rows = np.ones(len(nlp.lbg))
        solver_parameters = parameters if settings.scaling == "none" else \
            np.concatenate([parameters, nominal])
        if settings.scaling == "nominal+constraints":
            rows = constraint_nominal_values(nlp.constraint_jacobian(w0, parameters), nominal,
                                             residual_rows(nlp.disc, self.dae.nx + self.dae.nz))
            solver_parameters = np.concatenate([solver_parameters, rows])
        bounds = {"lbx": lbw / nominal, "ubx": ubw / nominal,
                  "lbg": nlp.lbg / rows, "ubg": nlp.ubg / rows}
        polish = nlp.polish(settings)
        if polish is not None:
            polish.prepare(solver_parameters, **bounds)
        result = solver_fn(x0=w0 / nominal, p=solver_parameters, **bounds)
        stats = dict(solver_fn.stats())
        if polish is not None:
            stats = polished_stats(stats, polish)
            result = polish.result or result
        w_opt = np.asarray(result["x"]).ravel() * nominal
        return (w_opt, float(result["f"]), np.asarray(result["g"]).ravel() * rows, stats)

    def _nominal_values(self, nlp, w0, lbw, ubw, scaling):
        """The solver's variable scale ``D`` (ones if ``scaling='none'``)."""
        if scaling == "none":
            return np.ones(len(w0))
        names = {"x": self.dae.state_names, "z": self.dae.algebraic_names,
                 "u": self.dae.input_names}
        duration = self._final_time_guess() - self.t_initial
        return nominal_values(nlp.blocks, len(w0), names, duration, w0, lbw, ubw, self.nominals)

    def _guess_from(self, solution, nlp):
        """Interpolate an earlier solution onto this problem's variables."""
        tf_guess = solution.t_final
        guess = []
        for kind, symbol, tau in nlp["blocks"]:
            series = solution.series(kind)
            taus = solution.normalized_time(kind)
            if series is None or len(taus) == 0:
                guess.append(np.zeros(symbol.numel()))
                continue
            guess.append(np.array([np.interp(tau, taus, series[:, i])
                                   for i in range(series.shape[1])]))
        if nlp["tf"] is not None:
            lo, hi = self.t_final.bounds(self.t_initial)
            guess.append([min(max(tf_guess, lo), hi)])
        for name in nlp["parameters"]:
            lo, hi, default = self.estimated[name]
            value = getattr(solution, "parameters", {}).get(name, default)
            guess.append([min(max(value, lo), hi)])
        return np.concatenate(guess)
