"""Write small OpenSim model files (.osim) and what OpenSim reports about them,
as reference data for symmuscle's OpenSim importer (symmuscle/opensim_io.py).

This script runs only inside the separate OpenSim virtual environment: the
``opensim`` package bundles its own CasADi and must never be imported in the
same process as the ``casadi`` package that symmuscle uses. From the
repository root::

    /work/opensim-venv/bin/python tools/opensim_models.py --out tests/data/osim

(see tools/opensim_reference.py for setting up that environment). It writes:

``millard.osim``
    Three Millard2012EquilibriumMuscles with non-default properties: a
    compliant one, one with ``ignore_tendon_compliance`` and no damping (the
    undamped model, whose force-velocity slopes OpenSim adapts), and one with
    customised active force-length and tendon force-length curves.
``thelen_degroote.osim``
    A Thelen2003Muscle with non-default curve parameters, a
    DeGrooteFregly2016Muscle in implicit tendon compliance mode and one in
    explicit mode without passive fibre force or activation dynamics.
``millard_opensim_curves.osim``
    Millard2012EquilibriumMuscles configured as Rajagopal2016 and
    RajagopalLaiUhlrich2023 (customised active and passive curves), an undamped
    one with customised tendon and force-velocity curves and a pennation
    limit, and a Thelen2003Muscle with an activation floor and a pennation
    limit.
``defaults.osim``
    One muscle of each class with OpenSim's default properties (only the path
    is set), so the file omits the properties.
``file_defaults.osim``
    defaults.osim with a ``<defaults>`` section (default objects of the
    Thelen2003 and Millard2012 classes, whose properties OpenSim gives to the
    muscles that omit them), the Millard muscle's own active force-length
    curve element removed.
``expected.json``
    For every muscle: its class, its properties as OpenSim's getters report
    them after ``initSystem`` (so after ``finalizeFromProperties``), its path
    points, the Millard curve parameters in force, and the static
    equilibrium from ``Model.equilibrateMuscles`` at the model's default pose
    (path speed 0) and a fixed activation.

Every model is one body on a slider joint along ground x; each muscle runs
from a ground point to a point on the body, both offset by the same (y, z),
so its path length is the slider coordinate plus the muscle's x offset.
"""

import argparse
import json
import os

import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_models.py"
SLIDER_POSITION = 0.05       # m, the coordinate value at which muscles are equilibrated
ACTIVATION = 0.6             # activation for the equilibria
PATH_OFFSET = (0.02, 0.01)   # (y, z) of both path points, m


# ---------------------------------------------------------------------------
# Muscles
# ---------------------------------------------------------------------------

def set_common(muscle, fo, lo, T, pennation, vmax):
    muscle.set_max_isometric_force(fo)
    muscle.set_optimal_fiber_length(lo)
    muscle.set_tendon_slack_length(T)
    muscle.set_pennation_angle_at_optimal(pennation)
    muscle.set_max_contraction_velocity(vmax)
    return muscle


def millard_compliant():
    m = set_common(osim.Millard2012EquilibriumMuscle(), 800.0, 0.12, 0.25, 0.2, 8.0)
    m.set_fiber_damping(0.05)
    m.set_minimum_activation(0.02)
    m.setMinControl(0.02)               # OpenSim requires min_control >= it
    m.set_activation_time_constant(0.012)
    m.set_deactivation_time_constant(0.05)
    return m


def millard_rigid():
    m = set_common(osim.Millard2012EquilibriumMuscle(), 250.0, 0.08, 0.1, 0.0, 12.0)
    m.set_ignore_tendon_compliance(True)
    m.set_fiber_damping(0.0)          # undamped: OpenSim adapts the curves
    return m


def millard_custom_curves():
    m = set_common(osim.Millard2012EquilibriumMuscle(), 500.0, 0.1, 0.2, 0.0, 10.0)
    active = osim.ActiveForceLengthCurve()
    active.set_min_norm_active_fiber_length(0.5)
    active.set_max_norm_active_fiber_length(1.7)
    m.setActiveForceLengthCurve(active)
    tendon = osim.TendonForceLengthCurve()
    tendon.set_strain_at_one_norm_force(0.06)
    m.setTendonForceLengthCurve(tendon)
    return m


