"""What a model's mechanics are along a prescribed motion, as numbers.

With every coordinate prescribed, the muscle-tendon lengths and lengthening
speeds, the moment arms and the generalized forces the motion needs
(inertia, gravity, passive coordinate forces, ...) are known at each time.
:func:`motion_mechanics` evaluates them once from the model's own DAE:

* ``lengths``, ``speeds``: each muscle's path length and lengthening speed;
* ``moment_arms``: the model's moment-arm outputs, ``-dL/dq`` of each
  muscle's path (the coupled coordinates of
  :class:`~symmuscle.model.CoordinateCoupler` folded in);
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
    #: how the tension gains were found: "moment_arms" (checked) or "cases"
    #: (one residual case per muscle)
    tension_gains_from: str = "moment_arms"


def _index(names, name, what):
    try:
        return names.index(name)
    except ValueError:
        raise ValueError(f"the model has no {what} {name!r}") from None


#: Relative tolerance of the check of the moment-arm tension gains against
#: the rows with every tendon force at 1.
GAIN_CHECK_TOLERANCE = 1e-9


def motion_mechanics(dae: ImplicitDAE, muscles: list, max_iso_forces: np.ndarray,
                     coordinates: list, controls: list, times: np.ndarray, q: np.ndarray,
                     qdot: np.ndarray, qddot: np.ndarray) -> MotionMechanics:
    """The :class:`MotionMechanics` of ``dae`` (a model's implicit DAE whose
    muscles have the tendon-force state) at ``times`` with coordinate values,
    speeds and accelerations ``q``, ``qdot``, ``qddot`` (times x coordinates).
    ``controls``: the non-muscle controls (actuators) whose gains are wanted;
    ``max_iso_forces``: the muscles' Fo (tension = Fo x normalized tendon force).

    All numeric: the ``.speed`` rows are linear in the tendon forces and the
    controls, so their gains are differences of the rows at unit values
    (at ft = 1, inside any tension law's linear range) and at zero.  A
    muscle's gains are minus its moment arms (its path's generalized force
    is the tension times the moment arm); one case with every tendon force
    at 1 checks that against the rows (:data:`GAIN_CHECK_TOLERANCE`), and
    where it does not hold each muscle gets a case of its own."""
    if dae.nz:
        raise ValueError(_UNSUPPORTED)
    names = dae.state_names
    value = [_index(names, f"{c}.value", "coordinate") for c in coordinates]
    speed = [_index(names, f"{c}.speed", "coordinate") for c in coordinates]
    force = [_index(names, f"{m}.{TENDON_FORCE}", "tendon-force state") for m in muscles]
    control = [_index(dae.input_names, c, "control") for c in controls]
    n_t, n_c, n_m = len(times), len(coordinates), len(muscles)
    x = np.zeros((dae.nx, n_t))
    xdot = np.zeros((dae.nx, n_t))
    x[value], x[speed] = q.T, qdot.T
    xdot[value], xdot[speed] = qdot.T, qddot.T
    parameters = np.reshape(dae.p0, (-1, 1))
    wanted = [f"{m}.{k}" for m in muscles for k in ("length", "lengthening_speed")]
    arm_names = [f"{m}.moment_arm.{c}" for m in muscles for c in coordinates
                 if f"{m}.moment_arm.{c}" in dae.outputs]
    outputs = dae.output_function(wanted + arm_names).map(n_t)(
        xdot, x, np.zeros((0, n_t)), np.zeros((dae.nu, n_t)), np.tile(parameters, n_t), times)
    outputs = dict(zip(wanted + arm_names, (np.asarray(o).ravel() for o in outputs)))
    moment_arms = np.zeros((n_t, n_c, n_m))
    for i, m in enumerate(muscles):
        for j, c in enumerate(coordinates):
            moment_arms[:, j, i] = outputs.get(f"{m}.moment_arm.{c}", 0.0)
    fo = np.asarray(max_iso_forces, dtype=float)

    def speed_rows(cases):
        """The ``.speed`` rows (time, coordinate, case) at the given cases, each
        ``(tendon-force rows set to 1, input columns set to 1)``."""
        xs, us = np.tile(x, len(cases)), np.zeros((dae.nu, n_t * len(cases)))
        for k, (forces, inputs) in enumerate(cases):
            block = slice(k * n_t, (k + 1) * n_t)
            xs[forces, block] = 1.0
            us[inputs, block] = 1.0
        residual = dae.residual_function().map(n_t * len(cases))
        rows = np.asarray(residual(np.tile(xdot, len(cases)), xs,
                                   np.zeros((0, n_t * len(cases))), us,
                                   np.tile(parameters, n_t * len(cases)),
                                   np.tile(times, len(cases))))[speed]
        return rows.reshape(n_c, len(cases), n_t).transpose(2, 0, 1)

    # Case 0: no tension, no control; then every tendon force at 1 (the check
    # of the moment-arm gains); then each control at 1.
    rows = speed_rows([([], []), (force, [])] + [([], [c]) for c in control])
    required = rows[:, :, 0]
    control_gains = rows[:, :, 2:] - rows[:, :, :1]
    tension_gains, gains_from = -moment_arms, "moment_arms"
    expected = required + np.einsum("tcm,m->tc", tension_gains, fo)
    scale = max(1.0, float(np.max(np.abs(rows[:, :, 1]))))
    if n_m and not np.max(np.abs(rows[:, :, 1] - expected)) <= GAIN_CHECK_TOLERANCE * scale:
        each = speed_rows([([row], []) for row in force])
        tension_gains, gains_from = (each - required[:, :, None]) / fo[None, None, :], "cases"
    return MotionMechanics(
        times=np.asarray(times, dtype=float), coordinates=list(coordinates),
        muscles=list(muscles), controls=list(controls), q=q, qdot=qdot, qddot=qddot,
        lengths=np.column_stack([outputs[f"{m}.length"] for m in muscles]) if n_m
        else np.zeros((n_t, 0)),
        speeds=np.column_stack([outputs[f"{m}.lengthening_speed"] for m in muscles]) if n_m
        else np.zeros((n_t, 0)),
        moment_arms=moment_arms, required=required, tension_gains=tension_gains,
        control_gains=control_gains, tension_gains_from=gains_from)


def _columns(flat: np.ndarray, n_t: int, rows: int, columns: int) -> np.ndarray:
    """``ca.vec`` outputs (column-major rows x columns per time) as (time, rows, columns)."""
    return flat.reshape(n_t, columns, rows).transpose(0, 2, 1)
