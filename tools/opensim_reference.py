"""Generate OpenSim reference data for symmuscle's tests.

This script runs only inside a separate OpenSim virtual environment: the
``opensim`` package bundles its own CasADi and must never be imported in the
same process as the ``casadi`` package that symmuscle uses. Set it up once::

    python3 -m venv /work/opensim-venv
    /work/opensim-venv/bin/pip install opensim numpy

and run, from the repository root::

    /work/opensim-venv/bin/python tools/opensim_reference.py --out symmuscle/data
    /work/opensim-venv/bin/python tools/opensim_reference.py --out tests/data --time
    /work/opensim-venv/bin/python tools/opensim_reference.py --out tests/data --millard-bezier

(the package data that ``symmuscle verify`` reads goes to ``symmuscle/data``;
references used by tests alone go to ``tests/data``; a full run without
``--millard-bezier`` writes the four ``--millard-bezier`` files too, into the
same directory).

It writes these JSON files (each with a ``header``: OpenSim version, date,
script, description and the meaning of every field):

``opensim_millard2012_curves.json``
    Samples (x, y, dy/dx) of the default Millard2012EquilibriumMuscle curves,
    as the muscle uses them after ``finalizeFromProperties`` (the damped model,
    OpenSim's default fiber_damping 0.1), plus the two curves that change in the
    undamped model (fiber_damping 0).
``opensim_degroote2016_curves.json``
    Samples of the DeGrooteFregly2016Muscle curves (default parameters).
``opensim_millard2012_bezier_curves.json``
    Dense samples of stand-alone Millard2012 curves (default and customised),
    beyond their domains.
``opensim_millard2012_bezier_equilibrium.json``
    ``equilibrateMuscles`` results of Millard2012EquilibriumMuscles with
    default and customised curves.
``opensim_thelen2003_force_velocity.json``
    Thelen2003Muscle fibre velocities and force-velocity multipliers as OpenSim
    solves them.
``opensim_activation_rates.json``
    Activation rates of Millard2012EquilibriumMuscle and Thelen2003Muscle
    (these four files are written by ``--millard-bezier`` alone).
``opensim_equilibrium.json``
    Static (zero-velocity) equilibria from ``Model.equilibrateMuscles`` for
    Millard2012EquilibriumMuscle (damped and undamped) and Thelen2003Muscle
    over grids of path lengths, activations and parameter sets.
``opensim_timing.json`` (only with ``--time``)
    Median wall time of one ``Model.equilibrateMuscles`` call per muscle type.

Each model is a single muscle from the ground origin to the origin of a body
on a slider joint (the path runs along the slider's x axis, so the path length
equals the slider coordinate); gravity is zero.

OpenSim's equilibrium solvers stop at a force error of 1e-8 * max isometric
force (hard-coded, not a property). To make the reference tight, each solution
is then polished by a few Newton steps on the fiber length state in which every
residual is evaluated by OpenSim itself (its curves, its pennation model and
its tendon); the raw ``equilibrateMuscles`` result is kept beside it.
"""

import argparse
import json
import math
import os
import statistics
import time

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_reference.py"

# Parameter sets (max isometric force N, optimal fiber length m, tendon slack
# length m, pennation angle at optimal fiber length rad).
PARAMETER_SETS = [
    {"max_isometric_force": 1000.0, "optimal_fiber_length": 0.1,
     "tendon_slack_length": 0.2, "pennation_angle_at_optimal": 0.0},
    {"max_isometric_force": 10.0, "optimal_fiber_length": 0.5,
     "tendon_slack_length": 0.5,
     "pennation_angle_at_optimal": math.radians(20.0)},
    {"max_isometric_force": 500.0, "optimal_fiber_length": 0.08,
     "tendon_slack_length": 0.25, "pennation_angle_at_optimal": 0.3},
]

# Path lengths l = T + s * lo for these s (0.3 puts Millard's fiber at its
# minimum length, the largest ones stretch the passive fiber well past 1).
LENGTH_FACTORS = [0.3, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.35, 1.5, 1.7]
ACTIVATIONS = [0.01, 0.05, 0.2, 0.5, 1.0]

# Thelen2003Muscle curve parameters, set explicitly to the published defaults
# (the same values ArtiSynth's Thelen2003AxialMuscle uses).
THELEN_CURVE_PARAMETERS = {
    "FmaxTendonStrain": 0.04, "FmaxMuscleStrain": 0.6, "KshapeActive": 0.45,
    "KshapePassive": 5.0, "Af": 0.25, "Flen": 1.4,
}

CURVE_POINTS = 101
MILLARD_CURVE_RANGES = {
    "active_force_length": (0.3, 2.0),
    "passive_fiber_force_length": (0.9, 1.8),
    "force_velocity": (-1.1, 1.1),
    "tendon_force_length": (0.95, 1.06),
}
DEGROOTE_CURVE_RANGES = {
    "active_force_length": (0.3, 2.0),
    "passive_fiber_force_length": (0.3, 1.8),
    "force_velocity": (-1.1, 1.1),
    "tendon_force_length": (0.95, 1.06),
}

POLISH_TOLERANCE = 1e-13   # times max isometric force, on the static residual
POLISH_MAX_STEPS = 10


# ---------------------------------------------------------------------------
# Models
# ---------------------------------------------------------------------------

class SingleMuscleModel:
    """One muscle between the ground origin and a body on an x slider."""

    def __init__(self, muscle):
        self.model = osim.Model()
        self.model.setName("single_muscle")
        self.model.setGravity(osim.Vec3(0.0))
        body = osim.Body("body", 1.0, osim.Vec3(0.0), osim.Inertia(1.0))
        self.model.addBody(body)
        joint = osim.SliderJoint("slider", self.model.getGround(), body)
        joint.updCoordinate().setName("x")
        self.model.addJoint(joint)
        muscle.setName("muscle")
        muscle.addNewPathPoint("origin", self.model.updGround(), osim.Vec3(0.0))
        muscle.addNewPathPoint("insertion", body, osim.Vec3(0.0))
        self.model.addForce(muscle)
        self.state = self.model.initSystem()
        self.coordinate = self.model.getCoordinateSet().get("x")
        generic = self.model.getMuscles().get("muscle")
        self.muscle = type(muscle).safeDownCast(generic)

    def set_length_and_activation(self, length, activation):
        """Path length = slider coordinate (the path lies on the x axis)."""
        self.coordinate.setValue(self.state, length, False)
        self.coordinate.setSpeedValue(self.state, 0.0)
        self.muscle.setActivation(self.state, activation)

    def equilibrate(self):
        self.model.equilibrateMuscles(self.state)
        self.model.realizeDynamics(self.state)

    def set_fiber_length(self, fiber_length):
        self.muscle.setFiberLength(self.state, fiber_length)
        self.model.realizeDynamics(self.state)


