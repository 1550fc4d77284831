"""Active-set polish of Ipopt's iterates: ``solve(polish='active-set')``.

An interior point method learns only gradually which bounds hold at the
optimum: on the many-muscle star about a third of the excitations end at 0,
and Ipopt, its barrier parameter already at its floor, finds them a few at a
time, each step cut short at the next one to reach its bound (README, "Many
muscles").  The polish takes over once the guess of that set has settled.

From iteration :data:`FIRST_ATTEMPT` on, whenever the number of variables
near a bound (within :data:`NEAR_BOUND` of its range) has changed by at most
:data:`SETTLED` over :data:`ATTEMPT_EVERY` iterations, the iterate goes to a
*restricted* problem: the variables (and inequality rows) near a bound are
fixed at it and every other bound is dropped, so that Ipopt solves an
equality-constrained problem by Newton's method, without a barrier.  Its
solution is a KKT point of the full problem when every free variable and row
lies within its bounds and every fixed one's multiplier has the sign of an
active bound (to the optimality tolerance, in the solver's scaled objective).
If it is not, the fixed set is corrected (the wrongly signed released, the
violated fixed) and solved again, for at most :data:`ROUNDS` rounds.  An
accepted point ends the solve; otherwise the interior point method goes on
from where it was, so a failed attempt costs only its restricted iterations,
and after :data:`FAILED_ATTEMPTS` of them no more are made (on Millard's
star, whose iterations do not go to the active set, every attempt failed).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

#: The polish names accepted by ``solve(polish=...)``.
POLISHES = ("none", "active-set")

FIRST_ATTEMPT = 20         # Ipopt iteration of the first attempt
ATTEMPT_EVERY = 5          # iterations between attempts, and the window of SETTLED
SETTLED = 0.02             # largest relative change of the near-bound count over that window
NEAR_BOUND = 1e-4          # "near": within this fraction of the range (or of max(1, |bound|))
ROUNDS = 10                # corrections of the fixed set per attempt
RESTRICTED_ITERATIONS = 10  # Ipopt iterations allowed for one restricted solve
FAILED_ATTEMPTS = 3        # attempts that may fail before the polish gives up on a solve


def check_polish(polish: str) -> str:
    """``polish`` if it is one of :data:`POLISHES`, else ``ValueError``."""
    if not isinstance(polish, str) or polish not in POLISHES:
        raise ValueError(f"polish must be one of {POLISHES}, got {polish!r}")
    return polish


@dataclass
class Bounds:
    """The bounds of one kind of entry (variables or constraint rows) and
    which of them the restricted problem fixes."""

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self):
        self.lower = np.asarray(self.lower, dtype=float).ravel()
        self.upper = np.asarray(self.upper, dtype=float).ravel()
        self.fixed = self.lower == self.upper
        self.bounded = ~self.fixed & (np.isfinite(self.lower) | np.isfinite(self.upper))
        width = self.upper - self.lower
        finite_bound = np.where(np.isfinite(self.lower), self.lower,
                                np.where(np.isfinite(self.upper), self.upper, 0.0))
        scale = np.where(np.isfinite(width), width, np.maximum(1.0, np.abs(finite_bound)))
        self.near = NEAR_BOUND * scale

    def near_bounds(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Masks of the entries near their lower and their upper bound."""
        at_lower = self.bounded & (values - self.lower < self.near)
        at_upper = self.bounded & ~at_lower & (self.upper - values < self.near)
        return at_lower, at_upper

    def restricted(self, at_lower: np.ndarray,
                   at_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the restricted problem: fixed entries kept, the chosen
        ones fixed at their bound, every other bound dropped."""
        lower = np.where(self.fixed, self.lower, -np.inf)
        upper = np.where(self.fixed, self.upper, np.inf)
        lower[at_lower] = upper[at_lower] = self.lower[at_lower]
        lower[at_upper] = upper[at_upper] = self.upper[at_upper]
        return lower, upper

    def corrections(self, values: np.ndarray, multipliers: np.ndarray, at_lower: np.ndarray,
                    at_upper: np.ndarray, value_tolerance: float,
                    multiplier_tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(release, fix_lower, fix_upper)`` masks: fixed entries whose
        multiplier pushes away from their bound, and free entries beyond a
        bound.  CasADi's multipliers are negative at an active lower bound and
        positive at an active upper one."""
        release = (at_lower & (multipliers > multiplier_tolerance)) | \
            (at_upper & (multipliers < -multiplier_tolerance))
        free = self.bounded & ~at_lower & ~at_upper
        fix_lower = free & (values < self.lower - value_tolerance)
        fix_upper = free & (values > self.upper + value_tolerance)
        return release, fix_lower, fix_upper

    def corrected(self, values: np.ndarray, multipliers: np.ndarray, at_lower: np.ndarray,
                  at_upper: np.ndarray, value_tolerance: float,
                  multiplier_tolerance: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """The fixed sets after :meth:`corrections`, and whether they changed."""
        release, fix_lower, fix_upper = self.corrections(
            values, multipliers, at_lower, at_upper, value_tolerance, multiplier_tolerance)
        changed = bool(release.any() or fix_lower.any() or fix_upper.any())
        return (at_lower & ~release) | fix_lower, (at_upper & ~release) | fix_upper, changed


@dataclass
class Attempt:
    """One attempt: the Ipopt iteration it started from, its rounds'
    restricted iterations and fixed counts, and whether it was accepted."""

    iteration: int
    iterations: list = field(default_factory=list)
    fixed: list = field(default_factory=list)
    accepted: bool = False

    def as_dict(self) -> dict:
        return {"iteration": self.iteration, "rounds": len(self.iterations),
                "iterations": list(self.iterations), "fixed": list(self.fixed),
                "accepted": self.accepted}


class ActiveSetPolish:
    """The restricted solver and the state of one solve's attempts; its
    :attr:`callback` is the main solver's ``iteration_callback``."""

    def __init__(self, restricted_solver: ca.Function, sizes: tuple[int, int, int],
                 tolerance: float, constraint_tolerance: float, objective_scaling: float,
                 quiet: bool = True):
        self.restricted_solver = restricted_solver
        self.quiet = quiet
        self.multiplier_tolerance = tolerance / objective_scaling
        self.constraint_tolerance = constraint_tolerance
        self.callback = _IterationCallback(self, *sizes)
        self.prepare(None, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0))

    def prepare(self, parameters: np.ndarray | None, lbx: np.ndarray, ubx: np.ndarray,
                lbg: np.ndarray, ubg: np.ndarray) -> None:
        """Set this solve's numbers (in the solver's units) and forget the last one."""
        self.parameters = parameters
        self.variables, self.rows = Bounds(lbx, ubx), Bounds(lbg, ubg)
        self.iteration, self.near_counts, self.last_attempt = -1, [], None
        self.attempts: list[Attempt] = []
        self.result: dict | None = None

    @property
    def iterations(self) -> int:
        """Restricted iterations spent in all attempts."""
        return sum(sum(attempt.iterations) for attempt in self.attempts)

    def summary(self) -> dict:
        return {"accepted": self.result is not None, "iterations": self.iterations,
                "attempts": [attempt.as_dict() for attempt in self.attempts]}

    def consider(self, iterate: dict) -> bool:
        """Called at every Ipopt iteration; True (stop Ipopt) once a polished
        point has been accepted."""
        self.iteration += 1
        x = np.asarray(iterate["x"]).ravel()
        at_lower, at_upper = self.variables.near_bounds(x)
        self.near_counts.append(int(at_lower.sum() + at_upper.sum()))
        if not self._due():
            return False
        self.last_attempt = self.iteration
        return self._attempt(iterate, at_lower, at_upper)

    def _due(self) -> bool:
        k = self.iteration
        if k < FIRST_ATTEMPT or len(self.near_counts) <= ATTEMPT_EVERY or self.near_counts[-1] == 0:
            return False
        if len(self.attempts) >= FAILED_ATTEMPTS:      # every earlier one failed
            return False
        if self.last_attempt is not None and k - self.last_attempt < ATTEMPT_EVERY:
            return False
        now, before = self.near_counts[-1], self.near_counts[-1 - ATTEMPT_EVERY]
        return abs(now - before) <= SETTLED * now

    def _attempt(self, iterate, x_lower, x_upper) -> bool:
        attempt = Attempt(self.iteration)
        self.attempts.append(attempt)
        accepted = self._rounds(attempt, iterate, x_lower, x_upper)
        if not self.quiet:
            print(f"active-set polish at iteration {attempt.iteration}: "
                  f"{attempt.fixed[0]} bounds fixed, {len(attempt.iterations)} rounds, "
                  f"{sum(attempt.iterations)} restricted iterations: "
                  + ("accepted" if accepted else "no KKT point found, Ipopt goes on"), flush=True)
        return accepted

    def _rounds(self, attempt, iterate, x_lower, x_upper) -> bool:
        g_lower, g_upper = self.rows.near_bounds(np.asarray(iterate["g"]).ravel())
        x = np.asarray(iterate["x"], dtype=float).ravel().copy()
        lam_x, lam_g = iterate["lam_x"], iterate["lam_g"]
        for _ in range(ROUNDS):
            lbx, ubx = self.variables.restricted(x_lower, x_upper)
            lbg, ubg = self.rows.restricted(g_lower, g_upper)
            x = np.clip(x, lbx, ubx)
            result = self.restricted_solver(x0=x, p=self.parameters, lbx=lbx, ubx=ubx,
                                            lbg=lbg, ubg=ubg, lam_x0=lam_x, lam_g0=lam_g)
            stats = self.restricted_solver.stats()
            attempt.iterations.append(int(stats["iter_count"]))
            attempt.fixed.append(int(x_lower.sum() + x_upper.sum() + g_lower.sum() + g_upper.sum()))
            if not stats["success"]:
                return False
            x, lam_x, lam_g = (np.asarray(result[name]).ravel() for name in ("x", "lam_x", "lam_g"))
            g = np.asarray(result["g"]).ravel()
            x_lower, x_upper, x_changed = self.variables.corrected(
                x, lam_x, x_lower, x_upper, 0.0, self.multiplier_tolerance)
            g_lower, g_upper, g_changed = self.rows.corrected(
                g, lam_g, g_lower, g_upper, self.constraint_tolerance, self.multiplier_tolerance)
            if not (x_changed or g_changed):
                attempt.accepted = True
                self.result = {"x": x, "f": float(result["f"]), "g": g,
                               "lam_x": lam_x, "lam_g": lam_g}
                return True
        return False


class _IterationCallback(ca.Callback):
    """Ipopt's ``iteration_callback``: hands each iterate to the polish and
    returns 1 (stop) once it has accepted a point."""

    def __init__(self, polish: ActiveSetPolish, variables: int, rows: int, parameters: int):
        ca.Callback.__init__(self)
        self.polish = polish
        self.sizes = {"x": variables, "f": 1, "g": rows, "lam_x": variables, "lam_g": rows,
                      "lam_p": parameters}
        self.construct("active_set_polish", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arguments):
        iterate = {name: arguments[i] for i, name in enumerate(ca.nlpsol_out())}
        return [1 if self.polish.consider(iterate) else 0]


def polished_stats(stats: dict, polish: ActiveSetPolish) -> dict:
    """The main solver's statistics with the polish's: ``iter_count`` counts
    the interior point and the restricted iterations (the former alone in
    ``interior_point_iterations``), ``polish`` the attempts; an accepted point
    is a success (Ipopt itself reports the requested stop)."""
    stats = dict(stats)
    stats["interior_point_iterations"] = stats.get("iter_count")
    stats["iter_count"] = (stats.get("iter_count") or 0) + polish.iterations
    stats["polish"] = polish.summary()
    if polish.result is not None:
        stats.update(success=True, return_status="Solve_Succeeded (active-set polish)")
    return stats
