"""Muscle redundancy with prescribed kinematics: our MocoInverse.

Given a model and a motion of all its coordinates, find the muscle
excitations (and weak reserve actuators' controls) that make the muscles
produce the motion's generalized forces.  The problem is the one MocoInverse
(OpenSim 4.6) poses:

* the kinematics from a table, splined and differentiated as
  :mod:`ocp.inverse.kinematics` describes (optionally low-pass filtered);
* every muscle a DeGrooteFregly2016 muscle with activation dynamics and the
  normalized tendon force ``ft`` as its state, whose rate ``dft`` is a free
  variable (De Groote's implicit tendon dynamics, residual = 0 at every
  point);
* reserves: a CoordinateActuator of the given optimal force on each
  prescribed coordinate, control unbounded (``ModOpAddReserves``);
* the equations of motion at every point of the transcription: the
  generalized forces the motion requires equal those of the muscle tensions
  (through the moment arms) and of the reserves and other actuators; the
  required ones include the model's external loads
  (:class:`~symmuscle.model.ExternalForce`, e.g. ground reaction forces from
  an OpenSim ExternalLoads file: ``external_loads=``), as ``ModOpAddExternalLoads``;
* goals (integrals, Simpson's rule on the Hermite-Simpson points):
  ``excitation_effort`` = sum of squared excitations and actuator controls
  (reserves weighted by ``reserves_weight``), ``activation_effort`` = sum of
  squared activations (when ``minimize_sum_squared_activations``), and
  ``tendon_force_rates`` = ``tendon_force_rate_weight`` (Moco's implicit
  auxiliary-derivative weight, 0.01) x sum of squared ``dft``; the initial
  activations equal the initial excitations;
* Hermite-Simpson on ``ceil((t_f - t_0) / mesh_interval)`` equal intervals,
  with free controls at the midpoints; Ipopt with the given tolerances.

Unlike Moco, the NLP holds only the muscle states, their rates, the
excitations and the actuator controls: the path lengths, lengthening
speeds, moment arms and required generalized forces are numbers computed
once from the model (:mod:`ocp.inverse.mechanics`), so the equations of
motion are linear equality constraints in the tensions and controls.

    problem = MuscleRedundancyProblem(model, "motion.sto", reserves=2.0,
                                      mesh_interval=0.05, tolerance=1e-4,
                                      minimize_sum_squared_activations=True)
    solution = problem.solve()
    solution.objective_terms; solution.write_sto("inverse.sto")
"""

from __future__ import annotations

import math
import os
import time as clock
from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

from symmuscle import solver_blas
from symmuscle.model import ExternalForce, MechModel, Muscle

from ..pointwise import point_functions
from ..settings import SolverSettings
from .derivatives import AffineParts, derivative_functions
from .kinematics import PrescribedKinematics
from .mechanics import TENDON_FORCE, MotionMechanics, motion_mechanics
from .solution import InverseSolution

#: Moco's bounds of the normalized tendon force and of its rate.
TENDON_FORCE_BOUNDS = (0.0, 5.0)
TENDON_FORCE_RATE_BOUNDS = (-1000.0, 1000.0)
#: Moco's weight of the squared implicit auxiliary derivatives.
TENDON_FORCE_RATE_WEIGHT = 0.01
#: Ipopt options of every solve, under the caller's ``options``: MUMPS
#: without its permuting scaling (a weighted matching).  With it, MUMPS
#: orders the graph of the matched pivot pairs, which fills these KKT
#: matrices more; without it the same iterates cost less as muscles are
#: added: the same iterations and optima, solves 8.6x faster on Rajagopal2016
#: (80 muscles), 2.1x on Gait10dof18musc (18), equal on the MocoInverse
#: squat (9) (``benchmarks/bench_inverse_many_muscles.py``; README, "Muscle
#: redundancy with prescribed kinematics").
DEFAULT_IPOPT_OPTIONS = {"mumps_permuting_scaling": 0}


