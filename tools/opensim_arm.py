"""Build the project's two-segment arm (symmuscle/data/arm.json) with OpenSim's
API and record what OpenSim reports about it, as reference data for
symmuscle's jointed models, muscle paths and simulator.

This script runs only inside the separate OpenSim virtual environment: the
``opensim`` package bundles its own CasADi and must never be imported in the
same process as ``casadi`` (it does not import symmuscle either; the JSON
description is read as plain JSON). From the repository root::

    /work/opensim-venv/bin/python tools/opensim_arm.py [symmuscle/data/arm.json]
        [--osim tests/data/osim/arm.osim] [--out tests/data/opensim_arm.json]
        [--no-simulate]

Model, as OpenSim builds it from the description
    Bodies with mass, mass center and inertia [Ixx Iyy Izz Ixy Ixz Iyz] about
    the mass center; each ``hinge`` joint is a PinJoint (rotation about z of
    the parent offset frame) with the given offset frames (body-fixed XYZ
    orientations); path points are PathPoint, ConditionalPathPoint (``range``
    on ``coordinate``) and MovingPathPoint (x, y, z functions of one
    coordinate: ``linear`` = LinearFunction(slope, intercept), ``constant`` =
    Constant); wrap surfaces are WrapCylinders (axis = local z) with the given
    quadrant; a PathWrap ``range`` of [-1, -1] wraps the whole path; muscles
    are DeGrooteFregly2016Muscles with OpenSim's defaults except the options in
    ``muscle_options`` (rigid tendon, activation = excitation).

Output ``tests/data/opensim_arm.json`` (format)::

    header          provenance (OpenSim version, build, date, script, command)
                    and the meaning of every field; ``muscle_options``: every
                    DeGrooteFregly2016Muscle property as OpenSim reports it
                    after initSystem (curve parameters, fiber_damping, ...);
                    ``central_difference_step``
    model           the arm description that was built (the input JSON)
    coordinates     coordinate names in OpenSim's CoordinateSet order
    poses           list of pose records:
        q               {coordinate: value (rad)}
        qdot            {coordinate: speed (rad/s)} used for lengthening speeds
        bodies          {body: {"position": origin in ground (m),
                                "rotation": 3x3 rows, R_ground_body}}
        muscles         {muscle: {
            "length": GeometryPath length (m),
            "lengthening_speed": (m/s) at qdot,
            "moment_arm": {coordinate: computeMomentArm (m)},
            "minus_dl_dq": {coordinate: -(L(q+h) - L(q-h)) / 2h (m)},
            "wrap_active": {wrap object: true if its two tangent points are in
                            the current path},
            "current_path": [{"name", "class", "location_in_ground",
                              "wrap_object"}] the current path (active points in
                            order, wrap tangent points PathWrapPoint inserted)}}
    simulations     {name: {
        "description", "excitations": {muscle: constant excitation},
        "initial_q", "initial_qdot", "integrator", "accuracy",
        "q_error_estimate" (max |q - q of a run at accuracy/1000|, rad),
        "t": [...], "q": {coordinate: [...]}, "qdot": {coordinate: [...]},
        "muscle_force": {muscle: [...]} (tendon force, N),
        "length": {muscle: [...]}}}

Poses cover both coordinate ranges, both sides of the brachialis
ConditionalPathPoint range and elbow angles with and without triceps
wrapping; the script prints which poses wrap.
"""

import argparse
import json
import math
import os

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_arm.py"
DEFAULT_MODEL = "symmuscle/data/arm.json"
DIFFERENCE_STEP = 1e-6          # rad, central differences of the path length
SAMPLE_INTERVAL = 0.01          # s, forward simulation output
DURATION = 1.0                  # s
ACCURACY = 1e-9                 # integrator accuracy (OpenSim's Manager)

SHOULDER_VALUES = [-1.5708, -0.6, 0.5, 1.8, 3.14159]
ELBOW_VALUES = [0.0, 0.15, 0.29, 0.31, 0.6, 1.0, 1.27, 1.29, 1.32, 1.5, 2.0, 2.618]

# The muscle options every muscle of the arm gets (everything else is
# OpenSim's DeGrooteFregly2016Muscle default, recorded in the header).
MUSCLE_OPTIONS = {"ignore_tendon_compliance": True, "ignore_activation_dynamics": True}

