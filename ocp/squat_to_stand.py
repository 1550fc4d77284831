"""The Moco paper's predictive squat-to-stand (Dembia et al. 2020, PLoS
Comput Biol 16(12): e1008493, Table 1) on the imported OpenSim model
``squat_to_stand_4dof9musc.osim`` (from the public stanfordnmbl/mocopaper
repository, ``resources/``; not part of this project).

The problem is the one ``benchmarks/moco_squat_to_stand.py`` gives Moco:

* model processing: the muscles replaced by De Groote-Fregly ones
  (:func:`~symmuscle.opensim_io.replace_muscles`), with doubled maximum
  isometric forces, no passive fibre force and, for compliant tendons, the
  normalized tendon force as the state (De Groote's implicit form);
* time from 0 to a free final time in [0.1, 2] s;
* from the squat pose :data:`START_POSE` (degrees) to standing (all
  coordinates 0), each coordinate within [1.5 x start, upper]; speeds 0 at
  both ends; excitations and activations within the muscles' [min, 1];
* goals: the integral of the sum of squared controls (9 excitations and the
  lumbar CoordinateActuator's control), the final time, and Moco's two
  implicit-dynamics penalties, 0.001 x the integral of the sum of squared
  generalized accelerations and 0.001 x that of the squared normalized
  tendon-force rates; the initial activations equal the initial
  excitations;
* Hermite-Simpson on 50 intervals, tolerances 1e-3.

Moco keeps the patella coordinate ``knee_extension_r_beta`` (= -knee angle)
as a state with a constraint, so its acceleration term counts the knee's
acceleration twice; here the coupled coordinate is eliminated and the knee's
term has the factor 2 (:data:`ACCELERATION_FACTORS`), the same objective.

Moco's initial guess is taken over: a variable whose start and end are fixed
takes its fixed value there and the middle of its bounds in between (the
coordinates), speeds and rates 0, t_f 1.05 s (the middle of its bounds),
normalized tendon forces 0.1, activations and excitations 0.05.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

from symmuscle.model import MechModel
from symmuscle.model.path_lengths import fit_multi_wrap_sweeps
from symmuscle.opensim_io import read_osim_model, replace_muscles

from .goals import StateRateEffort
from .nlp import TranscribedNLP
from .problem import FreeTime, OptimalControlProblem
from .solution import Solution
from .transcriptions import Transcription

#: Start (degrees) and upper bound (rad) of each coordinate; lower bound 1.5 x start.
START_POSE = {"lumbar_extension": (-22.0, 0.5), "hip_extension_r": (-98.0, 0.5),
              "knee_extension_r": (-104.0, 0.0), "ankle_plantarflexion_r": (-30.0, 0.5)}
FINAL_TIME_BOUNDS = (0.1, 2.0)
#: Moco's speed bounds (``default_speed_bounds``) and normalized-tendon-force bounds.
SPEED_BOUNDS = (-50.0, 50.0)
TENDON_FORCE_BOUNDS = (0.0, 5.0)
GUESS = {"normalized_tendon_force": 0.1, "activation": 0.05, "excitation": 0.05}
#: Weights of Moco's implicit-dynamics penalties.
ACCELERATION_WEIGHT = 0.001
TENDON_FORCE_RATE_WEIGHT = 0.001
#: Per-coordinate factor of the squared accelerations: the knee's counts for
#: the patella coordinate too (beta = -knee).
ACCELERATION_FACTORS = {"knee_extension_r": 2.0}
TOLERANCE = 1e-3


def squat_to_stand_model(model_path: str | os.PathLike) -> tuple[MechModel, dict]:
    """The imported model, processed as the paper does (see the module);
    returns ``(model, excitation ranges by muscle)``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # visual geometry and the like
        model = read_osim_model(model_path)
    ranges = replace_muscles(model, "DeGrooteFregly2016")
    for muscle in model.axial_springs():
        if muscle.name in ranges:
            material = muscle.material
            material.max_iso_force = 2.0 * material.max_iso_force
            material.ignore_passive_fibre_force = True
            material.tendon_force_state = not material.rigid_tendon
    return model, ranges