def _finite(value, name, low=-math.inf, low_open=False):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    bad = not math.isfinite(number) or number < low or (low_open and number == low)
    if bad:
        interval = f"({low}, inf)" if low_open else f"[{low}, inf)"
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return number


def _solver_options(options):
    """``nlpsol`` options: :data:`DEFAULT_IPOPT_OPTIONS` in ``options['ipopt']``
    unless ``options`` sets them (a mapping, or None)."""
    if options is None:
        options = {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a mapping of nlpsol options such as "
                         f"{{'ipopt': {{'mumps_permuting_scaling': 7}}}}, got {options!r}")
    ipopt = options.get("ipopt", {})
    if not isinstance(ipopt, Mapping):
        raise ValueError(f"options['ipopt'] must be a mapping of Ipopt options, got {ipopt!r}")
    return {**options, "ipopt": {**DEFAULT_IPOPT_OPTIONS, **ipopt}}


def add_external_loads(model: MechModel,
                       loads: str | os.PathLike | Iterable[ExternalForce]) -> list:
    """Add ``loads`` (an OpenSim ExternalLoads XML path, or ExternalForce
    objects) to ``model``, skipping those already in it; the loads added."""
    if isinstance(loads, (str, os.PathLike)):
        from symmuscle.opensim_io import read_external_loads

        return read_external_loads(loads, model)
    loads = list(loads)
    wrong = [type(load).__name__ for load in loads if not isinstance(load, ExternalForce)]
    if wrong:
        raise ValueError(f"external_loads must be an ExternalLoads XML path or ExternalForce "
                         f"objects, got {wrong}")
    present = {id(load) for load in model.external_forces()}
    return [model.add_external_force(load) for load in loads if id(load) not in present]


def reserve_name(model: MechModel, coordinate: str) -> str:
    """Moco's name of the reserve on a coordinate: ``reserve_jointset_JOINT_COORD``."""
    for joint in model.joints():
        if any(c.name == coordinate for c in joint.coordinates):
            return f"reserve_jointset_{joint.name}_{coordinate}"
    return f"reserve_{coordinate}"