def rajagopal_active():
    return osim.ActiveForceLengthCurve(0.25, 0.77, 1.9, 0.75, 0.0)


def millard_rajagopal2016():
    """Rajagopal2016's configuration: custom active curve, damped, minimum activation 0.01."""
    m = set_common(osim.Millard2012EquilibriumMuscle(), 1500.0, 0.1, 0.35, 0.2, 10.0)
    m.set_fiber_damping(0.1)
    m.set_minimum_activation(0.01)
    m.setMinControl(0.01)
    m.setActiveForceLengthCurve(rajagopal_active())
    m.setForceVelocityCurve(osim.ForceVelocityCurve(0.0, 0.25, 5.0, 0.0, 0.15, 1.4, 0.6, 0.9))
    return m


def millard_rajagopal2023_soleus():
    """RajagopalLaiUhlrich2023's soleus: all optional passive-curve properties written."""
    m = set_common(osim.Millard2012EquilibriumMuscle(), 3500.0, 0.05, 0.25, 0.3, 10.0)
    m.set_minimum_activation(0.01)
    m.setMinControl(0.01)
    m.setActiveForceLengthCurve(rajagopal_active())
    m.setFiberForceLengthCurve(osim.FiberForceLengthCurve(
        0.040164445253196415, 0.76595209754141225, 0.2, 2.7556269298527343, 0.75))
    return m


def millard_undamped_custom():
    """Undamped (OpenSim's classic Hill model) with custom tendon and velocity curves."""
    m = set_common(osim.Millard2012EquilibriumMuscle(), 200.0, 0.06, 0.15, 0.1, 12.0)
    m.set_fiber_damping(0.0)
    m.set_minimum_activation(0.02)
    m.setMinControl(0.02)
    m.set_maximum_pennation_angle(1.2)
    m.setTendonForceLengthCurve(osim.TendonForceLengthCurve(0.04, 45.0, 0.6, 0.7))
    m.setForceVelocityCurve(osim.ForceVelocityCurve(0.1, 0.3, 4.0, 0.05, 0.2, 1.6, 0.5, 0.8))
    return m


def thelen_limits():
    m = set_common(osim.Thelen2003Muscle(), 400.0, 0.07, 0.2, 0.4, 10.0)
    m.set_minimum_activation(0.05)
    m.setMinControl(0.05)
    m.set_maximum_pennation_angle(1.0)
    return m


def thelen_custom():
    m = set_common(osim.Thelen2003Muscle(), 600.0, 0.09, 0.22, 0.15, 9.0)
    m.set_FmaxTendonStrain(0.05)
    m.set_FmaxMuscleStrain(0.55)
    m.set_KshapeActive(0.5)
    m.set_KshapePassive(4.5)
    m.set_Af(0.3)
    m.set_Flen(1.5)
    m.set_fv_linear_extrap_threshold(0.9)
    m.set_minimum_activation(0.02)
    m.setMinControl(0.02)
    m.set_activation_time_constant(0.02)
    m.set_deactivation_time_constant(0.06)
    return m


def degroote_implicit():
    m = set_common(osim.DeGrooteFregly2016Muscle(), 30.0, 0.1, 0.05, 0.1, 11.0)
    m.set_fiber_damping(0.01)
    m.set_tendon_strain_at_one_norm_force(0.1)
    m.set_passive_fiber_strain_at_one_norm_force(0.65)
    m.set_active_force_width_scale(1.2)
    m.set_activation_time_constant(0.02)
    m.set_deactivation_time_constant(0.07)
    m.set_activation_dynamics_smoothing(0.2)
    m.set_tendon_compliance_dynamics_mode("implicit")
    return m


def degroote_explicit():
    m = set_common(osim.DeGrooteFregly2016Muscle(), 120.0, 0.07, 0.15, 0.05, 10.0)
    m.set_ignore_passive_fiber_force(True)
    m.set_ignore_activation_dynamics(True)
    m.set_tendon_compliance_dynamics_mode("explicit")
    return m


