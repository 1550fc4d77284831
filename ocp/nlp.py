"""The transcribed NLP of an optimal control problem, kept for solving again.

Everything symbolic is built once: decision variables ``w``, constraints
``g``, objective ``f`` and a parameter vector ``P`` (the DAE's fixed
parameter values, tracking references).  Bounds, guesses and the values of
``P`` are numbers supplied at each solve, so a new reference, parameter
value, bound or initial state needs no new NLP and no new solver.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from symmuscle import solver_blas

if TYPE_CHECKING:
    from .active_set import ActiveSetPolish
    from .settings import SolverSettings


class TranscribedNLP:
    """The symbolic NLP and the solvers built for it (one per set of options)."""

    def __init__(self, *, disc, trajectory, tf, w, g, f, lbg, ubg, goal_values, blocks,
                 parameters, structure_key):
        self.disc, self.trajectory, self.tf = disc, trajectory, tf
        self.w, self.g, self.f = w, g, f
        self.lbg, self.ubg = lbg, ubg
        self.goal_values, self.blocks = goal_values, blocks
        self.parameters = parameters            # estimated parameter name -> symbol
        self.structure_key = structure_key
        self.symbols = trajectory.symbols       # casadi.SX or casadi.MX
        self.P = ca.vertcat(self.symbols(0, 1), *[symbol for symbol, _ in trajectory.parameters])
        self._solvers = {}
        self._polishes = {}
        self._evaluators = {}

    def __getitem__(self, key):
        """Dictionary-style access to the attributes (``nlp["w"]``)."""
        return getattr(self, key)

    def parameter_values(self) -> np.ndarray:
        """The current numeric value of ``P``."""
        values = [np.asarray(value(), dtype=float).reshape(-1)
                  for _, value in self.trajectory.parameters]
        return np.concatenate(values) if values else np.zeros(0)

    def solver(self, settings: SolverSettings) -> tuple[ca.Function, float]:
        """A ``casadi.nlpsol`` for these settings, built on first use; returns
        ``(solver, seconds spent building it now)``."""
        key = settings.key()
        if key in self._solvers:
            return self._solvers[key], 0.0
        start = time.perf_counter()
        solver_blas.ensure_default_threads()
        options = settings.nlpsol_options()
        collocation = bool(self.disc.residual_points) and self.disc.residual is not None
        if settings.resolved_derivatives(collocation) == "pointwise":
            from .pointwise import pointwise_options

            options.update(pointwise_options(self, settings))
        problem = self._problem(settings.scaling)
        polish = None
        if settings.polish == "active-set":
            polish = self._active_set_polish(settings, problem, options)
            options = {**options, "iteration_callback": polish.callback}
        solver = ca.nlpsol("ocp", settings.solver, problem, options)
        self._solvers[key] = solver
        self._polishes[key] = polish
        return solver, time.perf_counter() - start

    def polish(self, settings: SolverSettings) -> ActiveSetPolish | None:
        """The :class:`~ocp.active_set.ActiveSetPolish` of the solver for
        ``settings`` (built by :meth:`solver`), or None without one."""
        return self._polishes.get(settings.key())

    @staticmethod
    def _active_set_polish(settings, problem, options):
        """The restricted solver (the same problem, functions and options, a
        warm start and a short iteration cap) wrapped for ``polish='active-set'``."""
        from .active_set import RESTRICTED_ITERATIONS, ActiveSetPolish

        ipopt = {**options.get("ipopt", {}), "max_iter": RESTRICTED_ITERATIONS,
                 "warm_start_init_point": "yes", "print_level": 0, "sb": "yes"}
        restricted = ca.nlpsol("ocp_restricted", settings.solver, problem,
                               {**options, "ipopt": ipopt, "print_time": False,
                                "show_eval_warnings": False})
        sizes = (problem["x"].numel(), problem["g"].numel(), problem["p"].numel())
        return ActiveSetPolish(restricted, sizes, settings.tolerance,
                               settings.constraint_tolerance, settings.objective_scaling,
                               quiet=settings.quiet)

    def _problem(self, scaling):
        """The ``nlpsol`` problem.  With ``scaling='nominal'`` its variables
        are ``w / D`` and its parameters ``(P, D)``: the nominal values ``D``
        (:mod:`ocp.scaling`) are numbers of each solve, not of the graph.
        ``'nominal+constraints'`` also divides the constraints by their
        row nominals ``G``, parameters ``(P, D, G)``."""
        if scaling == "none":
            return {"x": self.w, "p": self.P, "f": self.f, "g": self.g}
        n = self.w.numel()
        scaled, nominal = self.symbols.sym("w_scaled", n), self.symbols.sym("nominal", n)
        unscaled = ca.Function("unscaled_nlp", [self.w, self.P], [self.f, self.g])
        f, g = unscaled.call([nominal * scaled, self.P], True, False)   # inlined
        parameters = [self.P, nominal]
        if scaling == "nominal+constraints":
            rows = self.symbols.sym("constraint_nominal", self.g.numel())
            g = g / rows
            parameters.append(rows)
        return {"x": scaled, "p": ca.vertcat(*parameters), "f": f, "g": g}

    def constraint_jacobian(self, w: np.ndarray, parameters: np.ndarray) -> ca.DM:
        """The sparse Jacobian ``dg/dw`` at ``w`` (its function built on first use)."""
        function = self.cached("constraint_jacobian", lambda: ca.Function(
            "constraint_jacobian", [self.w, self.P], [ca.jacobian(self.g, self.w)]))
        return function(w, parameters)

    def evaluate(self, w: np.ndarray, parameters: np.ndarray) -> tuple[float, np.ndarray]:
        """The objective and the constraint values at ``w``."""
        function = self.cached("objective_and_constraints", lambda: ca.Function(
            "objective_and_constraints", [self.w, self.P], [self.f, self.g]))
        f, g = function(w, parameters)
        return float(f), np.asarray(g).ravel()

    def cached(self, name: str, make: Callable[[], Any]) -> Any:
        """``make()`` on first use, the same object after (evaluation
        functions of the solution, say)."""
        if name not in self._evaluators:
            self._evaluators[name] = make()
        return self._evaluators[name]

    @staticmethod
    def violation(w: np.ndarray, g: np.ndarray, lbw: np.ndarray, ubw: np.ndarray,
                  lbg: np.ndarray, ubg: np.ndarray) -> float:
        """The largest violation of a variable bound or constraint at ``w``."""
        parts = [np.maximum(lbw - w, 0), np.maximum(w - ubw, 0),
                 np.maximum(lbg - g, 0), np.maximum(g - ubg, 0)]
        worst = max((float(np.max(part)) for part in parts if part.size), default=0.0)
        return worst if np.all(np.isfinite(g)) and np.all(np.isfinite(w)) else float("inf")