class MuscleRedundancyProblem:
    """MocoInverse's problem on ``model`` (a :class:`~symmuscle.model.MechModel`
    whose muscles have activation dynamics and DeGrooteFregly2016 materials
    with ``tendon_force_state``) along ``kinematics`` (module docstring).

    * ``kinematics``: a ``.sto``/``.mot`` path, or a
      :class:`~ocp.inverse.kinematics.PrescribedKinematics`; it must hold every
      coordinate of the model that is a state (coupled ones follow);
      ``lowpass_cutoff`` (Hz) filters a table read from a path;
    * ``reserves``: the optimal force of a reserve on every prescribed
      coordinate (a number > 0), or ``{coordinate: optimal force}``, or None;
    * ``initial_time``, ``final_time``: within the table (default: its range);
    * ``mesh_interval`` (s), ``tolerance``, ``constraint_tolerance`` (default:
      ``tolerance``), ``max_iterations``, ``quiet`` (Ipopt's output);
    * ``barrier_update``: Ipopt's barrier strategy
      (:data:`ocp.settings.BARRIER_UPDATES`), by default
      ``"predictor-corrector"``: on the MocoInverse squat it stops at the
      optimum already at tolerance 1e-4 (26 iterations; ``"probing"`` 36),
      where ``"adaptive"`` stops 0.7 % above it (32);
    * ``options``: ``nlpsol`` options merged over the ones derived here (a
      nested ``{'ipopt': {...}}`` updates Ipopt's, which start from
      :data:`DEFAULT_IPOPT_OPTIONS`);
    * ``minimize_sum_squared_activations``, ``reserves_weight``,
      ``tendon_force_rate_weight``: the goals;
    * ``excitation_bounds``: ``(low, high)`` for every muscle (default: the
      model's), also the activations' bounds;
    * ``external_loads``: an OpenSim ExternalLoads XML path
      (:func:`~symmuscle.opensim_io.read_external_loads`) or
      :class:`~symmuscle.model.ExternalForce` objects, added to ``model``
      (those already in it are kept once); every external load of the model
      must cover the problem's time range.
    """

    def __init__(self, model: MechModel, kinematics: str | os.PathLike | PrescribedKinematics,
                 *, reserves: float | Mapping[str, float] | None = None,
                 initial_time: float | None = None, final_time: float | None = None,
                 mesh_interval: float = 0.02, tolerance: float = 1e-3,
                 constraint_tolerance: float | None = None, max_iterations: int = 3000,
                 minimize_sum_squared_activations: bool = False, reserves_weight: float = 1.0,
                 tendon_force_rate_weight: float = TENDON_FORCE_RATE_WEIGHT,
                 excitation_bounds: tuple[float, float] | None = None,
                 lowpass_cutoff: float | None = None, quiet: bool = True,
                 external_loads: str | os.PathLike | Iterable[ExternalForce] | None = None,
                 barrier_update: str = "predictor-corrector",
                 options: Mapping | None = None):
        self.model = model
        self.mesh_interval = _finite(mesh_interval, "mesh_interval", 0.0, low_open=True)
        self.reserves_weight = _finite(reserves_weight, "reserves_weight", 0.0)
        self.tendon_force_rate_weight = _finite(tendon_force_rate_weight,
                                                "tendon_force_rate_weight", 0.0)
        self.minimize_sum_squared_activations = bool(minimize_sum_squared_activations)
        self.settings = SolverSettings(
            tolerance=tolerance, max_iterations=max_iterations, quiet=quiet,
            constraint_tolerance=tolerance if constraint_tolerance is None
            else constraint_tolerance, barrier_update=barrier_update,
            options=_solver_options(options))
        self.muscles = self._muscles(model)
        added = [] if external_loads is None else add_external_loads(model, external_loads)
        try:
            self._set_up(kinematics, lowpass_cutoff, initial_time, final_time, reserves,
                         excitation_bounds)
        except Exception:                 # bad input: the model as it was
            for load in added:
                model.remove_external_force(load)
            raise
        self._built = None
        self._mechanics = None

    def _set_up(self, kinematics, lowpass_cutoff, initial_time, final_time, reserves,
                excitation_bounds):
        """The DAE, the kinematics, the time range, reserves and bounds."""
        model = self.model
        # Evaluated only numerically, at a few dozen points: no subexpression sharing.
        self.dae = model.dae(share_subexpressions=False)
        self.coordinates = [name[:-len(".value")] for name in self.dae.state_names
                            if name.endswith(".value")]
        if isinstance(kinematics, PrescribedKinematics):
            if lowpass_cutoff is not None:
                raise ValueError("lowpass_cutoff applies to a table read from a path; filter "
                                 "a PrescribedKinematics when making it")
            missing = [c for c in self.coordinates if c not in kinematics.splines]
            if missing:
                raise ValueError(f"kinematics has no values of the coordinates {missing}")
            self.kinematics = kinematics
        else:
            self.kinematics = PrescribedKinematics.from_table(
                kinematics, self.coordinates, lowpass_cutoff=lowpass_cutoff)
        table = self.kinematics.time
        t0 = float(table[0]) if initial_time is None else _finite(initial_time, "initial_time")
        tf = float(table[-1]) if final_time is None else _finite(final_time, "final_time")
        self.kinematics.check_times([t0], "initial_time")
        self.kinematics.check_times([tf], "final_time")
        if not tf > t0:
            raise ValueError(f"final_time must exceed initial_time, got [{t0!r}, {tf!r}]")
        self.initial_time, self.final_time = t0, tf
        for load in model.external_forces():
            load.check_times([t0, tf], "the problem's time range [initial_time, final_time]")
        self.intervals = max(1, math.ceil((tf - t0) / self.mesh_interval - 1e-9))
        self.reserves = self._reserves(reserves)
        self.excitation_bounds = self._excitation_bounds(excitation_bounds)
        self.actuators = [name for name in self.dae.input_names
                          if name not in {f"{m.name}.excitation" for m in self.muscles}]

    # -- checks ------------------------------------------------------------------
    @staticmethod
    def _muscles(model):
        muscles = [s for s in model.axial_springs() if isinstance(s, Muscle)]
        for muscle in muscles:
            if not (muscle.activation_dynamics and
                    muscle.material_state() == TENDON_FORCE):
                raise ValueError(
                    f"muscle {muscle.name!r} needs activation dynamics and the normalized "
                    "tendon force as its state (a DeGrooteFregly2016 material with "
                    "rigid_tendon False and tendon_force_state True)")
        others = [s.name for s in model.axial_springs()
                  if not isinstance(s, Muscle) and s.internal_states()]
        if others:
            raise ValueError(f"springs with states are not supported: {others}")
        return muscles

    def _reserves(self, reserves):
        if reserves is None:
            return {}
        if not isinstance(reserves, Mapping):
            force = _finite(reserves, "reserves (optimal force)", 0.0, low_open=True)
            return {c: force for c in self.coordinates}
        unknown = [c for c in reserves if c not in self.coordinates]
        if unknown:
            raise ValueError(f"reserves: {unknown} are not prescribed coordinates "
                             f"{self.coordinates}")
        return {c: _finite(f, f"reserves[{c!r}] (optimal force)", 0.0, low_open=True)
                for c, f in reserves.items()}

    def _excitation_bounds(self, bounds):
        if bounds is None:
            return {m.name: self.dae.input_bounds[f"{m.name}.excitation"]
                    for m in self.muscles}
        low, high = (_finite(b, "excitation_bounds") for b in bounds)
        if not low < high:
            raise ValueError(f"excitation_bounds must be (low, high) with low < high, "
                             f"got {bounds!r}")
        return {m.name: (low, high) for m in self.muscles}

    # -- the transcription ---------------------------------------------------------
    @property
    def times(self) -> np.ndarray:
        """The Hermite-Simpson points: mesh nodes and midpoints."""
        return np.linspace(self.initial_time, self.final_time, 2 * self.intervals + 1)

    def quadrature_weights(self) -> np.ndarray:
        """Simpson's weights of the points (their sum is the duration)."""
        h = (self.final_time - self.initial_time) / self.intervals
        weights = np.zeros(2 * self.intervals + 1)
        weights[0:-1:2] += h / 6
        weights[1::2] += 4 * h / 6
        weights[2::2] += h / 6
        return weights

    def mechanics(self) -> MotionMechanics:
        """The model's numbers along the motion at the transcription's points
        (or those given to :meth:`use_mechanics`)."""
        if self._mechanics is not None:
            return self._mechanics
        times = self.times
        q, qdot, qddot = self.kinematics.evaluate(times, self.coordinates)
        forces = np.array([m.material.max_iso_force for m in self.muscles])
        return motion_mechanics(self.dae, [m.name for m in self.muscles], forces,
                                self.coordinates, self.actuators, times, q, qdot, qddot)

    def control_gains(self, mechanics: MotionMechanics) -> np.ndarray:
        """The motion's residual rows by each control of the NLP, the model's
        actuators then the reserves: (time, coordinate, control); a reserve
        of optimal force F on a coordinate contributes -F there."""
        n_points = len(mechanics.times)
        reserve_gains = np.zeros((n_points, len(self.coordinates), len(self.reserves)))
        for j, (coordinate, force) in enumerate(self.reserves.items()):
            reserve_gains[:, self.coordinates.index(coordinate), j] = -force
        return np.concatenate([mechanics.control_gains, reserve_gains], axis=2)

    def use_mechanics(self, mechanics: MotionMechanics) -> None:
        """Solve with these numbers along the motion instead of the model's
        (e.g. another program's path lengths and moment arms, to tell model
        differences from solver ones): same times, coordinates, muscles and
        controls as :meth:`mechanics`, arrays of the same shapes."""
        reference = self.mechanics()
        for field in ("coordinates", "muscles", "controls"):
            if list(getattr(mechanics, field)) != list(getattr(reference, field)):
                raise ValueError(f"mechanics.{field} must be {getattr(reference, field)}")
        if np.shape(mechanics.times) != np.shape(reference.times) or \
                np.max(np.abs(np.asarray(mechanics.times) - reference.times)) > 1e-12:
            raise ValueError("mechanics.times must be the problem's points (times)")
        for field in ("lengths", "speeds", "moment_arms", "required", "tension_gains",
                      "control_gains"):
            if np.shape(getattr(mechanics, field)) != np.shape(getattr(reference, field)):
                raise ValueError(f"mechanics.{field} must have shape "
                                 f"{np.shape(getattr(reference, field))}")
        self._mechanics, self._built = mechanics, None

    def build(self) -> dict:
        """Transcribe and create the solver (once): ``{'solver', 'nlp', ...}``."""
        if self._built is None:
            self._built = _Transcription(self).build()
        return self._built

    def solve(self) -> InverseSolution:
        """Solve with Ipopt (quiet unless the problem was made with
        ``quiet=False``); the :class:`~ocp.inverse.solution.InverseSolution`
        (``success`` False, with the last iterate, if Ipopt failed)."""
        start = clock.perf_counter()
        built = self.build()
        build_s = clock.perf_counter() - start
        solver = built["solver"]
        start = clock.perf_counter()
        result = solver(x0=built["w0"], lbx=built["lbw"], ubx=built["ubw"],
                        lbg=built["lbg"], ubg=built["ubg"])
        solve_s = clock.perf_counter() - start
        stats = solver.stats()
        return InverseSolution.from_nlp(self, built, np.asarray(result["x"]).ravel(),
                                        float(result["f"]), stats,
                                        {"build_s": build_s, "solve_s": solve_s})