# (file, [(muscle name, factory, path length at SLIDER_POSITION)])
MODELS = [
    ("millard.osim", [
        ("millard_compliant", millard_compliant, 0.25 + 1.05 * 0.12),
        ("millard_rigid", millard_rigid, 0.1 + 1.0 * 0.08),
        ("millard_custom_curves", millard_custom_curves, 0.2 + 1.0 * 0.1),
    ]),
    ("thelen_degroote.osim", [
        ("thelen", thelen_custom, 0.22 * 1.02 + 1.05 * 0.09),
        ("degroote_implicit", degroote_implicit, 0.05 * 1.03 + 1.0 * 0.1),
        ("degroote_explicit", degroote_explicit, 0.15 * 1.02 + 0.95 * 0.07),
    ]),
    ("millard_opensim_curves.osim", [
        ("millard_rajagopal2016", millard_rajagopal2016, 0.35 * 1.02 + 0.95 * 0.1),
        ("millard_rajagopal2023_soleus", millard_rajagopal2023_soleus,
         0.25 * 1.03 + 1.2 * 0.05),
        ("millard_undamped_custom", millard_undamped_custom, 0.15 * 1.02 + 1.1 * 0.06),
        ("thelen_limits", thelen_limits, 0.2 * 1.01 + 0.9 * 0.07),
    ]),
    ("defaults.osim", [
        ("millard_default", osim.Millard2012EquilibriumMuscle, 0.2 * 1.02 + 0.1),
        ("thelen_default", osim.Thelen2003Muscle, 0.2 * 1.02 + 1.05 * 0.1),
        ("degroote_default", osim.DeGrooteFregly2016Muscle, 0.2 * 1.02 + 0.1),
    ]),
]


# ---------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------

def build_model(name, muscles):
    """A body on an x slider with the given muscles."""
    model = osim.Model()
    model.setName(name)
    model.setGravity(osim.Vec3(0.0))
    body = osim.Body("body", 1.0, osim.Vec3(0.0), osim.Inertia(1.0))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), body)
    joint.updCoordinate().setName("x")
    joint.updCoordinate().setDefaultValue(SLIDER_POSITION)
    model.addJoint(joint)
    y, z = PATH_OFFSET
    for muscle_name, factory, length in muscles:
        muscle = factory()
        muscle.setName(muscle_name)
        offset = length - SLIDER_POSITION
        muscle.addNewPathPoint(muscle_name + "_origin", model.updGround(),
                               osim.Vec3(-offset, y, z))
        muscle.addNewPathPoint(muscle_name + "_insertion", body, osim.Vec3(0.0, y, z))
        model.addForce(muscle)
    return model


def downcast(muscle):
    for cls in (osim.Millard2012EquilibriumMuscle, osim.Thelen2003Muscle,
                osim.DeGrooteFregly2016Muscle):
        found = cls.safeDownCast(muscle)
        if found is not None:
            return found
    raise TypeError(muscle.getConcreteClassName())


# ---------------------------------------------------------------------------
# What OpenSim reports
# ---------------------------------------------------------------------------

COMMON = ["max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
          "pennation_angle_at_optimal", "max_contraction_velocity",
          "ignore_tendon_compliance", "ignore_activation_dynamics",
          "activation_time_constant", "deactivation_time_constant",
          "min_control", "max_control", "default_activation"]
SPECIFIC = {
    "Millard2012EquilibriumMuscle": ["fiber_damping", "minimum_activation",
                                     "maximum_pennation_angle", "default_fiber_length"],
    "Thelen2003Muscle": ["FmaxTendonStrain", "FmaxMuscleStrain", "KshapeActive",
                         "KshapePassive", "Af", "Flen", "fv_linear_extrap_threshold",
                         "minimum_activation", "maximum_pennation_angle",
                         "default_fiber_length"],
    "DeGrooteFregly2016Muscle": ["fiber_damping", "tendon_strain_at_one_norm_force",
                                 "passive_fiber_strain_at_one_norm_force",
                                 "active_force_width_scale", "ignore_passive_fiber_force",
                                 "tendon_compliance_dynamics_mode",
                                 "activation_dynamics_smoothing",
                                 "default_normalized_tendon_force"],
}
MILLARD_CURVES = ["ActiveForceLengthCurve", "ForceVelocityCurve",
                  "FiberForceLengthCurve", "TendonForceLengthCurve"]


