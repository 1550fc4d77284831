"""Solver settings: validated tolerances and the Ipopt options they mean."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

#: The constraint tolerance when none is given: never looser than this,
#: whatever the optimality tolerance.
DEFAULT_CONSTRAINT_TOLERANCE = 1e-6


def _positive_finite(value, name):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in (0, inf), got {value!r}") from None
    if not (number > 0 and math.isfinite(number)):
        raise ValueError(f"{name} must be in (0, inf), got {value!r}")
    return number


#: Accepted values of ``scaling`` (:mod:`ocp.scaling`).
SCALINGS = ("none", "nominal", "nominal+constraints")


def check_scaling(scaling: str) -> str:
    """``scaling`` if it is one of :data:`SCALINGS`, else ``ValueError``."""
    if scaling not in SCALINGS:
        raise ValueError(f"scaling must be one of {SCALINGS}, got {scaling!r}")
    return scaling


def check_nominal(name: str, value: float) -> float:
    """A nominal value of variable ``name``: a float in (0, inf)."""
    return _positive_finite(value, f"nominal value of {name!r}")


@dataclass(frozen=True)
class SolverSettings:
    """What a solve is asked to achieve.

    * ``tolerance``: optimality (Ipopt's overall, dual-infeasibility and
      complementarity tolerances, and their acceptable levels);
    * ``constraint_tolerance``: the largest constraint violation a returned
      solution may have (default: ``min(tolerance, 1e-6)``), checked again on
      the final iterate after the solver reports success;
    * ``max_iterations``: an integer >= 0;
    * ``solver``: a CasADi ``nlpsol`` plugin ('ipopt' by default);
    * ``options``: extra ``nlpsol`` options, merged over the ones derived here
      (a nested dict such as ``{"ipopt": {...}}`` updates that dict);
    * ``scaling``: 'none', 'nominal' (variables divided by nominal
      values, :mod:`ocp.scaling`) or 'nominal+constraints' (and each
      constraint row by its nominal size);
    * ``objective_scaling``: Ipopt's ``obj_scaling_factor``.  A transcribed
      problem passes its number of mesh intervals N: every per-point entry of
      the Lagrangian gradient carries a quadrature weight h ~ T/N, so an
      absolute stopping test on it loosens the pointwise optimality
      conditions by N as the mesh is refined (the hanging muscle once
      "converged" to t_f = 0.204 s at N = 1000 instead of 0.066 s).  Scaling
      the objective by N measures those conditions independently of the mesh.
    """

    tolerance: float = 1e-6
    constraint_tolerance: float | None = None
    max_iterations: int = 3000
    solver: str = "ipopt"
    quiet: bool = False
    expand: bool = False
    options: dict = field(default_factory=dict)
    objective_scaling: float = 1.0
    scaling: str = "none"

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "tolerance", _positive_finite(self.tolerance, "tolerance"))
        if self.constraint_tolerance is None:
            set_(self, "constraint_tolerance",
                 min(self.tolerance, DEFAULT_CONSTRAINT_TOLERANCE))
        else:
            set_(self, "constraint_tolerance",
                 _positive_finite(self.constraint_tolerance, "constraint_tolerance"))
        if isinstance(self.max_iterations, bool) or int(self.max_iterations) != \
                self.max_iterations or self.max_iterations < 0:
            raise ValueError(f"max_iterations must be an integer in [0, inf), "
                             f"got {self.max_iterations!r}")
        set_(self, "max_iterations", int(self.max_iterations))
        if not isinstance(self.solver, str) or not ca.has_nlpsol(self.solver):
            raise ValueError(f"solver must be an available casadi nlpsol plugin such as "
                             f"'ipopt', got {self.solver!r}")
        set_(self, "options", dict(self.options or {}))
        set_(self, "objective_scaling",
             _positive_finite(self.objective_scaling, "objective_scaling"))
        check_scaling(self.scaling)

    def nlpsol_options(self) -> dict:
        """The options passed to ``casadi.nlpsol``."""
        opts = {}
        if self.solver == "ipopt":
            ipopt = {"max_iter": self.max_iterations, "print_level": 0 if self.quiet else 5,
                     "mu_strategy": "adaptive", "constr_viol_tol": self.constraint_tolerance,
                     "acceptable_constr_viol_tol": self.constraint_tolerance,
                     "obj_scaling_factor": self.objective_scaling}
            for name in ("tol", "dual_inf_tol", "compl_inf_tol", "acceptable_tol",
                         "acceptable_dual_inf_tol", "acceptable_compl_inf_tol"):
                ipopt[name] = self.tolerance
            if self.quiet:
                ipopt["sb"] = "yes"
            opts = {"ipopt": ipopt, "print_time": not self.quiet}
        elif self.quiet:
            opts = {"print_time": False}
        opts["expand"] = self.expand
        for key, value in self.options.items():
            if isinstance(value, dict) and isinstance(opts.get(key), dict):
                opts[key] = {**opts[key], **value}
            else:
                opts[key] = value
        return opts

    def key(self) -> str:
        """A hashable summary: equal keys give the same solver."""
        return repr((self.scaling, sorted(self.nlpsol_options().items(),
                                          key=lambda item: item[0])))