class _Transcription:
    """The NLP of a :class:`MuscleRedundancyProblem` (Hermite-Simpson)."""

    def __init__(self, problem: MuscleRedundancyProblem):
        self.problem = problem

    def muscle_function(self) -> ca.Function:
        """The muscles' laws at one point, ``(a, ft, dft, e, length, speed) ->
        (da/dt, equilibrium residual, tension)`` stacked in one output (each a
        vector over the muscles), mapped over the points."""
        muscles = self.problem.muscles
        n_m = len(muscles)
        a, ft, dft, e, length, speed = (ca.SX.sym(k, n_m) for k in (
            "a", "ft", "dft", "e", "length", "speed"))
        rates, residuals, tensions = [], [], []
        for i, muscle in enumerate(muscles):
            tension, rows = muscle.tension(
                length[i], speed[i], e[i], {"activation": a[i], TENDON_FORCE: ft[i]},
                {"activation": 0, TENDON_FORCE: dft[i]})
            rates.append(-rows[0])                       # the row is da/dt - rate
            residuals.append(rows[1])                    # the tendon-force equilibrium
            tensions.append(tension)
        return ca.Function("muscles", [a, ft, dft, e, length, speed],
                           [ca.vertcat(*rates, *residuals, *tensions)])

    def constraints(self, v: dict, laws: ca.MX, mech: MotionMechanics) -> tuple:
        """``(g, motion)``: the constraints (equilibrium, equations of motion,
        Hermite-Simpson defects, initial activations) from the variables
        ``v`` and the muscle laws' outputs ``laws`` at the points (rows
        da/dt, equilibrium, tension per muscle); ``motion``, the equations of
        motion's rows."""
        p = self.problem
        n_m = len(p.muscles)
        a, ft, dft, e, u = (v[k] for k in ("activation", TENDON_FORCE, "tendon_force_rate",
                                           "excitation", "control"))
        adot, equilibrium, tension = (laws[k * n_m:(k + 1) * n_m, :] for k in range(3))
        # Equations of motion at every point: required + G tensions + H controls = 0.
        motion = ca.vec(mech.required.T) + ca.diagcat(*[
            ca.sparsify(ca.DM(g)) for g in mech.tension_gains]) @ ca.vec(tension)
        if u.numel():
            motion = motion + ca.diagcat(*[ca.sparsify(ca.DM(g))
                                           for g in p.control_gains(mech)]) @ ca.vec(u)
        # Hermite-Simpson defects of x = (a, ft) with rates (adot, dft).
        x, xdot = ca.vertcat(a, ft), ca.vertcat(adot, dft)
        h = (p.final_time - p.initial_time) / p.intervals
        last = 2 * p.intervals
        start, middle, end = (ca.Slice(i, last + i - 1, 2) for i in (0, 1, 2))
        g = ca.vertcat(
            ca.vec(equilibrium), motion,
            ca.vec(x[:, middle] - 0.5 * (x[:, start] + x[:, end])
                   - h / 8 * (xdot[:, start] - xdot[:, end])),
            ca.vec(x[:, end] - x[:, start] - h / 6 * (
                xdot[:, start] + 4 * xdot[:, middle] + xdot[:, end])),
            a[:, 0] - e[:, 0])                           # initial activation = excitation
        return g, motion

    def variables(self, w, sizes: dict, n_points: int) -> dict:
        """The variable blocks of ``w``, each rows x points."""
        v, offset = {}, 0
        for name, rows in sizes.items():
            v[name] = ca.reshape(w[offset:offset + rows * n_points], rows, n_points)
            offset += rows * n_points
        return v

    @staticmethod
    def point_inputs(v: dict, mech: MotionMechanics):
        """The muscle laws' inputs at the points (one column each)."""
        return ca.vertcat(v["activation"], v[TENDON_FORCE], v["tendon_force_rate"],
                          v["excitation"], mech.lengths.T, mech.speeds.T)

    def objective_terms(self, v: dict, n_points: int) -> dict:
        """The goals (Simpson's rule on the points) of the variables ``v``."""
        p = self.problem
        a, e, u = v["activation"], v["excitation"], v["control"]
        weights = ca.DM(p.quadrature_weights()).T
        effort = ca.sum1(e ** 2)
        if u.numel():
            control_weights = np.array([1.0] * len(p.actuators) +
                                       [p.reserves_weight] * len(p.reserves))
            effort = effort + ca.sum1(ca.DM(np.tile(control_weights[:, None], n_points))
                                      * u ** 2)
        return {
            "excitation_effort": ca.sum2(weights * effort),
            "activation_effort": ca.sum2(weights * ca.sum1(a ** 2))
            if p.minimize_sum_squared_activations else type(a)(0),
            "tendon_force_rates": p.tendon_force_rate_weight * ca.sum2(
                weights * ca.sum1(v["tendon_force_rate"] ** 2)),
        }

    def build(self) -> dict:
        p = self.problem
        mech = p.mechanics()
        n_points, n_m = len(mech.times), len(p.muscles)
        controls = p.actuators + [f"{reserve_name(p.model, c)}.control" for c in p.reserves]
        n_u = len(controls)
        sizes = {"activation": n_m, TENDON_FORCE: n_m, "tendon_force_rate": n_m,
                 "excitation": n_m, "control": n_u}
        n_w = sum(sizes.values()) * n_points
        w = ca.MX.sym("w", n_w)
        v = self.variables(w, sizes, n_points)
        laws_function = self.muscle_function()
        inputs = self.point_inputs(v, mech)
        laws = laws_function.map(n_points)(*ca.vertsplit(inputs, n_m))
        # The constraints in the laws' outputs as symbols give the linear
        # parts; the NLP's have the laws' values substituted.
        outputs = ca.MX.sym("laws", laws.sparsity())
        g_linear, motion_linear = self.constraints(v, outputs, mech)
        g, motion = ca.graph_substitute([g_linear, motion_linear], [outputs], [laws])
        terms = self.objective_terms(v, n_points)
        nlp = {"x": w, "f": sum(terms.values()), "g": g}
        parts = AffineParts(w, outputs, g_linear, inputs, nlp["f"])
        options = {**p.settings.nlpsol_options(),
                   **derivative_functions(parts, point_functions(laws_function))}
        solver_blas.ensure_default_threads()
        return {
            "nlp": nlp, "variables": list(sizes), "controls": controls, "mechanics": mech,
            "terms": ca.Function("terms", [w], [ca.vertcat(*terms.values())]),
            "term_names": list(terms),
            "tension": ca.Function("tension", [w], [laws[2 * n_m:, :]]),
            "motion_residual": ca.Function("motion", [w], [motion]),
            "unpack": ca.Function("unpack", [w], list(v.values())),
            "solver": ca.nlpsol("inverse", "ipopt", nlp, options),
            "w0": self._guess(mech, n_points, n_u), "lbg": np.zeros(g.numel()),
            "ubg": np.zeros(g.numel()), **self._bounds(n_points, n_u, controls),
        }

    def _bounds(self, n_points, n_u, controls):
        p = self.problem
        low_e = np.array([p.excitation_bounds[m.name][0] for m in p.muscles])
        high_e = np.array([p.excitation_bounds[m.name][1] for m in p.muscles])
        actuator_bounds = [p.dae.input_bounds.get(c, (-np.inf, np.inf)) for c in p.actuators]
        low_u = np.array([b[0] for b in actuator_bounds] + [-np.inf] * len(p.reserves))
        high_u = np.array([b[1] for b in actuator_bounds] + [np.inf] * len(p.reserves))
        n_m = len(p.muscles)
        blocks = [(low_e, high_e), (np.full(n_m, TENDON_FORCE_BOUNDS[0]),
                                    np.full(n_m, TENDON_FORCE_BOUNDS[1])),
                  (np.full(n_m, TENDON_FORCE_RATE_BOUNDS[0]),
                   np.full(n_m, TENDON_FORCE_RATE_BOUNDS[1])), (low_e, high_e), (low_u, high_u)]
        return {"lbw": np.concatenate([np.tile(b[0], n_points) for b in blocks]),
                "ubw": np.concatenate([np.tile(b[1], n_points) for b in blocks])}

    def _guess(self, mech, n_points, n_u):
        """Low activations and excitations, tendon forces that carry the
        required generalized forces in the least-squares sense (clipped to
        their bounds), their finite-difference rates, controls 0."""
        p = self.problem
        n_m = len(p.muscles)
        forces = np.array([m.material.max_iso_force for m in p.muscles])
        ft = np.zeros((n_m, n_points))
        for k in range(n_points):
            gains = mech.tension_gains[k] * forces[None, :]
            ft[:, k] = np.linalg.lstsq(gains, -mech.required[k], rcond=None)[0] \
                if n_m else ft[:, k]
        ft = np.clip(ft, 0.01, 1.0)
        dft = np.gradient(ft, mech.times, axis=1) if n_points > 1 else np.zeros_like(ft)
        level = np.clip(ft, *[np.array([b[i] for b in p.excitation_bounds.values()])[:, None]
                              for i in (0, 1)])
        blocks = [level, ft, np.clip(dft, *TENDON_FORCE_RATE_BOUNDS), level,
                  np.zeros((n_u, n_points))]
        return np.concatenate([b.T.ravel() for b in blocks])