def make_millard(params, fiber_damping):
    muscle = osim.Millard2012EquilibriumMuscle(
        "muscle", params["max_isometric_force"],
        params["optimal_fiber_length"], params["tendon_slack_length"],
        params["pennation_angle_at_optimal"])
    muscle.set_fiber_damping(fiber_damping)
    # The damped model allows 0; the undamped model requires >= 0.01.
    minimum = 0.0 if fiber_damping > 0 else 0.01
    muscle.set_minimum_activation(minimum)
    muscle.setMinControl(minimum)
    return muscle


def make_thelen(params):
    muscle = osim.Thelen2003Muscle(
        "muscle", params["max_isometric_force"],
        params["optimal_fiber_length"], params["tendon_slack_length"],
        params["pennation_angle_at_optimal"])
    for name, value in THELEN_CURVE_PARAMETERS.items():
        getattr(muscle, "set_" + name)(value)
    muscle.set_minimum_activation(0.01)  # the lowest OpenSim accepts
    muscle.setMinControl(0.01)
    return muscle


MUSCLE_VARIANTS = {
    "Millard2012EquilibriumMuscle_damped": (
        "Millard2012EquilibriumMuscle", lambda p: make_millard(p, 0.1)),
    "Millard2012EquilibriumMuscle_undamped": (
        "Millard2012EquilibriumMuscle", lambda p: make_millard(p, 0.0)),
    "Thelen2003Muscle": ("Thelen2003Muscle", make_thelen),
}


def opensim_settings(muscle):
    """OpenSim settings (as in force after finalizeFromProperties)."""
    settings = {
        "minimum_activation": muscle.get_minimum_activation(),
        "maximum_pennation_angle": muscle.get_maximum_pennation_angle(),
        "max_contraction_velocity": muscle.get_max_contraction_velocity(),
        "ignore_tendon_compliance": muscle.get_ignore_tendon_compliance(),
        "ignore_activation_dynamics": muscle.get_ignore_activation_dynamics(),
        "minimum_fiber_length": muscle.getMinimumFiberLength(),
        # OpenSim has no switch for this; fV = 1 at zero velocity anyway.
        "ignore_force_velocity": False,
        "equilibrium_tolerance_N": 1e-8 * muscle.getMaxIsometricForce(),
        "polish_tolerance_N": POLISH_TOLERANCE * muscle.getMaxIsometricForce(),
    }
    if isinstance(muscle, osim.Millard2012EquilibriumMuscle):
        fal = muscle.getActiveForceLengthCurve()
        settings.update({
            "fiber_damping": muscle.get_fiber_damping(),
            "use_fiber_damping": muscle.getUseFiberDamping(),
            "active_force_length_minimum_value": fal.getMinValue(),
            "equilibrium_max_iterations": 200,
        })
    else:
        settings.update({
            name: getattr(muscle, "get_" + name)()
            for name in THELEN_CURVE_PARAMETERS})
        settings["fv_linear_extrap_threshold"] = \
            muscle.get_fv_linear_extrap_threshold()
        settings["equilibrium_max_iterations"] = 20
    return settings


# ---------------------------------------------------------------------------
# Equilibria
# ---------------------------------------------------------------------------

def static_residual(sm, activation):
    """Fiber force along the tendon at zero velocity minus tendon force (N).

    Built from OpenSim's own multipliers: Fo (a fL + fP) cos(phi) - Ft.
    """
    m = sm.muscle
    s = sm.state
    fiber = m.getMaxIsometricForce() * (
        activation * m.getActiveForceLengthMultiplier(s)
        + m.getPassiveForceMultiplier(s))
    return fiber * m.getCosPennationAngle(s) - m.getTendonForce(s)


def polish_equilibrium(sm, activation):
    """Newton steps on the fiber length, each residual evaluated by OpenSim.

    Returns the number of accepted steps. Leaves the state at the best point.
    """
    m = sm.muscle
    tol = POLISH_TOLERANCE * m.getMaxIsometricForce()
    min_length = m.getMinimumFiberLength()
    h = 1e-8 * m.getOptimalFiberLength()

    def residual_at(fiber_length):
        sm.set_fiber_length(fiber_length)
        return static_residual(sm, activation)

    length = m.getFiberLength(sm.state)
    residual = residual_at(length)
    steps = 0
    while abs(residual) > tol and steps < POLISH_MAX_STEPS:
        slope = (residual_at(length + h) - residual_at(length - h)) / (2 * h)
        if slope == 0.0:
            break
        trial = max(length - residual / slope, min_length)
        trial_residual = residual_at(trial)
        if abs(trial_residual) >= abs(residual):
            break
        length, residual = trial, trial_residual
        steps += 1
    sm.set_fiber_length(length)
    return steps


def solved_quantities(sm, activation):
    m = sm.muscle
    s = sm.state
    return {
        "fiber_length": m.getFiberLength(s),
        "pennation_angle": m.getPennationAngle(s),
        "lm": m.getFiberLengthAlongTendon(s),
        "tendon_length": m.getTendonLength(s),
        "tendon_force": m.getTendonForce(s),
        "active_fiber_force": m.getActiveFiberForce(s),
        "active_force_length_multiplier": m.getActiveForceLengthMultiplier(s),
        "passive_force_multiplier": m.getPassiveForceMultiplier(s),
        "force_velocity_multiplier": m.getForceVelocityMultiplier(s),
        "fiber_velocity": m.getFiberVelocity(s),
        "static_residual": static_residual(sm, activation),
    }


def failure_summary(error):
    """The informative lines of an OpenSim MuscleCannotEquilibrate message."""
    lines = [line.strip() for line in str(error).splitlines()]
    keep = [line for line in lines
            if line.startswith(("Solution error", "Fiber length is"))]
    return "; ".join(keep) or lines[0]