def properties(muscle):
    names = COMMON + SPECIFIC[muscle.getConcreteClassName()]
    return {name: getattr(muscle, "get_" + name)() for name in names}


def path_points(muscle):
    points = muscle.getGeometryPath().getPathPointSet()
    result = []
    for i in range(points.getSize()):
        point = osim.PathPoint.safeDownCast(points.get(i))
        location = point.get_location()
        result.append({
            "name": point.getName(),
            "frame": point.getParentFrame().getName(),
            "socket": point.getSocket("parent_frame").getConnecteePath(),
            "location": [location.get(k) for k in range(3)],
        })
    return result


def curve_parameters(muscle):
    """Every property of the four curve objects, as in force (None if unset)."""
    result = {}
    for curve_name in MILLARD_CURVES:
        generic = muscle.getPropertyByName(curve_name).getValueAsObject()
        curve = getattr(osim, curve_name).safeDownCast(generic)
        values = {}
        for i in range(curve.getNumProperties()):
            prop = curve.getPropertyByIndex(i)
            # the typed getter keeps every digit (toString rounds)
            values[prop.getName()] = None if prop.toString() == "()" \
                else getattr(curve, "get_" + prop.getName())()
        result[curve_name] = values
    return result


def static_residual(muscle, state, activation):
    """Fo (a fL + fP) cos(phi) - Ft (N) from OpenSim's own multipliers."""
    fiber = muscle.getMaxIsometricForce() * (
        activation * muscle.getActiveForceLengthMultiplier(state)
        + muscle.getPassiveForceMultiplier(state))
    return fiber * muscle.getCosPennationAngle(state) - muscle.getTendonForce(state)


def equilibrium(model, state, muscle):
    activation = muscle.getActivation(state)
    return {
        "length": muscle.getLength(state),
        "lengthening_speed": muscle.getLengtheningSpeed(state),
        "activation": activation,
        "tendon_force": muscle.getTendonForce(state),
        "fiber_length": muscle.getFiberLength(state),
        "fiber_length_along_tendon": muscle.getFiberLengthAlongTendon(state),
        "pennation_angle": muscle.getPennationAngle(state),
        "fiber_velocity": muscle.getFiberVelocity(state),
        "static_residual": static_residual(muscle, state, activation),
    }


def model_records(model):
    """Properties, path points, curves and equilibria of every muscle."""
    state = model.initSystem()
    muscles = [downcast(model.getMuscles().get(i))
               for i in range(model.getMuscles().getSize())]
    for muscle in muscles:
        muscle.setActivation(state, ACTIVATION)
    model.equilibrateMuscles(state)
    model.realizeDynamics(state)
    records = {}
    for muscle in muscles:
        record = {"class": muscle.getConcreteClassName(),
                  "properties": properties(muscle),
                  "path_points": path_points(muscle)}
        if record["class"] == "Millard2012EquilibriumMuscle":
            record["curves"] = curve_parameters(muscle)
            record["use_fiber_damping"] = muscle.getUseFiberDamping()
        record["equilibrium"] = equilibrium(model, state, muscle)
        records[muscle.getName()] = record
    return records


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------

