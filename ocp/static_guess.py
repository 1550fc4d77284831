"""An initial guess consistent with a guessed motion: the muscle-redundancy
problem along it (static optimization with each muscle's equilibrium).

Given guessed trajectories of some states (the *motion*: positions and
velocities, say, from ``set_guess`` samples), :func:`static_optimization_guess`
finds at sample times ``t_0 < ... < t_M`` over the horizon the other states
(muscle lengths, activations, tendon forces), the algebraics and the
controls that minimize

    sum_k sum_i u_i(t_k)^2

subject to the DAE residual ``F(xdot, x, z, u, p, t_k) = 0`` at every sample,
where the motion's states and rates are the guessed ones (rates by
differentiating the guess) and the other states' rates are backward
differences ``(x(t_k) - x(t_{k-1})) / (t_k - t_{k-1})`` (zero at ``t_0``: a
muscle starts in static equilibrium).  Residual rows that depend on none of
the unknowns (``d position/dt = velocity``, fixed by the guessed motion) are
left out.  Within the problem's bounds, this is the force balance the
guessed motion needs, shared among redundant muscles by least squares
excitation, with every muscle's equilibrium solved: excitations, activations
and fibre lengths that agree with the motion and with each other.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from symmuscle import solver_blas

if TYPE_CHECKING:
    from .problem import OptimalControlProblem


class StaticGuessError(RuntimeError):
    """The static optimization did not succeed; ``result`` holds its last
    iterate (a :class:`StaticGuess`) and no guess was set."""

    def __init__(self, result):
        self.result = result
        super().__init__(f"the static-optimization guess did not succeed: {result.status} "
                         f"after {result.iterations} iterations; the last iterate is in .result")


@dataclass
class StaticGuess:
    """The static optimization's trajectories at ``times``: ``values[name]``
    for every unknown state, algebraic and control."""

    times: np.ndarray
    values: dict = field(default_factory=dict)
    success: bool = False
    status: str = ""
    iterations: int = 0


def _unknown_columns(names, known):
    return [i for i, name in enumerate(names) if name not in known]


def static_optimization_guess(problem: OptimalControlProblem,
                              motion: Iterable[str] | None = None, samples: int | None = None,
                              tolerance: float = 1e-8,
                              max_iterations: int = 500) -> StaticGuess:
    """Solve the muscle-redundancy problem along the guessed motion of
    ``problem`` and set the result as its guess (``set_guess``); returns the
    :class:`StaticGuess`.

    ``motion``: the states whose guesses make the motion (default: every
    state with a ``set_guess``); ``samples``: the number of sample times
    (default: two per mesh interval, plus one).  Raises
    :class:`StaticGuessError` (setting nothing) when Ipopt does not succeed,
    and ``ValueError`` for unknown or non-state names in ``motion``."""
    dae = problem.dae
    motion = list(problem.guesses if motion is None else motion)
    for name in motion:
        if name not in dae.state_names:
            raise ValueError(f"motion must name states; {name!r} is not one of "
                             f"{dae.state_names}")
    if not motion:
        raise ValueError("static_optimization_guess needs the guessed motion: set_guess of "
                         "some states (positions and velocities), or motion=[...]")
    count = 2 * problem.intervals + 1 if samples is None else int(samples)
    if count < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    t0, tf = problem.t_initial, problem._final_time_guess()
    times = np.linspace(t0, tf, count)
    taus = (times - t0) / (tf - t0)
    known = set(motion)
    x_free = _unknown_columns(dae.state_names, known)
    nxf, nz, nu = len(x_free), dae.nz, dae.nu

    known_x = np.zeros((dae.nx, count))
    known_rate = np.zeros((dae.nx, count))
    for i, name in enumerate(dae.state_names):
        if name in known:
            sample_times, values = problem.guesses.get(name, (None, None))
            if sample_times is None:
                raise ValueError(f"motion state {name!r} has no guess (set_guess)")
            known_x[i] = np.interp(times, sample_times, values)
            known_rate[i] = np.gradient(known_x[i], times)

    sym = ca.MX
    X = sym.sym("x_free", nxf, count)
    Z = sym.sym("z", nz, count)
    U = sym.sym("u", nu, count)
    previous = ca.horzcat(X[:, 0], X[:, :-1])
    dt = ca.DM(np.r_[1.0, np.diff(times)]).T
    rates = (X - previous) / ca.repmat(dt, nxf, 1)
    select = ca.DM.zeros(dae.nx, nxf)
    for j, i in enumerate(x_free):
        select[i, j] = 1
    x_all = ca.DM(known_x) + ca.mtimes(select, X)
    xdot_all = ca.DM(known_rate) + ca.mtimes(select, rates)
    p = ca.DM(problem.parameter_values)
    residual = dae.residual_function()
    rows = _rows_depending_on(residual, x_free, dae)
    F = residual.map(count, "serial")(xdot_all, x_all, Z, U, ca.repmat(p, 1, count),
                                      ca.DM(times).T)
    g = ca.vec(F[rows, :]) if rows else sym(0, 1)
    f = ca.sumsqr(U)
    w = ca.vertcat(ca.vec(X), ca.vec(Z), ca.vec(U))

    lbw, ubw, w0 = _numbers(problem, taus, x_free)
    solver_blas.ensure_default_threads()
    solver = ca.nlpsol("static_guess", "ipopt", {"x": w, "f": f, "g": g},
                       {"print_time": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "tol": tolerance,
                                  "max_iter": int(max_iterations)}})
    result = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=0, ubg=0)
    stats = solver.stats()
    values = np.asarray(result["x"]).ravel()
    guess = StaticGuess(times, success=bool(stats["success"]), status=stats["return_status"],
                        iterations=int(stats["iter_count"]))
    blocks = [(nxf, [dae.state_names[i] for i in x_free]), (nz, dae.algebraic_names),
              (nu, dae.input_names)]
    offset = 0
    for size, names in blocks:
        part = values[offset:offset + size * count].reshape(count, size).T
        offset += size * count
        guess.values.update({name: part[j] for j, name in enumerate(names)})
    if not guess.success:
        raise StaticGuessError(guess)
    for name, series in guess.values.items():
        problem.set_guess(name, series, times)
    return guess


def _rows_depending_on(residual, x_free, dae):
    """Indices of the residual rows that depend on a free state, its rate, an
    algebraic or a control (structurally)."""
    xdot, x = ca.SX.sym("xdot", dae.nx), ca.SX.sym("x", dae.nx)
    z, u = ca.SX.sym("z", dae.nz), ca.SX.sym("u", dae.nu)
    p, t = ca.SX.sym("p", dae.np), ca.SX.sym("t")
    F = residual(xdot, x, z, u, p, t)
    unknowns = ca.vertcat(*[xdot[i] for i in x_free], *[x[i] for i in x_free], z, u)
    if unknowns.numel() == 0:
        return []
    pattern = ca.jacobian(F, unknowns).sparsity()
    return sorted(set(pattern.get_triplet()[0]))


def _numbers(problem, taus, x_free):
    """Bounds and start of the static optimization's variables (the
    problem's bounds and default guess at each sample), in ``w``'s order."""
    parts = {"x": ([], [], []), "z": ([], [], []), "u": ([], [], [])}
    sizes = {"x": problem.dae.nx, "z": problem.dae.nz, "u": problem.dae.nu}
    for tau in taus:
        for kind, (lows, highs, starts) in parts.items():
            lo, hi = problem._variable_bounds(kind, tau, sizes[kind])
            start = problem._default_guess(kind, tau, sizes[kind])
            if kind == "x":
                lo, hi, start = lo[x_free], hi[x_free], start[x_free]
            lows.append(lo), highs.append(hi), starts.append(start)
    flat = [np.concatenate([np.concatenate(parts[kind][j]) if parts[kind][j] else []
                            for kind in ("x", "z", "u")]) for j in range(3)]
    return flat[0], flat[1], flat[2]