def _moco_guess(problem, name, start, lower, upper, end):
    """Moco's bounds guess: fixed values at the ends, the middle of the
    bounds in between (switching within the first and last half interval)."""
    tf = problem.t_final.guess
    edge = 0.25 / problem.intervals * tf
    middle = 0.5 * (lower + upper)
    problem.set_guess(name, [start, middle, middle, end], times=[0.0, edge, tf - edge, tf])


def coordinate_bounds() -> dict[str, tuple[float, float]]:
    """The problem's bounds of each coordinate value (rad): [1.5 x start, upper]."""
    return {coordinate: (1.5 * math.radians(start_degrees), upper)
            for coordinate, (start_degrees, upper) in START_POSE.items()}


def squat_to_stand_problem(model_path: str | os.PathLike, intervals: int = 50,
                           transcription: str | Transcription = "hermite_simpson",
                           fit_sweeps: bool = True) -> OptimalControlProblem:
    """The squat-to-stand :class:`OptimalControlProblem` (see the module);
    solve it with ``tolerance=TOLERANCE, constraint_tolerance=TOLERANCE``.
    ``problem.squat_muscles`` lists the muscles, ``problem.squat_coordinates``
    the coordinates.

    With ``fit_sweeps`` (the default), the Gauss-Seidel sweeps of paths over
    two wrap surfaces are fitted to :func:`coordinate_bounds`
    (:func:`~symmuscle.model.path_lengths.fit_multi_wrap_sweeps`: med_gas_r's
    two cylinders never wrap together there, so 1 sweep instead of 12 gives
    the same lengths at 400 sampled poses and the box's corners);
    ``problem.multi_wrap_sweeps`` holds the fit's report."""
    model, ranges = squat_to_stand_model(model_path)
    bounds = coordinate_bounds()
    sweeps = fit_multi_wrap_sweeps(model, bounds) if fit_sweeps else {}
    dae = model.dae()
    problem = OptimalControlProblem(dae, t_final=FreeTime(*FINAL_TIME_BOUNDS),
                                    intervals=intervals, transcription=transcription)
    for coordinate, (start_degrees, _) in START_POSE.items():
        start = math.radians(start_degrees)
        value, speed = f"{coordinate}.value", f"{coordinate}.speed"
        problem.set_bounds(value, *bounds[coordinate])
        problem.set_initial(value, start)
        problem.set_final(value, 0.0)
        _moco_guess(problem, value, start, *bounds[coordinate], 0.0)
        problem.set_bounds(speed, *SPEED_BOUNDS)
        problem.set_initial(speed, 0.0)
        problem.set_final(speed, 0.0)
    tendon_forces = []
    for muscle in model.axial_springs():
        low, high = ranges[muscle.name]
        activation, excitation = f"{muscle.name}.activation", f"{muscle.name}.excitation"
        problem.set_bounds(excitation, low, high)
        problem.set_bounds(activation, low, high)
        problem.set_guess(excitation, GUESS["excitation"])
        problem.set_guess(activation, GUESS["activation"])
        problem.add_initial_constraint(
            lambda v, a=activation, e=excitation: v[a] - v[e])
        if muscle.material.tendon_force_state:
            force = f"{muscle.name}.normalized_tendon_force"
            problem.set_bounds(force, *TENDON_FORCE_BOUNDS)
            problem.set_guess(force, GUESS["normalized_tendon_force"])
            tendon_forces.append(force)
    problem.minimize_effort()
    problem.minimize_final_time()
    speeds = {f"{c}.speed": ACCELERATION_FACTORS.get(c, 1.0) for c in START_POSE}
    problem.add_goal(StateRateEffort(speeds, ACCELERATION_WEIGHT, name="accelerations"))
    problem.add_goal(StateRateEffort(tendon_forces, TENDON_FORCE_RATE_WEIGHT,
                                     name="tendon_force_rates"))
    problem.squat_muscles = [m.name for m in model.axial_springs()]
    problem.squat_coordinates = list(START_POSE)
    problem.multi_wrap_sweeps = sweeps
    return problem