SIMULATIONS = [
    # Flexors against moderately excited triceps: the elbow flexes from 0.5 to
    # about 2.46 rad (inside its range; the triceps wrap engages above 1.28)
    # and the shoulder extends to about -1.24 rad. Stronger flexors (e.g.
    # 0.3/0.2/0.4 with triceps 0.1) take the elbow past 3.1 rad.
    ("excited", "constant excitations from the default pose; activation = excitation "
                "(ignore_activation_dynamics), rigid tendon",
     {"BIClong": 0.2, "BICshort": 0.15, "BRA": 0.25, "TRIlong": 0.2, "TRIlat": 0.2}),
    ("passive", "all excitations 0 (no active force: activation 0 exactly, as DGF has "
                "no minimum activation), passive fibre force only, from the default pose",
     {"BIClong": 0.0, "BICshort": 0.0, "BRA": 0.0, "TRIlong": 0.0, "TRIlat": 0.0}),
]


# ---------------------------------------------------------------------------
# Building the model from the description
# ---------------------------------------------------------------------------

def vec3(values):
    return osim.Vec3(*[float(v) for v in values])


def function(description):
    kind = description["type"]
    if kind == "linear":
        slope, intercept = description["coefficients"]
        return osim.LinearFunction(float(slope), float(intercept))
    if kind == "constant":
        return osim.Constant(float(description["value"]))
    raise ValueError(f"function type {kind!r} is not one of 'linear', 'constant'")


def frame(model, name):
    return model.getGround() if name == "ground" else model.getBodySet().get(name)


def add_bodies(model, description):
    for b in description["bodies"]:
        ixx, iyy, izz, ixy, ixz, iyz = b["inertia"]
        inertia = osim.Inertia(ixx, iyy, izz, ixy, ixz, iyz)
        model.addBody(osim.Body(b["name"], b["mass"], vec3(b["mass_center"]), inertia))


def add_joints(model, description):
    for j in description["joints"]:
        if j["type"] != "hinge":
            raise ValueError(f"joint {j['name']}: type {j['type']!r} is not 'hinge'")
        joint = osim.PinJoint(j["name"],
                              frame(model, j["parent"]), vec3(j["location_in_parent"]),
                              vec3(j["orientation_in_parent"]),
                              frame(model, j["child"]), vec3(j["location_in_child"]),
                              vec3(j["orientation_in_child"]))
        (c,) = j["coordinates"]
        coordinate = joint.updCoordinate()
        coordinate.setName(c["name"])
        coordinate.setDefaultValue(c["default_value"])
        coordinate.setDefaultSpeedValue(c["default_speed"])
        coordinate.setRangeMin(c["range"][0])
        coordinate.setRangeMax(c["range"][1])
        coordinate.setDefaultClamped(c["clamped"])
        coordinate.setDefaultLocked(c["locked"])
        model.addJoint(joint)


def add_wrap_surfaces(model, description):
    for w in description["wrap_surfaces"]:
        if w["type"] != "cylinder":
            raise ValueError(f"wrap surface {w['name']}: type {w['type']!r} is not 'cylinder'")
        cylinder = osim.WrapCylinder()
        cylinder.setName(w["name"])
        cylinder.set_radius(w["radius"])
        cylinder.set_length(w["length"])
        cylinder.set_translation(vec3(w["translation"]))
        cylinder.set_xyz_body_rotation(vec3(w["xyz_body_rotation"]))
        cylinder.set_quadrant(w["quadrant"])
        model.updBodySet().get(w["body"]).addWrapObject(cylinder)


def coordinate_path(model, name):
    return model.getCoordinateSet().get(name).getAbsolutePathString()


def add_path_point(model, muscle, index, p):
    name = f"{muscle.getName()}-P{index + 1}"
    body = frame(model, p["body"])
    path = muscle.updGeometryPath()
    if p["type"] == "point":
        path.appendNewPathPoint(name, body, vec3(p["location"]))
        return
    if p["type"] == "conditional":
        point = osim.ConditionalPathPoint()
        point.set_location(vec3(p["location"]))
        point.set_range(0, p["range"][0])
        point.set_range(1, p["range"][1])
        point.connectSocket_coordinate(model.getCoordinateSet().get(p["coordinate"]))
    elif p["type"] == "moving":
        point = osim.MovingPathPoint()
        point.set_x_location(function(p["x"]))
        point.set_y_location(function(p["y"]))
        point.set_z_location(function(p["z"]))
        coordinate = model.getCoordinateSet().get(p["coordinate"])
        for axis in "xyz":
            point.getSocket(f"{axis}_coordinate").connect(coordinate)
    else:
        raise ValueError(f"path point type {p['type']!r} is not one of "
                         "'point', 'conditional', 'moving'")
    point.setName(name)
    point.setParentFrame(body)
    path.updPathPointSet().adoptAndAppend(point)