def equilibrium_record(sm, length, activation):
    sm.set_length_and_activation(length, activation)
    record = {"l": length, "activation": activation}
    try:
        sm.equilibrate()
    except RuntimeError as error:
        record.update({"converged": False, "error": failure_summary(error)})
        return record
    raw = solved_quantities(sm, activation)
    steps = polish_equilibrium(sm, activation)
    record["converged"] = True
    record.update(solved_quantities(sm, activation))
    record["polish_steps"] = steps
    record["fiber_at_lower_bound"] = bool(
        record["fiber_length"] <= sm.muscle.getMinimumFiberLength() * (1 + 1e-12))
    record["equilibrate_fiber_length"] = raw["fiber_length"]
    record["equilibrate_tendon_force"] = raw["tendon_force"]
    record["equilibrate_static_residual"] = raw["static_residual"]
    return record


def equilibrium_case(variant, params):
    muscle_type, factory = MUSCLE_VARIANTS[variant]
    sm = SingleMuscleModel(factory(params))
    activations = list(ACTIVATIONS)
    if sm.muscle.get_minimum_activation() == 0.0:
        activations.insert(0, 0.0)
    T = params["tendon_slack_length"]
    lo = params["optimal_fiber_length"]
    records = [equilibrium_record(sm, T + s * lo, a)
               for s in LENGTH_FACTORS for a in activations]
    return {
        "variant": variant,
        "muscle": muscle_type,
        "parameters": dict(params),
        "opensim_settings": opensim_settings(sm.muscle),
        "records": records,
    }


EQUILIBRIUM_FIELDS = {
    "cases[].variant": "muscle type plus the OpenSim model variant "
                       "(Millard damped: fiber_damping 0.1; undamped: 0)",
    "cases[].muscle": "OpenSim class",
    "cases[].parameters": "Fo N, lo m, T m, pennation at lo rad",
    "cases[].opensim_settings": "settings in force (after finalize); "
                                "equilibrium_tolerance_N and "
                                "equilibrium_max_iterations are OpenSim's "
                                "hard-coded solver limits (tolerance 1e-8 Fo on "
                                "the force error); ignore_force_velocity is "
                                "always false (OpenSim has no such option)",
    "l": "path (musculotendon) length, m",
    "converged": "false if equilibrateMuscles threw (then only 'error', the "
                 "solver's message, follows)",
    "activation": "activation (state value, >= minimum_activation)",
    "fiber_length": "fiber length lf, m (polished equilibrium)",
    "pennation_angle": "rad",
    "lm": "fiber length along the tendon = lf cos(pennation), m "
          "(ArtiSynth's muscle length)",
    "tendon_length": "l - lm, m",
    "tendon_force": "N, the muscle's force at static equilibrium",
    "active_fiber_force": "Fo a fL fV (fV from the model's velocity, ~1), N",
    "active_force_length_multiplier": "fL(lf/lo) as OpenSim evaluates it",
    "passive_force_multiplier": "fP(lf/lo)",
    "force_velocity_multiplier": "fV at the model's fiber velocity (~1)",
    "fiber_velocity": "m/s, from OpenSim's state derivative (~0)",
    "static_residual": "Fo (a fL + fP) cos(pennation) - tendon_force, N",
    "polish_steps": "Newton steps taken after equilibrateMuscles",
    "fiber_at_lower_bound": "fiber clamped at minimum_fiber_length (OpenSim "
                            "clamps; then no equilibrium, not comparable to "
                            "ArtiSynth which has no minimum)",
    "equilibrate_*": "the same quantities straight from equilibrateMuscles, "
                     "before polishing",
}


def equilibrium_data():
    cases = [equilibrium_case(variant, params)
             for variant in MUSCLE_VARIANTS for params in PARAMETER_SETS]
    description = (
        "Static equilibria (zero path speed) of single OpenSim muscles, solved "
        "by Model.equilibrateMuscles and then polished to |static_residual| <= "
        f"{POLISH_TOLERANCE:g} Fo with OpenSim's own evaluations. Path lengths "
        f"l = T + s lo for s in {LENGTH_FACTORS}. Zero-force solutions (slack "
        "tendon, zero active and passive fiber force) have non-unique fiber "
        "lengths.")
    return {"header": header(description, EQUILIBRIUM_FIELDS), "cases": cases}


# ---------------------------------------------------------------------------
# Curves
# ---------------------------------------------------------------------------

def sample(value, derivative, x_range):
    points = []
    for x in np.linspace(x_range[0], x_range[1], CURVE_POINTS):
        x = float(x)
        point = {"x": x, "y": value(x)}
        if derivative is not None:
            point["dydx"] = derivative(x)
        points.append(point)
    return points


def sample_spline_curve(curve, x_range):
    return sample(curve.calcValue, lambda x: curve.calcDerivative(x, 1),
                  x_range)


def finalized_millard(fiber_damping):
    """A Millard muscle whose curves have been adapted to the damping mode."""
    muscle = osim.Millard2012EquilibriumMuscle()
    muscle.set_fiber_damping(fiber_damping)
    muscle.finalizeFromProperties()
    return muscle


def force_velocity_parameters(curve):
    return {
        "concentric_slope_at_vmax": curve.getConcentricSlopeAtVmax(),
        "concentric_slope_near_vmax": curve.getConcentricSlopeNearVmax(),
        "isometric_slope": curve.getIsometricSlope(),
        "eccentric_slope_at_vmax": curve.getEccentricSlopeAtVmax(),
        "eccentric_slope_near_vmax": curve.getEccentricSlopeNearVmax(),
        "max_eccentric_velocity_force_multiplier":
            curve.getMaxEccentricVelocityForceMultiplier(),
        "concentric_curviness": curve.getConcentricCurviness(),
        "eccentric_curviness": curve.getEccentricCurviness(),
    }


def active_force_length_parameters(curve):
    return {
        "min_norm_active_fiber_length": curve.getMinActiveFiberLength(),
        "transition_norm_fiber_length": curve.getTransitionFiberLength(),
        "max_norm_active_fiber_length": curve.getMaxActiveFiberLength(),
        "shallow_ascending_slope": curve.getShallowAscendingSlope(),
        "minimum_value": curve.getMinValue(),
    }