def weighted_terms(problem: OptimalControlProblem, goal_values: Mapping[str, float]) -> dict:
    """``{goal name: weight x value}`` of the problem's goals and their sum
    (``'objective'``), from unweighted values by goal name."""
    terms = {goal.name: goal.weight * float(goal_values[goal.name]) for goal in problem.goals}
    terms["objective"] = sum(terms.values())
    return terms


def trajectory_of(solution: Solution, problem: OptimalControlProblem) -> dict:
    """Times, states and controls of a solution as plain lists (by our names)."""
    return {"time": [float(t) for t in solution.time],
            "states": {name: [float(v) for v in solution[name]]
                       for name in problem.dae.state_names},
            "controls": {name: [float(v) for v in solution[name]]
                         for name in problem.dae.input_names}}


def our_names_of_moco(moco_solution: Mapping, control_names: Iterable[str] | None = None
                      ) -> dict:
    """Our variable names of the states, controls and derivatives of a Moco
    solution (``benchmarks/moco_squat_to_stand.py``'s JSON): ``{'states':
    {moco: ours}, 'controls': ..., 'rates': {moco derivative: our state}}``.
    The patella coordinate (eliminated here) has no name of ours."""
    def leaf(path):
        return path.rstrip("/").split("/")

    states, controls, rates = {}, {}, {}
    for path in moco_solution["states"]:
        parts = leaf(path)
        if not parts[-2].endswith("_beta"):
            states[path] = f"{parts[-2]}.{parts[-1]}"
    for path in moco_solution["controls"]:
        name = leaf(path)[-1]
        muscle = f"{name}.excitation"
        controls[path] = muscle if control_names is None or muscle in control_names \
            else f"{name}.control"
    for path in moco_solution.get("derivatives", {}):
        parts = leaf(path)
        if parts[-1] == "accel" and not parts[-2].endswith("_beta"):
            rates[path] = f"{parts[-2]}.speed"
        elif parts[-1] == "implicitderiv_normalized_tendon_force":
            rates[path] = f"{parts[-2]}.normalized_tendon_force"
    return {"states": states, "controls": controls, "rates": rates}


def _simpson_weights(times):
    """Hermite-Simpson quadrature weights of nodes and midpoints (an odd
    number of equally spaced times), as Moco integrates."""
    times = np.asarray(times, dtype=float)
    intervals = (len(times) - 1) // 2
    h = (times[-1] - times[0]) / intervals
    weights = np.full(len(times), 2 * h / 6)
    weights[1::2] = 4 * h / 6
    weights[[0, -1]] = h / 6
    return weights


def moco_objective_terms(moco_result: Mapping) -> dict:
    """Moco's objective terms recomputed from its own solution (its goals as
    recorded, its two implicit-dynamics penalties by Simpson quadrature of
    the recorded derivatives, the patella's acceleration included), and
    their sum: the check that the formula of each term is Moco's."""
    solution = moco_result["solution"]
    weights = _simpson_weights(solution["time"])
    squares = {"accelerations": 0.0, "tendon_force_rates": 0.0}
    for path, values in solution["derivatives"].items():
        kind = "accelerations" if path.endswith("/accel") else "tendon_force_rates"
        squares[kind] = squares[kind] + np.asarray(values) ** 2
    terms = dict(moco_result["objective_terms"])
    terms["accelerations"] = ACCELERATION_WEIGHT * float(weights @ squares["accelerations"])
    terms["tendon_force_rates"] = TENDON_FORCE_RATE_WEIGHT * float(
        weights @ squares["tendon_force_rates"])
    terms["objective"] = sum(terms.values())
    return terms


