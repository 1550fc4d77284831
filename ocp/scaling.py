"""Variable scaling from nominal values.

With ``scaling="nominal"`` the solver sees every decision variable divided
by a nominal magnitude, ``w = D w_scaled``: a fibre length of 0.1 m, a
position that moves by 1 cm and an excitation of a few percent all become
numbers of order one.  Ipopt's regularization of an indefinite Hessian
(``delta_w I``) and its stopping tests then treat them alike instead of
favouring the largest unit.  ``D`` enters the NLP as parameters, so that a
new guess (and with it new nominal values) needs no rebuild.

With ``scaling="nominal+constraints"`` the constraints are scaled too:
each row of ``g`` whose nominal size is below 1 is divided by it
(:func:`constraint_nominal_values`, from the constraint Jacobian at the
guess), so that a defect of a fibre length of 0.1 m or a row of a 1 cm
motion weighs in Ipopt's infeasibility and in its step like a force balance
in newtons.

Nominal values, per named variable (:func:`nominal_values`):

* a value given by :meth:`~ocp.OptimalControlProblem.set_nominal`;
* else the largest magnitude of the variable in the initial guess over the
  horizon (the model's initial state, ``set_guess`` samples, a warm start);
* else its largest finite bound magnitude; else 1.

A state's rate (``xdot``) takes the largest of its guessed rates and of the
finite-difference rates of its guessed trajectory, else its nominal value
divided by the duration.  The free final time and estimated parameters are
not scaled (nominal 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    import casadi as ca

    from .transcriptions import Discretization

def _largest(values):
    """The largest finite magnitude in ``values`` (0 if none)."""
    values = np.abs(np.asarray(values, dtype=float))
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else 0.0


def _columns(blocks, kind, vector):
    """The values of ``vector`` in the blocks of ``kind``, one row per block,
    with the blocks' normalized times."""
    rows, taus, offset = [], [], 0
    for block_kind, symbol, tau in blocks:
        size = symbol.numel()
        if block_kind == kind:
            rows.append(vector[offset:offset + size])
            taus.append(tau)
        offset += size
    return np.array(rows), np.array(taus)


def nominal_values(blocks: list, size: int, names: dict, duration: float, w0: ArrayLike,
                   lbw: ArrayLike, ubw: ArrayLike, given: dict) -> np.ndarray:
    """The nominal magnitude of each of the ``size`` decision variables.

    ``blocks`` are the NLP's ``(kind, symbol, tau)`` variable blocks (in the
    order of ``w``; anything after them, the free final time and estimated
    parameters, gets 1); ``names`` maps a kind ('x', 'z', 'u') to the DAE's
    variable names; ``duration`` is the (guessed) horizon length; ``given``
    maps names to nominal values set by the user, and ``("rate", name)`` to a
    state's rate nominal."""
    w0, lbw, ubw = (np.asarray(v, dtype=float) for v in (w0, lbw, ubw))
    nominal = {}
    for kind in ("x", "z", "u"):
        guess, _ = _columns(blocks, kind, w0)
        lower, _ = _columns(blocks, kind, lbw)
        upper, _ = _columns(blocks, kind, ubw)
        values = []
        for i, name in enumerate(names[kind]):
            value = given.get(name)
            if value is None and guess.size:
                value = _largest(guess[:, i]) or _largest(np.r_[lower[:, i], upper[:, i]])
            values.append(value or 1.0)
        nominal[kind] = np.array(values)
    nominal["xdot"] = _rate_nominal(blocks, names["x"], nominal["x"], duration, w0, given)
    scale = np.ones(size)
    offset = 0
    for kind, symbol, _ in blocks:
        n = symbol.numel()
        scale[offset:offset + n] = nominal[kind][:n] if n else []
        offset += n
    return scale


def _rate_nominal(blocks, state_names, state_nominal, duration, w0, given):
    """Nominal rates of the states: from the guessed rates and the guessed
    trajectory's finite differences, else nominal / duration."""
    states, taus = _columns(blocks, "x", w0)
    rates, _ = _columns(blocks, "xdot", w0)
    values = []
    for i, name in enumerate(state_names):
        value = given.get(("rate", name))
        if value is None:
            candidates = [_largest(rates[:, i])] if rates.size else []
            if len(taus) > 1:
                order = np.argsort(taus, kind="stable")
                dt = np.diff(taus[order]) * duration
                steps = np.diff(states[order, i])
                moving = dt > 0
                candidates.append(_largest(steps[moving] / dt[moving]))
            value = max(candidates, default=0.0) or state_nominal[i] / duration
        values.append(value)
    return np.array(values)


def residual_rows(disc: Discretization, equations: int) -> tuple[int, int, int] | None:
    """Where the DAE residual sits in the constraints of ``disc`` (a
    :class:`~ocp.transcriptions.Discretization`): ``(first row, points,
    equations)``, the residual's ``equations`` rows at each point stacked
    point after point; ``None`` if the transcription has no residual
    block."""
    rows = disc.residual_rows()
    if rows is None or equations == 0:
        return None
    return rows[0], len(disc.residual_points), equations


def constraint_nominal_values(jacobian: ca.DM, variable_nominal: ArrayLike,
                              residual: tuple[int, int, int] | None = None) -> np.ndarray:
    """The nominal size of each constraint row, at most 1: the largest
    change of the row when one variable moves by its nominal value,
    ``min(max_j |J_ij| D_j, 1)``,
    with ``J`` the constraint Jacobian (a sparse ``casadi.DM``) at the
    guess and ``D`` the variables' nominal values.

    A row of the DAE residual (``residual``: ``(first row, points,
    equations)``, :func:`residual_rows`) is one equation of the model at
    every point and gets one nominal, the largest over the points: a force
    balance the size of the forces the muscles' ``Fo`` and excitations make,
    a kinematic row ``pdot - v`` the nominal velocity, at every point alike,
    also where a slack tendon makes the row's derivatives vanish at the
    guess.  A row that depends on nothing at the guess gets 1.

    Rows are only scaled up: a nominal above 1 is taken as 1 (those rows,
    force balances of muscles of tens of newtons, are left to Ipopt's
    gradient-based scaling, which divides rows whose gradient exceeds 100).
    So a scaled row's violation is never below the unscaled one, and the
    solver's constraint tolerance still holds for the model's equations in
    their units.  (Dividing by the full nominals, up to 1.7e4 for the force
    rows of the star benchmark whose positions have nominal 1 m, ended all
    6 solves with 4 and 8 muscles at unscaled violations of 1.2e-6 to
    2.2e-4 against a tolerance of 1e-6.)"""
    variable_nominal = np.asarray(variable_nominal, dtype=float)
    rows, columns = (np.asarray(index, dtype=int)
                     for index in jacobian.sparsity().get_triplet())
    sizes = np.abs(np.asarray(jacobian.nonzeros(), dtype=float)) * variable_nominal[columns]
    nominal = np.zeros(jacobian.size1())
    np.maximum.at(nominal, rows, np.where(np.isfinite(sizes), sizes, 0.0))
    if residual is not None:
        first, points, equations = residual
        block = nominal[first:first + points * equations].reshape(points, equations)
        block[:] = block.max(axis=0)
    nominal[nominal == 0] = 1.0
    return np.minimum(nominal, 1.0)
