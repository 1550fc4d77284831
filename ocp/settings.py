"""Solver settings: validated tolerances and the Ipopt options they mean."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import casadi as ca

from .active_set import check_polish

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


#: Accepted values of ``derivatives`` (:mod:`ocp.pointwise`).
DERIVATIVES = ("auto", "automatic", "pointwise")

#: C compiler flags of ``compiled=True`` (:mod:`ocp.compiled`).
DEFAULT_COMPILE_FLAGS = ("-O1",)

#: Accepted values of ``scaling`` (:mod:`ocp.scaling`).
SCALINGS = ("none", "nominal", "nominal+constraints")


#: Accepted values of ``barrier_update``: Ipopt's barrier-parameter strategy
#: and, for the adaptive one, how it picks the next value (its ``mu_oracle``).
BARRIER_UPDATES = {
    "adaptive": {"mu_strategy": "adaptive"},                          # quality function
    "probing": {"mu_strategy": "adaptive", "mu_oracle": "probing"},   # Mehrotra's probing
    "monotone": {"mu_strategy": "monotone"},                          # Fiacco-McCormick
    # probing, and each step corrected by Mehrotra's second-order step
    "predictor-corrector": {"mu_strategy": "adaptive", "mu_oracle": "probing",
                            "corrector_type": "affine"},
}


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
    * ``solver``: a CasADi ``nlpsol`` plugin ('ipopt' by default; 'fatrop'
      gets the tolerances, the iteration cap and quiet, and the NLP in stage
      form, :mod:`ocp.stagewise`);
    * ``options``: extra ``nlpsol`` options, merged over the ones derived here
      (a nested dict such as ``{"ipopt": {...}}`` updates that dict);
    * ``scaling``: 'none', 'nominal' (variables divided by nominal
      values, :mod:`ocp.scaling`) or 'nominal+constraints' (and each
      constraint row by its nominal size);
    * ``barrier_update``: how Ipopt updates its barrier parameter, one of
      :data:`BARRIER_UPDATES`: 'adaptive' (default; the next value chosen by
      minimizing a quality function of the KKT error), 'probing' (adaptive,
      chosen by Mehrotra's probing heuristic from an affine-scaling step),
      'predictor-corrector' (probing, each step corrected by the affine
      step's second-order term, Ipopt's ``corrector_type='affine'``) or
      'monotone' (decreased only, from ``mu_init``).  On the many-muscle star
      'adaptive' sometimes raises the barrier near convergence and a huge
      step throws the iterate far off (hundreds of iterations to recover);
      'probing' did not, and 'predictor-corrector' took fewer iterations
      still (README, "Many muscles");
    * ``objective_scaling``: Ipopt's ``obj_scaling_factor``.  A transcribed
      problem passes its number of mesh intervals N: every per-point entry of
      the Lagrangian gradient carries a quadrature weight h ~ T/N, so an
      absolute stopping test on it loosens the pointwise optimality
      conditions by N as the mesh is refined (the hanging muscle once
      "converged" to t_f = 0.204 s at N = 1000 instead of 0.066 s).  Scaling
      the objective by N measures those conditions independently of the mesh;
    * ``derivatives``: 'automatic' (CasADi's AD of the whole NLP),
      'pointwise' (Ipopt's Jacobian and Hessian assembled from the sparse
      per-point derivatives of the model residual, :mod:`ocp.pointwise`;
      Ipopt and a collocation transcription only) or 'auto' (default:
      'pointwise' where it applies, else 'automatic'; see
      :meth:`resolved_derivatives`);
    * ``threads``: an integer >= 1, the threads evaluating the per-point
      derivatives ('pointwise' or 'auto' only);
    * ``compiled``: evaluate the per-point functions as C compiled with
      ``compile_flags`` ('pointwise' or 'auto' only, :mod:`ocp.compiled`), cached in
      ``cache_dir`` (default: :func:`ocp.compiled.default_cache_dir`);
    * ``polish``: 'none' (default) or 'active-set' (Ipopt only): once the
      set of variables at their bounds has settled, try to finish with those
      fixed and the other bounds dropped, accepting only a KKT point of the
      full problem (:mod:`ocp.active_set`).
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
    derivatives: str = "auto"
    threads: int = 1
    compiled: bool = False
    compile_flags: tuple = DEFAULT_COMPILE_FLAGS
    cache_dir: str | None = None
    barrier_update: str = "adaptive"
    polish: str = "none"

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
        if not isinstance(self.barrier_update, str) or self.barrier_update not in BARRIER_UPDATES:
            raise ValueError(f"barrier_update must be one of {tuple(BARRIER_UPDATES)}, "
                             f"got {self.barrier_update!r}")
        check_polish(self.polish)
        if self.polish != "none" and self.solver != "ipopt":
            raise ValueError(f"polish={self.polish!r} needs solver='ipopt', got {self.solver!r}")
        self._check_derivative_options()

    def _check_derivative_options(self):
        set_ = object.__setattr__
        if self.derivatives not in DERIVATIVES:
            raise ValueError(f"derivatives must be one of {DERIVATIVES}, "
                             f"got {self.derivatives!r}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, (int, float)) or \
                int(self.threads) != self.threads or self.threads < 1:
            raise ValueError(f"threads must be an integer in [1, inf), got {self.threads!r}")
        set_(self, "threads", int(self.threads))
        if not isinstance(self.compiled, bool):
            raise ValueError(f"compiled must be True or False, got {self.compiled!r}")
        if isinstance(self.compile_flags, str) or not all(
                isinstance(flag, str) for flag in self.compile_flags):
            raise ValueError(f"compile_flags must be a sequence of strings such as "
                             f"('-O1',), got {self.compile_flags!r}")
        set_(self, "compile_flags", tuple(self.compile_flags))
        if self.cache_dir is not None and not isinstance(self.cache_dir, (str, os.PathLike)):
            raise ValueError(f"cache_dir must be a directory path or None, "
                             f"got {self.cache_dir!r}")
        if self.derivatives == "automatic" and (self.threads > 1 or self.compiled):
            raise ValueError(f"threads={self.threads} and compiled={self.compiled} apply to "
                             "derivatives='pointwise' only; set derivatives='pointwise'")
        if self.derivatives == "pointwise" and self.solver != "ipopt":
            raise ValueError(f"derivatives='pointwise' needs solver='ipopt', "
                             f"got {self.solver!r}")

    def resolved_derivatives(self, collocation: bool) -> str:
        """'automatic' or 'pointwise' for an NLP that has residual points
        (``collocation``) or not: 'auto' is 'pointwise' with Ipopt on a
        collocation transcription (same solutions, far fewer operations on
        large models), else 'automatic'; ``ValueError`` if ``threads`` or
        ``compiled`` were asked for where pointwise derivatives do not apply."""
        if self.derivatives != "auto":
            return self.derivatives
        if self.solver == "ipopt" and collocation:
            return "pointwise"
        if self.threads > 1 or self.compiled:
            transcription = "collocation" if collocation else "no residual points"
            raise ValueError(f"threads={self.threads} and compiled={self.compiled} need "
                             "pointwise derivatives, which apply to solver='ipopt' with a "
                             f"collocation transcription; this problem has "
                             f"solver={self.solver!r} and {transcription}")
        return "automatic"

    def nlpsol_options(self) -> dict:
        """The options passed to ``casadi.nlpsol``."""
        opts = {}
        if self.solver == "ipopt":
            ipopt = {"max_iter": self.max_iterations, "print_level": 0 if self.quiet else 5,
                     **BARRIER_UPDATES[self.barrier_update],
                     "constr_viol_tol": self.constraint_tolerance,
                     "acceptable_constr_viol_tol": self.constraint_tolerance,
                     "obj_scaling_factor": self.objective_scaling}
            for name in ("tol", "dual_inf_tol", "compl_inf_tol", "acceptable_tol",
                         "acceptable_dual_inf_tol", "acceptable_compl_inf_tol"):
                ipopt[name] = self.tolerance
            if self.quiet:
                ipopt["sb"] = "yes"
            opts = {"ipopt": ipopt, "print_time": not self.quiet}
        elif self.solver == "fatrop":      # ocp.stagewise; fatrop has no objective scaling
            opts = {"fatrop": {"max_iter": self.max_iterations, "tol": self.tolerance,
                               "constr_viol_tol": self.constraint_tolerance,
                               "compl_inf_tol": self.tolerance,
                               "print_level": 0 if self.quiet else 5},
                    "print_time": not self.quiet}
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
        return repr((self.scaling, self.polish, self.derivatives, self.threads, self.compiled,
                     self.compile_flags, self.cache_dir, sorted(self.nlpsol_options().items(),
                                          key=lambda item: item[0])))