def decision_variables_of(problem: OptimalControlProblem, moco_solution: Mapping
                          ) -> tuple[TranscribedNLP, np.ndarray, np.ndarray]:
    """A Moco solution of the same mesh as values of the problem's NLP
    variables: ``(nlp, w, p)``.  States, controls, accelerations and
    tendon-force rates at our points (same normalized times), coordinate
    rates from its speeds, activation rates from our activation law (the
    activation rows of the residual are ``da/dt - rate``)."""
    built = problem.build()
    nlp, dae = built["nlp"], problem.dae
    names = our_names_of_moco(moco_solution, dae.input_names)
    times = np.asarray(moco_solution["time"], dtype=float)
    tau = (times - times[0]) / (times[-1] - times[0])
    columns = {"x": {}, "u": {}, "xdot": {}}
    for path, name in names["states"].items():
        columns["x"][name] = moco_solution["states"][path]
        if name.endswith(".value"):
            columns["xdot"][name] = moco_solution["states"][path.replace("/value", "/speed")]
    for path, name in names["controls"].items():
        columns["u"][name] = moco_solution["controls"][path]
    for path, name in names["rates"].items():
        columns["xdot"][name] = moco_solution["derivatives"][path]
    kind_names = {"x": dae.state_names, "xdot": dae.state_names, "u": dae.input_names}
    values = {}
    for kind, symbol, point_tau in nlp.blocks:
        column = np.zeros(symbol.numel())
        for i, name in enumerate(kind_names.get(kind, [])):
            if name in columns[kind]:
                column[i] = np.interp(point_tau, tau, columns[kind][name])
        values[(kind, point_tau)] = column
    residual = dae.residual_function()
    activations = [i for i, name in enumerate(dae.state_names) if name.endswith(".activation")]
    for (kind, point_tau), column in values.items():
        if kind == "xdot":
            x, u = values[("x", point_tau)], values[("u", point_tau)]
            rows = np.asarray(residual(column, x, np.zeros(dae.nz), u,
                                       problem.parameter_values, times[-1] * point_tau))
            column[activations] -= rows.ravel()[activations]
    w = [values[(kind, point_tau)] for kind, _, point_tau in nlp.blocks]
    if nlp.tf is not None:
        w.append([times[-1]])
    return nlp, np.concatenate(w), built["p"]


def terms_on_trajectory(problem: OptimalControlProblem, moco_solution: Mapping) -> dict:
    """Our objective terms (weighted, by goal name, and their sum) evaluated
    by the problem's own goal expressions on a Moco solution of the same
    mesh (:func:`decision_variables_of`)."""
    nlp, w, p = decision_variables_of(problem, moco_solution)
    evaluate = ca.Function("goals", [nlp.w, nlp.P], [ca.vertcat(*nlp.goal_values)])
    values = np.asarray(evaluate(w, p)).ravel()
    return weighted_terms(problem, {goal.name: v for goal, v in zip(problem.goals, values)})


def residual_on_trajectory(problem: OptimalControlProblem, moco_solution: Mapping) -> dict:
    """Our model's residual on a Moco solution: ``{state: largest magnitude
    of its row over the mesh points}``.  The ``.speed`` rows are the
    generalized forces (N m) our dynamics lack to follow Moco's
    accelerations, the ``.normalized_tendon_force`` rows the muscle-tendon
    equilibria (in Fo); ``.value`` and ``.activation`` rows are zero by
    construction."""
    nlp, w, _ = decision_variables_of(problem, moco_solution)
    dae, points = problem.dae, nlp.disc.points
    stack = ca.Function("points", [nlp.w], [ca.horzcat(*[pt.xdot for pt in points]),
                                            ca.horzcat(*[pt.x for pt in points]),
                                            ca.horzcat(*[pt.u for pt in points])])
    xdot, x, u = (np.asarray(v) for v in stack(w))
    n = len(points)
    times = w[-1] * np.array([[pt.tau for pt in points]])
    rows = np.asarray(dae.residual_function().map(n)(
        xdot, x, np.zeros((dae.nz, n)), u,
        np.repeat(np.reshape(problem.parameter_values, (-1, 1)), n, axis=1), times))
    return {name: float(np.max(np.abs(rows[i]))) for i, name in enumerate(dae.state_names)}