def millard_curves_data():
    damped = finalized_millard(0.1)
    undamped = finalized_millard(0.0)
    r = MILLARD_CURVE_RANGES
    curves = {
        "active_force_length": sample_spline_curve(
            damped.getActiveForceLengthCurve(), r["active_force_length"]),
        "passive_fiber_force_length": sample_spline_curve(
            damped.getFiberForceLengthCurve(), r["passive_fiber_force_length"]),
        "force_velocity": sample_spline_curve(
            damped.getForceVelocityCurve(), r["force_velocity"]),
        "tendon_force_length": sample_spline_curve(
            damped.getTendonForceLengthCurve(), r["tendon_force_length"]),
    }
    undamped_curves = {
        "active_force_length": sample_spline_curve(
            undamped.getActiveForceLengthCurve(), r["active_force_length"]),
        "force_velocity": sample_spline_curve(
            undamped.getForceVelocityCurve(), r["force_velocity"]),
    }
    parameters = {
        model: {
            "active_force_length": active_force_length_parameters(
                m.getActiveForceLengthCurve()),
            "force_velocity": force_velocity_parameters(
                m.getForceVelocityCurve()),
        }
        for model, m in (("damped", damped), ("undamped", undamped))
    }
    description = (
        "Default Millard2012EquilibriumMuscle curves (quintic Bezier "
        "SmoothSegmentedFunctions) sampled with calcValue / calcDerivative. "
        "'curves' are those of a default muscle (fiber_damping 0.1, the damped "
        "model) after finalizeFromProperties, which sets the active "
        "force-length floor (minimum_value) to 0 and the force-velocity slopes "
        "at +-vmax to 0. 'undamped_model_curves' are the two curves that change "
        "when fiber_damping < 0.001 (OpenSim then sets damping to 0 and uses the "
        "classic Hill model): active force-length floor 0.1 (also the floor of "
        "a stand-alone default ActiveForceLengthCurve) and force-velocity "
        "slopes at +-vmax of half the slopes near vmax. The passive and tendon "
        "curves are the same in both models.")
    fields = {
        "x": "active / passive: normalized fiber length lf/lo; force_velocity: "
             "normalized fiber velocity vf/(lo vmax); tendon: normalized tendon "
             "length lt/T",
        "y": "curve value (normalized force or multiplier)",
        "dydx": "first derivative",
        "curve_parameters": "curve shape parameters in force in each model",
    }
    return {"header": header(description, fields),
            "curve_parameters": parameters,
            "curves": curves,
            "undamped_model_curves": undamped_curves}


AFL_DEFAULTS = {"min_norm_active_fiber_length": 0.4441,
                "transition_norm_fiber_length": 0.73,
                "max_norm_active_fiber_length": 1.8123,
                "shallow_ascending_slope": 0.8616, "minimum_value": 0.1}
FV_DEFAULTS = {"concentric_slope_at_vmax": 0.0, "concentric_slope_near_vmax": 0.25,
               "isometric_slope": 5.0, "eccentric_slope_at_vmax": 0.0,
               "eccentric_slope_near_vmax": 0.15,
               "max_eccentric_velocity_force_multiplier": 1.4,
               "concentric_curviness": 0.6, "eccentric_curviness": 0.9}

# Customised and default curve sets for the Bezier-curve samples: (OpenSim
# class, constructor arguments by name; a set without the optional arguments
# is built by the default constructor and setters, as a fitted curve).
BEZIER_CURVE_SETS = [
    ("ActiveForceLengthCurve", {}),
    ("ActiveForceLengthCurve", dict(AFL_DEFAULTS, minimum_value=0.0)),
    ("ActiveForceLengthCurve", {"min_norm_active_fiber_length": 0.25,
                                "transition_norm_fiber_length": 0.77,
                                "max_norm_active_fiber_length": 1.9,
                                "shallow_ascending_slope": 0.75, "minimum_value": 0.0}),
    ("ActiveForceLengthCurve", {"min_norm_active_fiber_length": 0.3,
                                "transition_norm_fiber_length": 0.6,
                                "max_norm_active_fiber_length": 2.1,
                                "shallow_ascending_slope": 0.5, "minimum_value": 0.05}),
    ("FiberForceLengthCurve", {}),
    ("FiberForceLengthCurve", {"strain_at_zero_force": 0.1,
                               "strain_at_one_norm_force": 0.5}),
    ("FiberForceLengthCurve", {"strain_at_zero_force": 0.040164445253196415,
                               "strain_at_one_norm_force": 0.76595209754141225,
                               "stiffness_at_low_force": 0.2,
                               "stiffness_at_one_norm_force": 2.7556269298527343,
                               "curviness": 0.75}),
    ("FiberForceLengthCurve", {"strain_at_zero_force": -0.1844453874929782,
                               "strain_at_one_norm_force": 0.50595953637679147,
                               "stiffness_at_low_force": 0.2,
                               "stiffness_at_one_norm_force": 2.8968507188359185,
                               "curviness": 0.75}),
    ("FiberForceLengthCurve", {"strain_at_zero_force": 0.15063246213625714,
                               "strain_at_one_norm_force": 0.55063596225627487,
                               "stiffness_at_low_force": 0.2,
                               "stiffness_at_one_norm_force": 4.9999562488826141,
                               "curviness": 0.75}),
    ("FiberForceLengthCurve", {"strain_at_zero_force": 0.1,
                               "strain_at_one_norm_force": 0.6,
                               "stiffness_at_low_force": 0.3,
                               "stiffness_at_one_norm_force": 4.0, "curviness": 0.2}),
    ("TendonForceLengthCurve", {}),
    ("TendonForceLengthCurve", {"strain_at_one_norm_force": 0.033}),
    ("TendonForceLengthCurve", {"strain_at_one_norm_force": 0.06,
                                "stiffness_at_one_norm_force": 40.0,
                                "norm_force_at_toe_end": 0.5, "curviness": 0.8}),
    ("TendonForceLengthCurve", {"strain_at_one_norm_force": 0.1,
                                "stiffness_at_one_norm_force": 20.0,
                                "norm_force_at_toe_end": 0.8, "curviness": 0.0}),
    ("ForceVelocityCurve", {}),
    ("ForceVelocityCurve", dict(FV_DEFAULTS, concentric_slope_at_vmax=0.125,
                                eccentric_slope_at_vmax=0.075)),
    ("ForceVelocityCurve", {"concentric_slope_at_vmax": 0.05,
                            "concentric_slope_near_vmax": 0.3, "isometric_slope": 4.0,
                            "eccentric_slope_at_vmax": 0.1,
                            "eccentric_slope_near_vmax": 0.2,
                            "max_eccentric_velocity_force_multiplier": 1.8,
                            "concentric_curviness": 0.2, "eccentric_curviness": 0.5}),
    ("ForceVelocityInverseCurve", {}),
    ("ForceVelocityInverseCurve", dict(FV_DEFAULTS, concentric_slope_at_vmax=0.125,
                                       eccentric_slope_at_vmax=0.075)),
]
BEZIER_CURVE_POINTS = 401
BEZIER_MARGIN = 0.15   # samples reach this fraction of the domain beyond each end

