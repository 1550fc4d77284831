"""What a model's mechanics are along a prescribed motion, as numbers.

With every coordinate prescribed, the muscle-tendon lengths and lengthening
speeds, the moment arms and the generalized forces the motion needs
(inertia, gravity, passive coordinate forces, ...) are known at each time.
:func:`motion_mechanics` evaluates them once from the model's own DAE:

* ``lengths``, ``speeds``: each muscle's path length and lengthening speed;
* ``moment_arms``: ``-dL/dq`` of each muscle's path (the coupled coordinates
  of :class:`~symmuscle.model.CoordinateCoupler` folded in);
* ``required``: the model's ``.speed`` residual rows with no muscle tension
  and no actuator control, the generalized forces the muscles and
  actuators must supply (N m or N);
* ``tension_gains``: the derivative of those rows by each muscle's tension
  (-moment arm: the residual is linear in the tensions), and
  ``control_gains`` by each non-muscle control (actuators, reserves).

So the model's equations of motion along the motion read
``required + tension_gains @ tensions + control_gains @ controls = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from symmuscle.dae import ImplicitDAE

TENDON_FORCE = "normalized_tendon_force"
_UNSUPPORTED = ("the model's equations of motion depend on variables that neither the "
                "prescribed coordinates nor the muscles' tendon-force states fix (algebraic "
                "variables, or states of other components); MuscleRedundancyProblem cannot "
                "prescribe its motion")


@dataclass
class MotionMechanics:
    """Numbers of a model along a motion (module docstring); arrays indexed
    ``[time, coordinate, muscle or control]``."""

    times: np.ndarray
    coordinates: list
    muscles: list
    controls: list
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    lengths: np.ndarray
    speeds: np.ndarray
    moment_arms: np.ndarray
    required: np.ndarray
    tension_gains: np.ndarray
    control_gains: np.ndarray


def _index(names, name, what):
    try:
        return names.index(name)
    except ValueError:
        raise ValueError(f"the model has no {what} {name!r}") from None


def motion_mechanics(dae: ImplicitDAE, muscles: list, max_iso_forces: np.ndarray,
                     coordinates: list, controls: list, times: np.ndarray, q: np.ndarray,
                     qdot: np.ndarray, qddot: np.ndarray) -> MotionMechanics:
    """The :class:`MotionMechanics` of ``dae`` (a model's implicit DAE whose
    muscles have the tendon-force state) at ``times`` with coordinate values,
    speeds and accelerations ``q``, ``qdot``, ``qddot`` (times x coordinates).
    ``controls``: the non-muscle controls (actuators) whose gains are wanted;
    ``max_iso_forces``: the muscles' Fo (tension = Fo x normalized tendon force)."""
    names = dae.state_names
    value = [_index(names, f"{c}.value", "coordinate") for c in coordinates]
    speed = [_index(names, f"{c}.speed", "coordinate") for c in coordinates]
    force = [_index(names, f"{m}.{TENDON_FORCE}", "tendon-force state") for m in muscles]
    control = [_index(dae.control_names, c, "control") for c in controls]
    n_c, n_m = len(coordinates), len(muscles)
    sym = {k: ca.SX.sym(k, n) for k, n in (("q", n_c), ("qd", n_c), ("qdd", n_c),
                                           ("ft", n_m), ("u", len(controls)))}
    x = ca.SX.zeros(dae.nx)
    xdot = ca.SX.zeros(dae.nx)
    u = ca.SX.zeros(dae.nu)
    for i, (iv, isp) in enumerate(zip(value, speed)):
        x[iv], x[isp] = sym["q"][i], sym["qd"][i]
        xdot[iv], xdot[isp] = sym["qd"][i], sym["qdd"][i]
    for i, row in enumerate(force):
        x[row] = sym["ft"][i]
    for i, column in enumerate(control):
        u[column] = sym["u"][i]
    given = [dae.xdot, dae.x, dae.u, dae.p]
    values = [xdot, x, u, ca.DM(dae.parameter_values)]
    rows = ca.substitute([dae.residual[speed]], given, values)[0]
    outputs = [dae.outputs[f"{m}.length"] for m in muscles] or [ca.SX(0, 1)]
    lengths = ca.substitute([ca.vertcat(*outputs)], given, values)[0]
    rate_outputs = [dae.outputs[f"{m}.lengthening_speed"] for m in muscles] or [ca.SX(0, 1)]
    speeds = ca.substitute([ca.vertcat(*rate_outputs)], given, values)[0]
    if dae.nz:
        raise ValueError(_UNSUPPORTED)
    # Tension = Fo ft: the rows' derivative by ft over Fo is the tension gain
    # (evaluated at ft = 1, inside any tension law's linear range).
    tension_gain = ca.jacobian(rows, sym["ft"]) / ca.repmat(
        ca.DM(max_iso_forces).T, n_c, 1) if n_m else ca.SX(n_c, 0)
    control_gain = ca.jacobian(rows, sym["u"])
    zero = ca.substitute([rows], [sym["ft"], sym["u"]],
                         [ca.SX.zeros(n_m), ca.SX.zeros(len(controls))])[0]
    moment_arms = -ca.jacobian(lengths, sym["q"])
    try:
        evaluate = ca.Function(
            "mechanics", [sym["q"], sym["qd"], sym["qdd"], sym["ft"], sym["u"]],
            [zero, ca.vec(tension_gain), ca.vec(control_gain), lengths, speeds,
             ca.vec(moment_arms)])
    except RuntimeError as error:       # free symbols: other states the motion does not fix
        raise ValueError(f"{_UNSUPPORTED} ({error})") from None
    n_t = len(times)
    out = evaluate.map(n_t)(q.T, qdot.T, qddot.T, np.ones((n_m, n_t)),
                            np.zeros((len(controls), n_t)))
    out = [np.asarray(o).T for o in out]
    return MotionMechanics(
        times=np.asarray(times, dtype=float), coordinates=list(coordinates),
        muscles=list(muscles), controls=list(controls), q=q, qdot=qdot, qddot=qddot,
        lengths=out[3], speeds=out[4],
        moment_arms=_columns(out[5], n_t, n_m, n_c).transpose(0, 2, 1),
        required=out[0], tension_gains=_columns(out[1], n_t, n_c, n_m),
        control_gains=_columns(out[2], n_t, n_c, len(controls)))


def _columns(flat: np.ndarray, n_t: int, rows: int, columns: int) -> np.ndarray:
    """``ca.vec`` outputs (column-major rows x columns per time) as (time, rows, columns)."""
    return flat.reshape(n_t, columns, rows).transpose(0, 2, 1)
