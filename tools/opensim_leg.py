"""Build a test skeleton with the OpenSim API, save it, and write what OpenSim
computes for it: reference data for ``read_osim_model``.

Runs only in OpenSim's own virtual environment. From the repository root::

    /work/opensim-venv/bin/python tools/opensim_leg.py --out tests/data

Writes ``tests/data/osim/leg_skeleton.osim`` and
``tests/data/opensim_leg_skeleton.json``.  The model (gravity -y, no forces):

* ``pelvis`` on a SliderJoint along ground x; ``femur`` on a GimbalJoint hip whose
  pelvis frame is a PhysicalOffsetFrame on another one (a chain) and whose
  femur frame's parent is written as the relative path ``../../../bodyset/femur``;
* ``tibia`` on a CustomJoint knee: rotation about z by ``knee_angle`` and
  SimmSpline translations along x and y of ``knee_angle`` (knots -1..2: the
  simulation stays inside the knots, where the splines are smooth; poses
  also extrapolate), an oblique constant rotation axis;
* ``patella`` on a CustomJoint of ``patella_beta`` (rotation, spline
  translation), coupled by a CoordinateCouplerConstraint
  ``patella_beta = 1.2 * SimmSpline(knee_angle)``;
* ``foot`` on a PinJoint ankle with rotated offset frames; ``toes`` welded to it;
  a massless ``plate`` welded to the tibia;
* ``tail`` on a BallJoint of the pelvis; ``float`` on a FreeJoint from ground;
* a tree rooted at a welded foot: ``heel`` welded to ground, ``shank`` on a
  PinJoint whose OpenSim parent is ``shank`` and child ``heel`` (so the child
  is nearer to ground and the joint is used reversed), ``block`` on a
  PlanarJoint of the shank, ``arm`` on a UniversalJoint of the block;
* markers on tibia, foot, toes, plate and arm, on ground and on the pelvis
  slider's offset frame on ground (fixed in ground, away from its origin).

Every body has a mass centre off its origin and an inertia with products.
The reference holds, for 20 poses (pose 0 the defaults; random values in
[-1.6, 1.6] rad or [-0.2, 0.2] m, ``enforceConstraints=false`` with the coupled
coordinate set consistent), every body's origin and rotation in ground and
every marker's location; and a forward simulation (Manager,
RungeKuttaMerson, accuracy 1e-9, no forces but gravity) of 0.5 s from a
start pose with the coordinate values sampled every 0.05 s.
"""

import argparse
import json
import os

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_leg.py"
GRAVITY = (0.0, -9.80665, 0.0)
KNEE_X = [-1.0, -0.3, 0.4, 1.2, 2.0]
KNEE_TX = [-0.003, 0.0, 0.004, 0.0072, 0.006]
KNEE_TY = [0.002, 0.0, -0.003, -0.0085, -0.011]
BETA_OF_KNEE = ([-1.2, -0.2, 0.7, 1.4, 2.1], [-0.4, -0.05, 0.45, 0.8, 1.0])   # coupler spline
PATELLA_X = [-1.0, -0.3, 0.5, 1.0, 1.5]
COUPLER_SCALE = 1.2
START = {"pelvis_tx": 0.02, "hip_rx": 0.2, "hip_ry": -0.1, "hip_rz": 0.6, "knee_angle": 0.7,
         "ankle_angle": -0.2, "tail_rx": 0.3, "tail_ry": 0.2, "tail_rz": -0.4,
         "shank_angle": 0.4, "block_rz": 0.3, "block_tx": 0.05, "block_ty": -0.02,
         "arm_rx": 0.5, "arm_ry": -0.3, "float_rx": 0.2, "float_ry": 0.1, "float_rz": 0.3,
         "float_tx": 0.5, "float_ty": 1.5, "float_tz": 0.2}


def body(model, name, mass, com, inertia):
    b = osim.Body(name, mass, osim.Vec3(*com), osim.Inertia(*inertia))
    model.addBody(b)
    return b


def spline(x, y):
    f = osim.SimmSpline()
    for xi, yi in zip(x, y):
        f.addPoint(xi, yi)
    return f


def vec(values):
    return osim.Vec3(*values)


SLOTS = ("rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3")


def set_axis(transform, slot, names, axis, function):
    a = transform.updTransformAxis(SLOTS.index(slot))
    coordinates = osim.ArrayStr()
    for name in names:
        coordinates.append(name)
    a.setCoordinateNames(coordinates)
    a.setAxis(vec(axis))
    a.set_function(function)    # a copy (setFunction would adopt a Python-owned object)