# Constructor argument order of each curve class (names as the properties).
BEZIER_CONSTRUCTOR_ARGUMENTS = {
    "ActiveForceLengthCurve": [
        "min_norm_active_fiber_length", "transition_norm_fiber_length",
        "max_norm_active_fiber_length", "shallow_ascending_slope", "minimum_value"],
    "FiberForceLengthCurve": [
        "strain_at_zero_force", "strain_at_one_norm_force", "stiffness_at_low_force",
        "stiffness_at_one_norm_force", "curviness"],
    "TendonForceLengthCurve": [
        "strain_at_one_norm_force", "stiffness_at_one_norm_force",
        "norm_force_at_toe_end", "curviness"],
    "ForceVelocityCurve": [
        "concentric_slope_at_vmax", "concentric_slope_near_vmax", "isometric_slope",
        "eccentric_slope_at_vmax", "eccentric_slope_near_vmax",
        "max_eccentric_velocity_force_multiplier", "concentric_curviness",
        "eccentric_curviness"],
}
BEZIER_CONSTRUCTOR_ARGUMENTS["ForceVelocityInverseCurve"] = \
    BEZIER_CONSTRUCTOR_ARGUMENTS["ForceVelocityCurve"]


def bezier_curve(opensim_class, parameters):
    """The OpenSim curve object from its full constructor, or, for the fitted
    fiber and tendon curves (optional parameters absent), from the default
    object and the strain setters."""
    names = BEZIER_CONSTRUCTOR_ARGUMENTS[opensim_class]
    cls = getattr(osim, opensim_class)
    if all(name in parameters for name in names):
        return cls(*[parameters[name] for name in names])
    curve = cls()
    if opensim_class == "FiberForceLengthCurve":
        curve.setCurveStrains(parameters["strain_at_zero_force"],
                              parameters["strain_at_one_norm_force"])
    elif opensim_class == "TendonForceLengthCurve":
        curve.setStrainAtOneNormForce(parameters["strain_at_one_norm_force"])
    else:
        raise ValueError(f"{opensim_class}: give all of {names}")
    return curve


def bezier_domain(opensim_class, curve):
    """The x range of the Bezier segments of an OpenSim curve object."""
    if opensim_class == "ActiveForceLengthCurve":
        return curve.getMinActiveFiberLength(), curve.getMaxActiveFiberLength()
    if opensim_class == "FiberForceLengthCurve":
        return (1 + curve.get_strain_at_zero_force(),
                1 + curve.get_strain_at_one_norm_force())
    if opensim_class == "TendonForceLengthCurve":
        return 1.0, 1 + curve.get_strain_at_one_norm_force()
    if opensim_class == "ForceVelocityCurve":
        return -1.0, 1.0
    return 0.0, curve.getMaxEccentricVelocityForceMultiplier()


def millard_bezier_curves_data():
    records = []
    for opensim_class, parameters in BEZIER_CURVE_SETS:
        curve = bezier_curve(opensim_class, parameters) if parameters \
            else getattr(osim, opensim_class)()
        low, high = bezier_domain(opensim_class, curve)
        margin = BEZIER_MARGIN * (high - low)
        xs = [float(x) for x in np.linspace(low - margin, high + margin,
                                            BEZIER_CURVE_POINTS)]
        records.append({
            "class": opensim_class,
            "parameters": dict(parameters),
            "x": xs,
            "y": [curve.calcValue(x) for x in xs],
            "dydx": [curve.calcDerivative(x, 1) for x in xs],
        })
    description = (
        "Stand-alone OpenSim Millard2012 curves (quintic Bezier "
        "SmoothSegmentedFunctions), default and customised, each sampled with "
        f"calcValue / calcDerivative(x, 1) at {BEZIER_CURVE_POINTS} points from "
        f"{BEZIER_MARGIN:g} of its domain below it to as much above it. "
        "A set that omits the optional parameters of FiberForceLengthCurve / "
        "TendonForceLengthCurve is OpenSim's fitted curve.")
    fields = {"class": "OpenSim curve class",
              "parameters": "properties set (the rest at OpenSim 4.6 defaults)",
              "x": "argument", "y": "calcValue(x)", "dydx": "calcDerivative(x, 1)"}
    return {"header": header(description, fields), "curves": records}


# Millard2012EquilibriumMuscle configurations for the Bezier-curve equilibria:
# name -> (muscle parameters, muscle settings, curve sets by OpenSim class).
RAJAGOPAL_ACTIVE = dict(min_norm_active_fiber_length=0.25, transition_norm_fiber_length=0.77,
                        max_norm_active_fiber_length=1.9, shallow_ascending_slope=0.75,
                        minimum_value=0.0)
RAJAGOPAL_2023_PASSIVE = {
    "soleus": (0.040164445253196415, 0.76595209754141225, 2.7556269298527343),
    "addbrev": (-0.1844453874929782, 0.50595953637679147, 2.8968507188359185),
    "gasmed": (0.15063246213625714, 0.55063596225627487, 4.9999562488826141),
    "recfem": (0.19979433902826457, 0.89974647186619794, 2.8573382466756185),
}


def rajagopal_2023_passive(name):
    e0, e1, k_iso = RAJAGOPAL_2023_PASSIVE[name]
    return dict(strain_at_zero_force=e0, strain_at_one_norm_force=e1,
                stiffness_at_low_force=0.2, stiffness_at_one_norm_force=k_iso,
                curviness=0.75)