FIELDS = {
    "models.<file>.<muscle>.class": "OpenSim class",
    "properties": "OpenSim getters (get_<property>) after initSystem, i.e. after "
                  "finalizeFromProperties (Millard: fiber_damping < 0.001 reads 0)",
    "path_points": "PathPointSet: name, parent frame name, socket path, location in "
                   "the parent frame (m)",
    "curves": "Millard only: every property of the four curve objects in force "
              "(null: optional property not set)",
    "use_fiber_damping": "Millard only: false = OpenSim's undamped (classic Hill) model",
    "equilibrium": "after Model.equilibrateMuscles at the default pose (slider "
                   "coordinate x = slider_position, speed 0) with activation set to "
                   "'activation'; length = path length m, tendon_force N, "
                   "fiber_length m, pennation_angle rad, static_residual = "
                   "Fo (a fL + fP) cos(phi) - Ft N from OpenSim's multipliers "
                   "(OpenSim's solver stops at 1e-8 Fo)",
}


# The <defaults> section written into file_defaults.osim (a copy of defaults.osim):
# OpenSim takes a property a muscle element omits from the default object of its
# class, and a whole curve object from there when the muscle has none.
FILE_DEFAULTS = """<defaults>
\t\t\t<Thelen2003Muscle name="default">
\t\t\t\t<FmaxTendonStrain>0.033</FmaxTendonStrain>
\t\t\t\t<Af>0.3</Af>
\t\t\t</Thelen2003Muscle>
\t\t\t<Millard2012EquilibriumMuscle name="default">
\t\t\t\t<fiber_damping>0.02</fiber_damping>
\t\t\t\t<ActiveForceLengthCurve name="default_ActiveForceLengthCurve">
\t\t\t\t\t<min_norm_active_fiber_length>0.3</min_norm_active_fiber_length>
\t\t\t\t</ActiveForceLengthCurve>
\t\t\t\t<TendonForceLengthCurve name="default_TendonForceLengthCurve">
\t\t\t\t\t<strain_at_one_norm_force>0.06</strain_at_one_norm_force>
\t\t\t\t</TendonForceLengthCurve>
\t\t\t</Millard2012EquilibriumMuscle>
\t\t</defaults>
\t\t"""


def write_file_defaults_model(defaults_path, path):
    """file_defaults.osim: defaults.osim with FILE_DEFAULTS, and the Millard
    muscle's own ActiveForceLengthCurve element removed (its
    TendonForceLengthCurve stays, so the default object's is not used)."""
    with open(defaults_path) as f:
        text = f.read()
    at = text.index("<ForceSet")
    text = text[:at] + FILE_DEFAULTS + text[at:]
    muscle = text.index('<Millard2012EquilibriumMuscle name="millard_default">')
    start = text.index("<ActiveForceLengthCurve", muscle)
    end = text.index("</ActiveForceLengthCurve>", start) + len("</ActiveForceLengthCurve>")
    with open(path, "w") as f:
        f.write(text[:start] + text[end:])


def header():
    return provenance_header(
        SCRIPT, "Small OpenSim models written by printToXML, and what OpenSim reports about "
        "their muscles.", FIELDS, slider_position=SLIDER_POSITION, activation=ACTIVATION)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="tests/data/osim",
                        help="output directory (default tests/data/osim)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    expected = {"header": header(), "models": {}}
    for file_name, muscles in MODELS:
        model = build_model(os.path.splitext(file_name)[0], muscles)
        expected["models"][file_name] = model_records(model)
        path = os.path.join(args.out, file_name)
        model.printToXML(path)
        print(f"wrote {path}")
    path = os.path.join(args.out, "file_defaults.osim")
    write_file_defaults_model(os.path.join(args.out, "defaults.osim"), path)
    expected["models"]["file_defaults.osim"] = model_records(osim.Model(path))
    print(f"wrote {path}")
    path = os.path.join(args.out, "expected.json")
    with open(path, "w") as f:
        json.dump(expected, f, indent=1, allow_nan=False)
        f.write("\n")
    print(f"wrote {path}")
    for file_name, records in expected["models"].items():
        for name, record in records.items():
            eq = record["equilibrium"]
            fo = record["properties"]["max_isometric_force"]
            print(f"  {file_name:22s} {name:24s} l={eq['length']:.4f} "
                  f"Ft/Fo={eq['tendon_force'] / fo:.6f} "
                  f"residual/Fo={eq['static_residual'] / fo:.1e}")


if __name__ == "__main__":
    main()