def add_muscles(model, description):
    for m in description["muscles"]:
        if m["type"] != "DeGrooteFregly2016":
            raise ValueError(f"muscle {m['name']}: type {m['type']!r} is not "
                             "'DeGrooteFregly2016'")
        muscle = osim.DeGrooteFregly2016Muscle()
        muscle.setName(m["name"])
        muscle.set_max_isometric_force(m["max_isometric_force"])
        muscle.set_optimal_fiber_length(m["optimal_fiber_length"])
        muscle.set_tendon_slack_length(m["tendon_slack_length"])
        muscle.set_pennation_angle_at_optimal(m["pennation_angle_at_optimal"])
        for option, value in MUSCLE_OPTIONS.items():
            getattr(muscle, "set_" + option)(value)
        for i, p in enumerate(m["path"]):
            add_path_point(model, muscle, i, p)
        path = muscle.updGeometryPath()
        for w in m["wraps"]:
            body = model.getBodySet().get(surface_body(description, w["surface"]))
            path.addPathWrap(body.getWrapObject(w["surface"]))
            path_wrap = path.updWrapSet().get(path.getWrapSet().getSize() - 1)
            path_wrap.set_range(0, int(w["range"][0]))
            path_wrap.set_range(1, int(w["range"][1]))
        model.addForce(muscle)


def surface_body(description, surface):
    for w in description["wrap_surfaces"]:
        if w["name"] == surface:
            return w["body"]
    raise ValueError(f"wrap surface {surface!r} is not defined")


def build_model(description):
    model = osim.Model()
    model.setName(description["name"])
    model.setGravity(vec3(description["gravity"]))
    add_bodies(model, description)
    add_joints(model, description)
    add_wrap_surfaces(model, description)
    add_muscles(model, description)
    model.finalizeConnections()
    return model


def muscles_of(model):
    return [osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get(i))
            for i in range(model.getMuscles().getSize())]


def coordinates_of(model):
    cs = model.getCoordinateSet()
    return [cs.get(i) for i in range(cs.getSize())]


# ---------------------------------------------------------------------------
# What OpenSim reports at a pose
# ---------------------------------------------------------------------------

def set_pose(model, state, q, qdot):
    for c in coordinates_of(model):
        c.setValue(state, q[c.getName()], False)
        c.setSpeedValue(state, qdot[c.getName()])
    model.realizeVelocity(state)


def body_transforms(model, state):
    result = {}
    bodies = model.getBodySet()
    for i in range(bodies.getSize()):
        transform = bodies.get(i).getTransformInGround(state)
        p, R = transform.p(), transform.R()
        result[bodies.get(i).getName()] = {
            "position": [p.get(k) for k in range(3)],
            "rotation": [[R.get(r, c) for c in range(3)] for r in range(3)]}
    return result


def current_path(muscle, state):
    """(name, class, location in ground, wrap object or None) of each point
    of the current path."""
    path = muscle.getGeometryPath().getCurrentPath(state)
    result = []
    for i in range(path.getSize()):
        point = path.get(i)
        wrap_point = osim.PathWrapPoint.safeDownCast(point)
        location = point.getLocationInGround(state)
        result.append((point.getName(), point.getConcreteClassName(),
                       [location.get(k) for k in range(3)],
                       None if wrap_point is None else wrap_point.getWrapObject().getName()))
    return result


def wrap_active(muscle, state):
    used = {wrap for _, _, _, wrap in current_path(muscle, state) if wrap is not None}
    wraps = muscle.getGeometryPath().getWrapSet()
    names = [wraps.get(i).getWrapObjectName() for i in range(wraps.getSize())]
    return {name: name in used for name in names}


def length_at(model, state, muscle, coordinate, value):
    coordinate.setValue(state, value, False)
    model.realizePosition(state)
    return muscle.getLength(state)


def pose_record(model, state, q, qdot):
    set_pose(model, state, q, qdot)
    record = {"q": q, "qdot": qdot, "bodies": body_transforms(model, state), "muscles": {}}
    for muscle in muscles_of(model):
        record["muscles"][muscle.getName()] = {
            "length": muscle.getLength(state),
            "lengthening_speed": muscle.getLengtheningSpeed(state),
            "moment_arm": {c.getName(): muscle.computeMomentArm(state, c)
                           for c in coordinates_of(model)},
            "wrap_active": wrap_active(muscle, state),
            "current_path": [{"name": name, "class": cls, "location_in_ground": p,
                              "wrap_object": wrap}
                             for name, cls, p, wrap in current_path(muscle, state)],
        }
    for muscle in muscles_of(model):
        differences = {}
        for c in coordinates_of(model):
            value = q[c.getName()]
            plus = length_at(model, state, muscle, c, value + DIFFERENCE_STEP)
            minus = length_at(model, state, muscle, c, value - DIFFERENCE_STEP)
            c.setValue(state, value, False)
            differences[c.getName()] = -(plus - minus) / (2.0 * DIFFERENCE_STEP)
        record["muscles"][muscle.getName()]["minus_dl_dq"] = differences
    set_pose(model, state, q, qdot)
    return record