RAJAGOPAL_SETTINGS = {"fiber_damping": 0.1, "minimum_activation": 0.01}
MILLARD_BEZIER_CASES = {
    "default_damped": (PARAMETER_SETS[0], {}, {}),
    "default_damped_pennated": (PARAMETER_SETS[1], {}, {}),
    "default_undamped": (PARAMETER_SETS[2], {"fiber_damping": 0.0}, {}),
    "rajagopal2016": (
        {"max_isometric_force": 1500.0, "optimal_fiber_length": 0.1,
         "tendon_slack_length": 0.35, "pennation_angle_at_optimal": 0.2},
        RAJAGOPAL_SETTINGS, {"ActiveForceLengthCurve": RAJAGOPAL_ACTIVE}),
    **{f"rajagopal2023_{name}": (
        {"max_isometric_force": 800.0 + 300.0 * i, "optimal_fiber_length": 0.06 + 0.02 * i,
         "tendon_slack_length": 0.1 + 0.08 * i, "pennation_angle_at_optimal": 0.1 * i},
        RAJAGOPAL_SETTINGS,
        {"ActiveForceLengthCurve": RAJAGOPAL_ACTIVE,
         "FiberForceLengthCurve": rajagopal_2023_passive(name)})
       for i, name in enumerate(RAJAGOPAL_2023_PASSIVE)},
    "custom_tendon_and_large_pennation": (
        {"max_isometric_force": 300.0, "optimal_fiber_length": 0.05,
         "tendon_slack_length": 0.12, "pennation_angle_at_optimal": 0.6},
        {"fiber_damping": 0.05, "minimum_activation": 0.02,
         "maximum_pennation_angle": 1.3},
        {"TendonForceLengthCurve": {"strain_at_one_norm_force": 0.06,
                                    "stiffness_at_one_norm_force": 40.0,
                                    "norm_force_at_toe_end": 0.5, "curviness": 0.8},
         "FiberForceLengthCurve": {"strain_at_zero_force": 0.1,
                                   "strain_at_one_norm_force": 0.5}}),
    "custom_undamped_fitted_tendon": (
        {"max_isometric_force": 50.0, "optimal_fiber_length": 0.2,
         "tendon_slack_length": 0.1, "pennation_angle_at_optimal": 0.05},
        {"fiber_damping": 0.0005, "minimum_activation": 0.03},
        {"TendonForceLengthCurve": {"strain_at_one_norm_force": 0.033},
         "ActiveForceLengthCurve": dict(AFL_DEFAULTS, minimum_value=0.05)}),
}
BEZIER_ACTIVATIONS = [0.0, 0.01, 0.05, 0.3, 1.0]
BEZIER_TENDON_FACTORS = [0.99, 1.0, 1.01, 1.03, 1.05]


def make_bezier_millard(params, settings, curves):
    muscle = osim.Millard2012EquilibriumMuscle(
        "muscle", params["max_isometric_force"], params["optimal_fiber_length"],
        params["tendon_slack_length"], params["pennation_angle_at_optimal"])
    for name, value in settings.items():
        getattr(muscle, "set_" + name)(value)
    if "minimum_activation" in settings:
        muscle.setMinControl(settings["minimum_activation"])
    setters = {"ActiveForceLengthCurve": muscle.setActiveForceLengthCurve,
               "FiberForceLengthCurve": muscle.setFiberForceLengthCurve,
               "TendonForceLengthCurve": muscle.setTendonForceLengthCurve,
               "ForceVelocityCurve": muscle.setForceVelocityCurve}
    for opensim_class, parameters in curves.items():
        setters[opensim_class](bezier_curve(opensim_class, parameters))
    return muscle


def millard_bezier_equilibrium_data():
    cases = []
    for name, (params, settings, curves) in MILLARD_BEZIER_CASES.items():
        sm = SingleMuscleModel(make_bezier_millard(params, settings, curves))
        T, lo = params["tendon_slack_length"], params["optimal_fiber_length"]
        records = []
        for tendon in BEZIER_TENDON_FACTORS:
            for s in LENGTH_FACTORS:
                for a in BEZIER_ACTIVATIONS:
                    sm.set_length_and_activation(T * tendon + s * lo, a)
                    record = {"l": T * tendon + s * lo, "activation": a}
                    try:
                        sm.equilibrate()
                    except RuntimeError as error:
                        record.update({"converged": False, "error": failure_summary(error)})
                        records.append(record)
                        continue
                    m = sm.muscle
                    record.update({
                        "converged": True,
                        "tendon_force": m.getTendonForce(sm.state),
                        "fiber_length": m.getFiberLength(sm.state),
                        "lm": m.getFiberLengthAlongTendon(sm.state),
                        "static_residual": static_residual(sm, m.getActivation(sm.state)),
                        "fiber_at_lower_bound": bool(
                            m.getFiberLength(sm.state)
                            <= m.getMinimumFiberLength() * (1 + 1e-12))})
                    records.append(record)
        cases.append({"name": name, "parameters": dict(params), "settings": dict(settings),
                      "curves": {k: dict(v) for k, v in curves.items()},
                      "opensim_settings": opensim_settings(sm.muscle), "records": records})
    description = (
        "Static equilibria (zero path speed) of single Millard2012EquilibriumMuscles "
        "with default and customised curves (Rajagopal2016/2023-style active and "
        "passive curves, custom tendon curves, undamped models), straight from "
        "Model.equilibrateMuscles (OpenSim's tolerance: 1e-8 Fo on the force error). "
        f"Path lengths l = T f + s lo for f in {BEZIER_TENDON_FACTORS} and s in "
        f"{LENGTH_FACTORS}; activations {BEZIER_ACTIVATIONS} (the state value set; "
        "OpenSim clamps it to minimum_activation).")
    fields = {"cases[].parameters": "Fo N, lo m, T m, pennation at lo rad",
              "cases[].settings": "Millard2012EquilibriumMuscle properties set",
              "cases[].curves": "curve objects set, by class (OpenSim property names; "
                                "absent properties at OpenSim 4.6 defaults)",
              "cases[].opensim_settings": "settings in force after finalize",
              "l": "path length, m", "activation": "activation state set",
              "tendon_force": "N", "fiber_length": "m", "lm": "fiber length along the "
              "tendon, m", "static_residual": "Fo (a fL + fP) cos(phi) - Ft with the "
              "clamped activation, N",
              "fiber_at_lower_bound": "fiber at OpenSim's minimum fiber length"}
    return {"header": header(description, fields), "cases": cases}


# Thelen2003Muscle force-velocity samples: the fibre velocity OpenSim solves
# for from the tendon force (its inverse force-velocity law), and the
# multiplier it reports, over grids of fibre and tendon stretch.
THELEN_FV_PARAMETERS = [
    dict(PARAMETER_SETS[0], Af=0.25, Flen=1.4, fv_linear_extrap_threshold=0.95),
    dict(PARAMETER_SETS[1], Af=0.3, Flen=1.6, fv_linear_extrap_threshold=0.9),
]
THELEN_FV_ACTIVATIONS = [0.05, 0.3, 1.0]
THELEN_FV_FIBER_FACTORS = [0.8, 1.0, 1.2]
THELEN_FV_TENDON_STRAINS = [0.001, 0.005, 0.01, 0.02, 0.03, 0.045, 0.06, 0.08]