def custom_joint(name, parent, p_loc, p_ori, child, c_loc, c_ori, axes):
    transform = osim.SpatialTransform()
    for slot, names, axis, function in axes:
        set_axis(transform, slot, names, axis, function)
    return osim.CustomJoint(name, parent, vec(p_loc), vec(p_ori), child, vec(c_loc), vec(c_ori),
                            transform)


def build():
    model = osim.Model()
    model.setName("leg_skeleton")
    model.setGravity(vec(GRAVITY))
    ground = model.getGround()
    pelvis = body(model, "pelvis", 10.0, (0.02, 0.05, 0.01), (0.1, 0.09, 0.08, 0.01, -0.005, 0.003))
    femur = body(model, "femur", 7.0, (0.0, -0.17, 0.005), (0.11, 0.02, 0.1, 0.004, 0.001, -0.002))
    tibia = body(model, "tibia", 3.0, (0.01, -0.18, 0.0), (0.04, 0.004, 0.04, 0.001, 0.0, 0.0005))
    patella = body(model, "patella", 0.1, (0.002, 0.01, 0.0), (1e-4, 1e-4, 1e-4, 1e-5, 0, 0))
    foot = body(model, "foot", 1.2, (0.05, 0.01, 0.0), (0.002, 0.005, 0.005, 0.0003, 0, 0.0001))
    toes = body(model, "toes", 0.2, (0.02, 0.0, 0.0), (2e-4, 3e-4, 3e-4, 0, 1e-5, 0))
    tail = body(model, "tail", 0.5, (-0.1, 0.02, 0.0), (0.001, 0.004, 0.004, 0.0002, 0, 0))
    floater = body(model, "float", 0.8, (0.01, 0.02, -0.01), (0.003, 0.002, 0.004, 0.0001,
                                                               0.0002, -0.0001))
    heel = body(model, "heel", 1.0, (0.03, 0.0, 0.0), (0.003, 0.004, 0.004, 0, 0, 0.0002))
    shank = body(model, "shank", 2.5, (0.0, 0.2, 0.01), (0.03, 0.003, 0.03, 0.001, 0, 0))
    block = body(model, "block", 0.7, (0.01, 0.0, 0.02), (0.001, 0.001, 0.001, 0.0001, 0, 0))
    arm = body(model, "arm", 0.9, (0.15, 0.0, 0.0), (0.001, 0.01, 0.01, 0.0, 0.0003, 0))
    plate = body(model, "plate", 0.0, (0.0, 0.0, 0.0), (0, 0, 0, 0, 0, 0))     # massless

    # the pelvis slides along ground x (the swinging leg pushes it)
    pelvis_slider = osim.SliderJoint("pelvis_slider", ground, vec((0, 1.0, 0)), vec((0, 0, 0)),
                                     pelvis, vec((0.0, -0.05, 0.0)), vec((0, 0, 0)))
    pelvis_slider.upd_coordinates(0).setName("pelvis_tx")
    model.addJoint(pelvis_slider)

    # the hip: its pelvis frame is an offset frame on an offset frame of the pelvis
    hip_base = osim.PhysicalOffsetFrame("hip_base", pelvis,
                                        osim.Transform(osim.Rotation(0.3, vec((0, 0, 1))),
                                                       vec((-0.07, -0.08, 0.08))))
    pelvis.addComponent(hip_base)
    hip = osim.GimbalJoint("hip", hip_base, vec((0.01, 0.0, 0.0)), vec((0.0, 0.0, -0.3)), femur,
                           vec((0.0, 0.02, 0.0)), vec((0.1, 0.0, 0.0)))
    for k, name in enumerate(("hip_rx", "hip_ry", "hip_rz")):
        hip.upd_coordinates(k).setName(name)
    model.addJoint(hip)

    knee = custom_joint("knee", femur, (0.0, -0.4, 0.0), (0, 0, 0), tibia, (0.0, 0.0, 0.0),
                        (0, 0, 0), [
                            ("rotation1", ["knee_angle"], (0, 0, 1), osim.LinearFunction(-1, 0)),
                            ("rotation2", [], (0.3, 1, 0.2), osim.Constant(0.05)),
                            ("rotation3", [], (1, 0, 0), osim.Constant(0)),
                            ("translation1", ["knee_angle"], (1, 0, 0), spline(KNEE_X, KNEE_TX)),
                            ("translation2", ["knee_angle"], (0, 1, 0), spline(KNEE_X, KNEE_TY)),
                            ("translation3", [], (0, 0, 1), osim.Constant(0.002))])
    model.addJoint(knee)

    patellar = custom_joint("patellar", femur, (0.04, -0.38, 0.0), (0, 0, 0), patella,
                            (0, 0, 0), (0, 0, 0), [
                                ("rotation1", ["patella_beta"], (0, 0, 1),
                                 osim.LinearFunction(1.0, 0.0)),
                                ("rotation2", [], (1, 0, 0), osim.Constant(0)),
                                ("rotation3", [], (0, 1, 0), osim.Constant(0)),
                                ("translation1", ["patella_beta"], (1, 0, 0),
                                 spline(PATELLA_X, [-0.01, -0.004, 0.01, 0.015, 0.016])),
                                ("translation2", ["patella_beta"], (0, 1, 0),
                                 spline(PATELLA_X, [0.01, 0.003, -0.01, -0.025, -0.03])),
                                ("translation3", [], (0, 0, 1), osim.Constant(0))])
    model.addJoint(patellar)

    ankle = osim.PinJoint("ankle", tibia, vec((0.0, -0.42, 0.0)), vec((0.2, -0.1, 0.05)), foot,
                          vec((-0.04, 0.03, 0.0)), vec((0.2, -0.1, 0.05)))
    ankle.upd_coordinates(0).setName("ankle_angle")
    model.addJoint(ankle)
    model.addJoint(osim.WeldJoint("plate_weld", tibia, vec((0.02, -0.1, 0.03)), vec((0.1, 0, 0)),
                                  plate, vec((0.01, 0, 0)), vec((0, 0, 0.2))))
    model.addJoint(osim.WeldJoint("mtp", foot, vec((0.15, -0.02, 0.0)), vec((0, 0.1, 0)), toes,
                                  vec((0, 0, 0)), vec((0, 0, 0))))

    ball = osim.BallJoint("tail_ball", pelvis, vec((-0.12, 0.0, 0.0)), vec((0, 0, 0.2)), tail,
                          vec((0.05, 0.0, 0.0)), vec((0, 0, 0)))
    for k, name in enumerate(("tail_rx", "tail_ry", "tail_rz")):
        ball.upd_coordinates(k).setName(name)
    model.addJoint(ball)

    free = osim.FreeJoint("float_free", ground, vec((0.0, 0.0, 0.5)), vec((0, 0, 0)), floater,
                          vec((0, 0, 0)), vec((0.1, 0.2, 0.3)))
    for k, name in enumerate(("float_rx", "float_ry", "float_rz", "float_tx", "float_ty",
                              "float_tz")):
        free.upd_coordinates(k).setName(name)
    model.addJoint(free)

    # a tree rooted at a foot welded to ground
    model.addJoint(osim.WeldJoint("heel_weld", ground, vec((1.0, 0.05, -0.5)), vec((0, 0.4, 0)),
                                  heel, vec((0, 0, 0)), vec((0, 0, 0))))
    shank_pin = osim.PinJoint("shank_pin", shank, vec((0.0, 0.0, 0.0)), vec((0.0, 0.0, 0.1)),
                              heel, vec((0.05, 0.06, 0.0)), vec((0.0, 0.0, 0.1)))
    shank_pin.upd_coordinates(0).setName("shank_angle")
    model.addJoint(shank_pin)
    planar = osim.PlanarJoint("block_planar", shank, vec((0.0, 0.35, 0.0)), vec((0, 0, 0.5)),
                              block, vec((0, 0, 0)), vec((0, 0, 0)))
    for k, name in enumerate(("block_rz", "block_tx", "block_ty")):
        planar.upd_coordinates(k).setName(name)
    model.addJoint(planar)
    universal = osim.UniversalJoint("arm_universal", block, vec((0.02, 0.0, 0.0)),
                                    vec((0, 0.3, 0)), arm, vec((-0.1, 0.0, 0.0)),
                                    vec((0, 0, 0)))
    for k, name in enumerate(("arm_rx", "arm_ry")):
        universal.upd_coordinates(k).setName(name)
    model.addJoint(universal)

    coupler = osim.CoordinateCouplerConstraint()
    coupler.setName("patella_coupler")
    independent = osim.ArrayStr()
    independent.append("knee_angle")
    coupler.setIndependentCoordinateNames(independent)
    coupler.setDependentCoordinateName("patella_beta")
    function = spline(*BETA_OF_KNEE)
    function.thisown = False                # setFunction adopts it
    coupler.setFunction(function)
    osim.PropertyHelper.setValueDouble(COUPLER_SCALE, coupler.getPropertyByName("scale_factor"))
    model.addConstraint(coupler)

    for name, frame, location in (("knee_marker", tibia, (0.03, -0.05, 0.02)),
                                  ("heel_marker", foot, (-0.05, 0.0, 0.01)),
                                  ("toe_marker", toes, (0.04, 0.0, -0.01)),
                                  ("plate_marker", plate, (0.01, 0.02, 0.03)),
                                  ("hand_marker", arm, (0.3, 0.01, 0.0)),
                                  ("ground_marker", ground, (0.2, 0.0, -0.1)),
                                  ("slider_marker", pelvis_slider.getParentFrame(),
                                   (0.05, -0.02, 0.01))):
        model.addMarker(osim.Marker(name, frame, vec(location)))
    model.finalizeConnections()
    knee_angle = model.updCoordinateSet().get("knee_angle")   # CustomJoint coordinates exist now
    knee_angle.setRangeMin(-0.5)
    knee_angle.setRangeMax(2.0)
    knee_angle.setDefaultValue(0.3)
    return model