def poses(model):
    """Grid of shoulder x elbow values; speeds vary deterministically per pose."""
    names = [c.getName() for c in coordinates_of(model)]
    result = []
    for i, shoulder in enumerate(SHOULDER_VALUES):
        for j, elbow in enumerate(ELBOW_VALUES):
            speeds = (math.sin(1.0 + 0.7 * i + 1.3 * j) * 2.0,
                      math.cos(0.5 + 1.1 * i - 0.6 * j) * 3.0)
            result.append((dict(zip(names, (shoulder, elbow))),
                           dict(zip(names, speeds))))
    return result


# ---------------------------------------------------------------------------
# Forward simulations
# ---------------------------------------------------------------------------

def controlled_model(description, excitations):
    model = build_model(description)
    controller = osim.PrescribedController()
    controller.setName("constant_excitations")
    for m in description["muscles"]:
        controller.addActuator(model.getMuscles().get(m["name"]))
        controller.prescribeControlForActuator(m["name"],
                                               osim.Constant(excitations[m["name"]]))
    model.addController(controller)
    return model


def simulate(description, excitations, accuracy=ACCURACY):
    model = controlled_model(description, excitations)
    state = model.initSystem()
    coordinates = coordinates_of(model)
    muscles = muscles_of(model)
    model.equilibrateMuscles(state)
    manager = osim.Manager(model)
    manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
    manager.setIntegratorAccuracy(accuracy)
    manager.initialize(state)
    steps = int(round(DURATION / SAMPLE_INTERVAL))
    record = {"t": [], "q": {c.getName(): [] for c in coordinates},
              "qdot": {c.getName(): [] for c in coordinates},
              "muscle_force": {m.getName(): [] for m in muscles},
              "length": {m.getName(): [] for m in muscles}}

    def sample(s):
        model.realizeDynamics(s)
        record["t"].append(s.getTime())
        for c in coordinates:
            record["q"][c.getName()].append(c.getValue(s))
            record["qdot"][c.getName()].append(c.getSpeedValue(s))
        for m in muscles:
            record["muscle_force"][m.getName()].append(m.getTendonForce(s))
            record["length"][m.getName()].append(m.getLength(s))

    sample(state)
    for k in range(1, steps + 1):
        state = manager.integrate(k * SAMPLE_INTERVAL)
        sample(state)
    return record


def simulations(description, names):
    result = {}
    defaults = {c["name"]: (c["default_value"], c["default_speed"])
                for j in description["joints"] for c in j["coordinates"]}
    for name, text, excitations in SIMULATIONS:
        run = simulate(description, excitations)
        tight = simulate(description, excitations, ACCURACY * 1e-3)
        error = max(abs(a - b) for n in names for a, b in zip(run["q"][n], tight["q"][n]))
        result[name] = {
            "description": text, "excitations": excitations,
            "initial_q": {n: defaults[n][0] for n in names},
            "initial_qdot": {n: defaults[n][1] for n in names},
            "integrator": "RungeKuttaMerson", "accuracy": ACCURACY,
            "q_error_estimate": error,
            **run}
        final = {n: round(run["q"][n][-1], 4) for n in names}
        span = {n: (round(min(run["q"][n]), 3), round(max(run["q"][n]), 3)) for n in names}
        print(f"simulation {name}: final q {final}, q ranges {span}, "
              f"max |force| {max(max(map(abs, f)) for f in run['muscle_force'].values()):.1f} N, "
              f"max |q - q(accuracy {ACCURACY * 1e-3:g})| {error:.1e} rad")
    return result


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------