def thelen_force_velocity_data():
    cases = []
    for params in THELEN_FV_PARAMETERS:
        muscle = osim.Thelen2003Muscle(
            "muscle", params["max_isometric_force"], params["optimal_fiber_length"],
            params["tendon_slack_length"], params["pennation_angle_at_optimal"])
        for name in ("Af", "Flen", "fv_linear_extrap_threshold"):
            getattr(muscle, "set_" + name)(params[name])
        sm = SingleMuscleModel(muscle)
        m = sm.muscle
        lo, T = params["optimal_fiber_length"], params["tendon_slack_length"]
        height = lo * math.sin(params["pennation_angle_at_optimal"])
        records = []
        for a in THELEN_FV_ACTIVATIONS:
            for factor in THELEN_FV_FIBER_FACTORS:
                fiber = factor * lo
                along = math.sqrt(fiber ** 2 - height ** 2)
                for strain in THELEN_FV_TENDON_STRAINS:
                    sm.set_length_and_activation(along + T * (1 + strain), a)
                    sm.set_fiber_length(fiber)
                    records.append({
                        "activation": a, "fiber_length": fiber,
                        "tendon_strain": strain,
                        "normalized_fiber_velocity": m.getFiberVelocity(sm.state)
                        / (lo * m.getMaxContractionVelocity()),
                        "force_velocity_multiplier": m.getForceVelocityMultiplier(sm.state),
                        "active_force_length_multiplier":
                            m.getActiveForceLengthMultiplier(sm.state)})
        cases.append({"parameters": dict(params), "records": records})
    description = (
        "Thelen2003Muscle force-velocity as OpenSim 4.6 applies it: with the fibre "
        "length and the path length set (tendon strain given), OpenSim solves its "
        "inverse force-velocity law for the fibre velocity; recorded with the "
        "multiplier it reports (getForceVelocityMultiplier).")
    fields = {"parameters": "Fo N, lo m, T m, pennation rad, Af, Flen, threshold",
              "activation": "activation state", "fiber_length": "m",
              "tendon_strain": "(lT - T)/T",
              "normalized_fiber_velocity": "fibre velocity / (lo vmax)",
              "force_velocity_multiplier": "fV reported by OpenSim",
              "active_force_length_multiplier": "fL reported by OpenSim"}
    return {"header": header(description, fields), "cases": cases}


# Activation rates of Millard2012EquilibriumMuscle and Thelen2003Muscle:
# (activation state, control) pairs, inside and outside the bounds.
ACTIVATION_RATE_POINTS = [(0.5, 0.8), (0.5, 0.2), (0.005, 0.0), (0.005, 0.01), (0.3, 1.0),
                          (0.3, 0.0), (1.2, 0.5), (0.02, 0.02), (0.9, 0.95), (0.7, 0.1)]
ACTIVATION_RATE_MUSCLES = {
    "Millard2012EquilibriumMuscle": {"minimum_activation": 0.02,
                                     "activation_time_constant": 0.012,
                                     "deactivation_time_constant": 0.05},
    "Thelen2003Muscle": {"minimum_activation": 0.03, "activation_time_constant": 0.02,
                         "deactivation_time_constant": 0.06},
}


def activation_rate_data():
    cases = []
    for cls, settings in ACTIVATION_RATE_MUSCLES.items():
        muscle = getattr(osim, cls)("muscle", 1000.0, 0.1, 0.2, 0.0)
        for name, value in settings.items():
            getattr(muscle, "set_" + name)(value)
        muscle.setMinControl(settings["minimum_activation"])
        sm = SingleMuscleModel(muscle)
        m, model, state = sm.muscle, sm.model, sm.state
        records = []
        for activation, control in ACTIVATION_RATE_POINTS:
            sm.set_length_and_activation(0.3, activation)
            model.realizeVelocity(state)
            controls = model.updControls(state)
            m.setControls(osim.Vector(1, control), controls)
            model.setControls(state, controls)
            model.realizeAcceleration(state)
            records.append({"activation": activation, "control": control,
                            "activation_in_use": m.getActivation(state),
                            "rate": m.getStateVariableDerivativeValue(state, "activation")})
        cases.append({"muscle": cls, "settings": dict(settings), "records": records})
    description = ("d(activation)/dt of Millard2012EquilibriumMuscle and Thelen2003Muscle "
                   "at activation states and controls (excitations) inside and outside "
                   "their bounds.")
    fields = {"settings": "properties set", "activation": "activation state set",
              "control": "the muscle's control (excitation)",
              "activation_in_use": "getActivation (clamped)",
              "rate": "derivative of the activation state, 1/s"}
    return {"header": header(description, fields), "cases": cases}


def degroote_curves_data():
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.finalizeFromProperties()
    r = DEGROOTE_CURVE_RANGES
    curves = {
        "active_force_length": sample(
            muscle.calcActiveForceLengthMultiplier,
            muscle.calcActiveForceLengthMultiplierDerivative,
            r["active_force_length"]),
        "passive_fiber_force_length": sample(
            muscle.calcPassiveForceMultiplier,
            muscle.calcPassiveForceMultiplierDerivative,
            r["passive_fiber_force_length"]),
        "force_velocity": sample(
            osim.DeGrooteFregly2016Muscle.calcForceVelocityMultiplier, None,
            r["force_velocity"]),
        "tendon_force_length": sample(
            muscle.calcTendonForceMultiplier,
            muscle.calcTendonForceMultiplierDerivative,
            r["tendon_force_length"]),
    }
    parameters = {
        "tendon_strain_at_one_norm_force":
            muscle.get_tendon_strain_at_one_norm_force(),
        "passive_fiber_strain_at_one_norm_force":
            muscle.get_passive_fiber_strain_at_one_norm_force(),
        "active_force_width_scale": muscle.get_active_force_width_scale(),
        "ignore_passive_fiber_force": muscle.get_ignore_passive_fiber_force(),
        "fiber_damping": muscle.get_fiber_damping(),
        "max_contraction_velocity": muscle.get_max_contraction_velocity(),
    }
    description = (
        "DeGrooteFregly2016Muscle curves with default parameters, from the "
        "muscle's calc* methods exposed in Python (calcForceVelocityMultiplier "
        "is static). The force-velocity derivative is not exposed, so its "
        "points have no dydx. No curve is clamped: passive force is negative "
        "below lf/lo = 0.2 and tendon force below lt/T = 1; the force-velocity "
        "formula is valid on [-1, 1] and is sampled slightly beyond.")
    fields = {
        "x": "active / passive: normalized fiber length; force_velocity: "
             "normalized fiber velocity; tendon: normalized tendon length",
        "y": "curve value",
        "dydx": "first derivative (where OpenSim exposes it)",
        "parameters": "muscle properties the curves depend on",
    }
    return {"header": header(description, fields), "parameters": parameters,
            "curves": curves}