def relative_socket(path):
    """Write the femur frame's parent of the hip as a relative path (a frame
    resolves it from itself: ../../../ is the model)."""
    with open(path) as stream:
        text = stream.read()
    start = text.index('<PhysicalOffsetFrame name="femur_offset">')
    old = "<socket_parent>/bodyset/femur</socket_parent>"
    at = text.index(old, start)
    text = text[:at] + "<socket_parent>../../../bodyset/femur</socket_parent>" + \
        text[at + len(old):]
    with open(path, "w") as stream:
        stream.write(text)


def couple(model, state):
    coordinates = model.getCoordinateSet()
    knee = coordinates.get("knee_angle").getValue(state)
    function = spline(*BETA_OF_KNEE)
    coordinates.get("patella_beta").setValue(
        state, COUPLER_SCALE * function.calcValue(osim.Vector(1, knee)), False)


def pose(model, state):
    model.realizePosition(state)
    coordinates = model.getCoordinateSet()
    record = {"coordinates": {coordinates.get(k).getName(): coordinates.get(k).getValue(state)
                              for k in range(coordinates.getSize())}, "bodies": {},
              "markers": {}}
    for k in range(model.getBodySet().getSize()):
        b = model.getBodySet().get(k)
        X = b.getTransformInGround(state)
        R = X.R().asMat33()
        record["bodies"][b.getName()] = {"origin": [X.p().get(i) for i in range(3)],
                                         "rotation": [[R.get(i, j) for j in range(3)]
                                                      for i in range(3)]}
    for k in range(model.getMarkerSet().getSize()):
        m = model.getMarkerSet().get(k)
        p = m.getLocationInGround(state)
        record["markers"][m.getName()] = [p.get(i) for i in range(3)]
    return record