FIELDS = {
    "model": "the arm description that was built (symmuscle/data/arm.json)",
    "coordinates": "coordinate names in OpenSim's CoordinateSet order",
    "poses[].q, qdot": "coordinate values (rad) and speeds (rad/s), set with "
                       "enforceConstraints false",
    "poses[].bodies": "position: body origin in ground (m); rotation: R_ground_body, rows",
    "poses[].muscles.length": "GeometryPath length (m)",
    "poses[].muscles.lengthening_speed": "GeometryPath lengthening speed at qdot (m/s)",
    "poses[].muscles.moment_arm": "Muscle.computeMomentArm per coordinate (m)",
    "poses[].muscles.minus_dl_dq": "-(L(q+h) - L(q-h))/(2h) of OpenSim's own length, "
                                   "h = central_difference_step (m); differs from "
                                   "moment_arm where the path wraps",
    "poses[].muscles.wrap_active": "per wrap object: its tangent points are in the current path",
    "poses[].muscles.current_path": "the points of the current path: name, OpenSim class, "
                                    "location in ground (m), wrap object (null if not a "
                                    "wrap tangent point)",
    "simulations": "forward simulations with OpenSim's Manager from the default pose: "
                   "t (s), q (rad), qdot (rad/s), muscle_force = tendon force (N), "
                   "length = path length (m), sampled every sample_interval; constant "
                   "excitations by a PrescribedController (Constant functions); "
                   "muscles as in header.muscle_options (rigid tendon, activation = "
                   "excitation, DGF has no minimum activation); initial state = "
                   "the coordinates' default values and speeds; q_error_estimate = "
                   "max |q - q of the same run at accuracy/1000| (rad)",
    "note": "computeMomentArm skips path segments whose two points are on one body, "
            "so for TRIlat (origin and MovingPathPoint both on the humerus) it differs "
            "from -dL/dq at the elbow by the rate of change of that segment's length "
            "(up to 6.8e-4 m without wrapping, 1.4e-3 m with). TRIlat's MovingPathPoint "
            "is clamped to the elbow's range, so at elbow 0 (the range minimum) "
            "minus_dl_dq is a central difference across the clamp (the mean of the "
            "one-sided slopes) while lengthening_speed uses the unclamped f'(q)",
}


def muscle_options(description):
    """Every property of one DGF muscle of the built model (after initSystem)."""
    model = build_model(description)
    model.initSystem()
    muscle = muscles_of(model)[0]
    result = {}
    for i in range(muscle.getNumProperties()):
        prop = muscle.getPropertyByIndex(i)
        if prop.getName() in ("path", "components", "max_isometric_force",
                              "optimal_fiber_length", "tendon_slack_length",
                              "pennation_angle_at_optimal"):
            continue
        text = prop.toString()
        if text in ("true", "false"):
            result[prop.getName()] = text == "true"
        else:
            try:
                result[prop.getName()] = float(text)
            except ValueError:
                result[prop.getName()] = text
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", nargs="?", default=DEFAULT_MODEL,
                        help=f"arm description (default {DEFAULT_MODEL})")
    parser.add_argument("--osim", default="tests/data/osim/arm.osim",
                        help="where to write the .osim file built")
    parser.add_argument("--out", default="tests/data/opensim_arm.json",
                        help="reference JSON to write")
    parser.add_argument("--no-simulate", action="store_true",
                        help="skip the forward simulations")
    args = parser.parse_args()
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    with open(args.model) as f:
        description = json.load(f)

    model = build_model(description)
    state = model.initSystem()
    os.makedirs(os.path.dirname(args.osim) or ".", exist_ok=True)
    model.printToXML(args.osim)
    print(f"wrote {args.osim}")
    names = [c.getName() for c in coordinates_of(model)]
    records = [pose_record(model, state, q, qdot) for q, qdot in poses(model)]
    for r in records:
        wrapped = [m for m, rec in r["muscles"].items() if any(rec["wrap_active"].values())]
        bra_points = [p["class"] for p in r["muscles"]["BRA"]["current_path"]]
        bra = "BRA via on " if "ConditionalPathPoint" in bra_points else "BRA via off"
        print(f"  q = {[round(v, 4) for v in r['q'].values()]}: {bra}, wraps: "
              f"{', '.join(wrapped) or 'none'}")

    output = {
        "header": provenance_header(
            SCRIPT, "The project's arm (symmuscle/data/arm.json) built with OpenSim: body "
            "poses, muscle path lengths, speeds and moment arms at poses over both "
            "coordinate ranges, and forward simulations.", FIELDS,
            muscle_class="DeGrooteFregly2016Muscle", muscle_options=muscle_options(description),
            central_difference_step=DIFFERENCE_STEP, sample_interval=SAMPLE_INTERVAL,
            osim_file=args.osim),
        "model": description,
        "coordinates": names,
        "poses": records,
    }
    if not args.no_simulate:
        output["simulations"] = simulations(description, names)
    with open(args.out, "w") as f:
        json.dump(output, f, indent=1, allow_nan=False)
        f.write("\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