# ---------------------------------------------------------------------------
# Timing
# ---------------------------------------------------------------------------

def make_degroote(params):
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.set_max_isometric_force(params["max_isometric_force"])
    muscle.set_optimal_fiber_length(params["optimal_fiber_length"])
    muscle.set_tendon_slack_length(params["tendon_slack_length"])
    muscle.set_pennation_angle_at_optimal(params["pennation_angle_at_optimal"])
    return muscle


TIMING_LENGTH_FACTORS = [0.9, 1.0, 1.1]


def time_equilibrate(factory, params, calls, activation=0.5):
    """Median, min and 90th percentile of one equilibrateMuscles call (us).

    The path length cycles through T + s lo (s in TIMING_LENGTH_FACTORS) so
    that every call starts from a changed position (as in real use); setting
    the length is outside the timed region.
    """
    sm = SingleMuscleModel(factory(params))
    lengths = [params["tendon_slack_length"] + s * params["optimal_fiber_length"]
               for s in TIMING_LENGTH_FACTORS]
    durations = []
    for call in range(calls + 1):
        sm.set_length_and_activation(lengths[call % len(lengths)], activation)
        start = time.perf_counter_ns()
        sm.model.equilibrateMuscles(sm.state)
        durations.append((time.perf_counter_ns() - start) / 1000.0)
    durations = sorted(durations[1:])          # the first call is a warm-up
    return {
        "median_us": statistics.median(durations),
        "min_us": durations[0],
        "p90_us": durations[int(0.9 * (len(durations) - 1))],
        "calls": calls,
        "l": lengths,
        "activation": activation,
    }


def timing_data(calls):
    params = PARAMETER_SETS[0]
    factories = {variant: factory
                 for variant, (_, factory) in MUSCLE_VARIANTS.items()}
    factories["DeGrooteFregly2016Muscle"] = make_degroote
    results = {variant: time_equilibrate(factory, params, calls)
               for variant, factory in factories.items()}
    description = (
        "Wall time of one Model.equilibrateMuscles(state) call from Python "
        "(includes the SWIG call and realizing the state to Velocity after "
        "the path length changed), "
        f"single-muscle model, parameters {params}, measured with "
        "time.perf_counter_ns per call.")
    fields = {"median_us": "median microseconds per call",
              "min_us": "fastest call", "p90_us": "90th percentile",
              "calls": "number of timed calls",
              "l": "path lengths cycled through, m",
              "activation": "activation"}
    return {"header": header(description, fields), "results": results}


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------

def header(description, fields):
    return provenance_header(SCRIPT, description, fields)


def is_flat(mapping):
    return not any(isinstance(v, (dict, list)) for v in mapping.values())


def to_json(value, indent=""):
    """JSON with nested objects indented; each flat record on one line."""
    if isinstance(value, dict):
        inner = indent + " "
        items = [f"{inner}{json.dumps(key)}: {to_json(item, inner)}"
                 for key, item in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list) and value and all(
            isinstance(item, dict) for item in value):
        inner = indent + " "
        if all(is_flat(item) for item in value):
            items = [inner + json.dumps(item, allow_nan=False)
                     for item in value]
        else:
            items = [inner + to_json(item, inner) for item in value]
        return "[\n" + ",\n".join(items) + "\n" + indent + "]"
    return json.dumps(value, allow_nan=False)


def write_json(directory, name, data):
    path = os.path.join(directory, name)
    with open(path, "w") as f:
        f.write(to_json(data) + "\n")
    print(f"wrote {path} ({os.path.getsize(path)} bytes)")


def summarize_equilibria(data):
    for case in data["cases"]:
        failed = sum(not r["converged"] for r in case["records"])
        records = [r for r in case["records"] if r["converged"]]
        fo = case["parameters"]["max_isometric_force"]
        free = [r for r in records if not r["fiber_at_lower_bound"]]
        worst_raw = max(abs(r["equilibrate_static_residual"]) for r in free)
        worst = max(abs(r["static_residual"]) for r in free)
        clamped = sum(r["fiber_at_lower_bound"] for r in records)
        print(f"  {case['variant']:38s} Fo={fo:g}: {len(records)} solved, "
              f"max |residual|/Fo raw {worst_raw / fo:.1e}, "
              f"polished {worst / fo:.1e}, {clamped} at min fiber length, "
              f"{failed} failed")


def write_millard_bezier_files(directory):
    write_json(directory, "opensim_millard2012_bezier_curves.json",
               millard_bezier_curves_data())
    write_json(directory, "opensim_millard2012_bezier_equilibrium.json",
               millard_bezier_equilibrium_data())
    write_json(directory, "opensim_thelen2003_force_velocity.json",
               thelen_force_velocity_data())
    write_json(directory, "opensim_activation_rates.json", activation_rate_data())


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="symmuscle/data",
                        help="output directory (default symmuscle/data, the package data)")
    parser.add_argument("--time", action="store_true",
                        help="only time equilibrateMuscles and write "
                             "opensim_timing.json")
    parser.add_argument("--millard-bezier", action="store_true",
                        help="only write opensim_millard2012_bezier_*.json, "
                             "opensim_thelen2003_force_velocity.json and "
                             "opensim_activation_rates.json")
    parser.add_argument("--calls", type=int, default=5000,
                        help="timed calls per muscle type (with --time)")
    return parser.parse_args()


def main():
    args = parse_args()
    os.makedirs(args.out, exist_ok=True)
    osim.Logger.removeFileSink()          # write no opensim.log here
    osim.Logger.setLevelString("error")   # the summary reports clamped fibers
    if args.time:
        data = timing_data(args.calls)
        for variant, result in data["results"].items():
            print(f"  {variant:40s} {result['median_us']:8.1f} us per "
                  f"equilibrateMuscles call (median of {result['calls']})")
        write_json(args.out, "opensim_timing.json", data)
        return
    write_millard_bezier_files(args.out)
    if args.millard_bezier:
        return
    write_json(args.out, "opensim_millard2012_curves.json",
               millard_curves_data())
    write_json(args.out, "opensim_degroote2016_curves.json",
               degroote_curves_data())
    data = equilibrium_data()
    summarize_equilibria(data)
    write_json(args.out, "opensim_equilibrium.json", data)


if __name__ == "__main__":
    main()