def random_poses(model, count, rng):
    state = model.initSystem()
    poses = [pose(model, state)]
    coordinates = model.getCoordinateSet()
    for _ in range(count - 1):
        for k in range(coordinates.getSize()):
            c = coordinates.get(k)
            if c.getName() == "patella_beta":
                continue
            spread = 0.2 if c.getMotionType() == 2 else 1.6     # 2: translational
            c.setValue(state, float(rng.uniform(-spread, spread)), False)
        couple(model, state)
        poses.append(pose(model, state))
    return poses


def simulation(model, t_final=0.5, step=0.05):
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    for name, value in START.items():
        coordinates.get(name).setValue(state, value, False)
    couple(model, state)
    model.realizePosition(state)
    manager = osim.Manager(model)
    manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
    manager.setIntegratorAccuracy(1e-9)
    manager.initialize(state)
    samples = []
    for k in range(int(round(t_final / step)) + 1):
        t = k * step
        if k:
            state = manager.integrate(t)
        samples.append({"t": t, "coordinates": {
            coordinates.get(i).getName(): coordinates.get(i).getValue(state)
            for i in range(coordinates.getSize())}})
    return {"start": START, "integrator": "RungeKuttaMerson", "accuracy": 1e-9,
            "samples": samples}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="tests/data")
    parser.add_argument("--poses", type=int, default=20)
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    path = os.path.join(args.out, "osim", "leg_skeleton.osim")
    build().printToXML(path)
    relative_socket(path)
    model = osim.Model(path)                # the references come from the file as saved
    out = provenance_header(
        SCRIPT, "body poses, marker locations and a gravity-only forward simulation of "
        "tests/data/osim/leg_skeleton.osim in OpenSim",
        {"poses[].coordinates": "coordinate values (coupler satisfied)",
         "poses[].bodies.NAME.origin": "body origin in ground (m)",
         "poses[].bodies.NAME.rotation": "body rotation in ground (rows)",
         "poses[].markers.NAME": "marker location in ground (m)",
         "simulation.samples[]": "coordinate values every 0.05 s of a 0.5 s simulation"},
        seed=args.seed, gravity=list(GRAVITY))
    out["poses"] = random_poses(model, args.poses, np.random.default_rng(args.seed))
    out["simulation"] = simulation(osim.Model(path))
    with open(os.path.join(args.out, "opensim_leg_skeleton.json"), "w") as stream:
        json.dump(out, stream, indent=1)


if __name__ == "__main__":
    main()
