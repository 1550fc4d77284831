"""Build, with OpenSim's API, a small leg whose forces use what the model
import supports beyond the project's arm (tests/data/osim/arm.osim), and
record OpenSim's muscle paths at random poses: reference data for
tests/test_osim_forces_model.py.

Runs only inside OpenSim's own virtual environment (never with ``casadi`` in
the same process).  From the repository root::

    /work/osim-venv/bin/python tools/opensim_force_model.py
        [--osim tests/data/osim/forces.osim] [--out tests/data/opensim_forces.json]
        [--poses 20] [--seed 1]

The model: ``thigh`` on ground by a CustomJoint ``hip`` (rotation about z and
a translation along x, both functions of ``hip_flexion``: LinearFunction and
SimmSpline, so one coordinate drives two axes), ``shank`` on the thigh by a
PinJoint ``knee`` whose offset frames are rotated (body-fixed XYZ), bodies
with mass centres away from their origins.  Forces:

* ``vasti`` (Thelen2003Muscle): fixed points, a ConditionalPathPoint on the
  knee angle, a MovingPathPoint (SimmSpline x and y of the knee angle, a
  Constant z) on the shank's rotated offset frame, no wrapping;
* ``glute`` (Millard2012EquilibriumMuscle): over a WrapSphere on the thigh;
* ``gastroc`` (DeGrooteFregly2016Muscle): over a WrapEllipsoid on the shank
  (quadrant -x), a PathWrap range [1 2] (the segment from the thigh);
* ``hams`` (Millard2012EquilibriumMuscle): over a WrapCylinder on the thigh
  (quadrant x);
* ``knee_reserve``: CoordinateActuator on the knee (optimal force 150, controls
  in [-3, 2]);
* ``knee_limit``: CoordinateLimitForce and ``heel_contact``: HuntCrossleyForce
  (with a ContactHalfSpace and ContactSphere): forces the import lists as not
  supported.

Output (JSON): as tools/opensim_model_paths.py (header, coordinates,
independent, couplers, poses with lengths, lengthening speeds,
computeMomentArm, -dL/dq and wrap status per muscle), plus ``forces``: the
ForceSet's names and classes.
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import opensim as osim

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from opensim_model_paths import (FIELDS, DIFFERENCE_STEP, couplers_of,  # noqa: E402
                                 coordinates_of, pose_record, random_poses)
from opensim_provenance import provenance_header  # noqa: E402

SCRIPT = "tools/opensim_force_model.py"


def vec3(*values):
    return osim.Vec3(*[float(v) for v in values])


def spline(x, y):
    function = osim.SimmSpline()
    for a, b in zip(x, y):
        function.addPoint(float(a), float(b))
    return function


def add_bodies(model):
    thigh = osim.Body("thigh", 7.0, vec3(0.01, -0.17, 0.005), osim.Inertia(0.1, 0.02, 0.1))
    shank = osim.Body("shank", 3.2, vec3(-0.005, -0.18, 0.0), osim.Inertia(0.04, 0.005, 0.04))
    model.addBody(thigh)
    model.addBody(shank)
    return thigh, shank


def add_joints(model, thigh, shank):
    transform = osim.SpatialTransform()
    for index, axis in enumerate([(1, 0, 0), (0, 1, 0), (0, 0, 1)] * 2):
        transform.updTransformAxis(index).setAxis(vec3(*axis))
        transform.updTransformAxis(index).set_function(osim.Constant(0.0))
    flexion = transform.updTransformAxis(2)            # rotation3
    flexion.setCoordinateNames(osim.ArrayStr("hip_flexion", 1))
    flexion.setAxis(vec3(0, 0, 1))
    flexion.set_function(osim.LinearFunction(1.0, 0.0))
    slide = transform.updTransformAxis(3)               # translation1
    slide.setCoordinateNames(osim.ArrayStr("hip_flexion", 1))
    slide.setAxis(vec3(1, 0, 0))
    slide.set_function(spline([-1.0, -0.3, 0.4, 1.2, 2.0], [-0.004, 0.001, 0.003, 0.0, -0.002]))
    hip = osim.CustomJoint("hip", model.getGround(), vec3(0, 1.0, 0), vec3(0, 0, 0),
                           thigh, vec3(0, 0.02, 0), vec3(0, 0, 0), transform)
    model.addJoint(hip)
    knee = osim.PinJoint("knee", thigh, vec3(0.0, -0.4, 0.0), vec3(0.05, -0.1, 0.0),
                         shank, vec3(0.0, 0.01, 0.0), vec3(0.05, -0.1, 0.0))
    coordinate = knee.updCoordinate()
    coordinate.setName("knee_angle")
    coordinate.setRangeMin(-2.0)
    coordinate.setRangeMax(0.1)
    model.addJoint(knee)
    return hip, knee


def add_wraps(thigh, shank):
    sphere = osim.WrapSphere()
    sphere.setName("hip_ball")
    sphere.set_radius(0.05)
    sphere.set_translation(vec3(0.0, -0.02, 0.0))
    thigh.addWrapObject(sphere)
    cylinder = osim.WrapCylinder()
    cylinder.setName("femur_cyl")
    cylinder.set_radius(0.03)
    cylinder.set_length(0.2)
    cylinder.set_translation(vec3(0.0, -0.38, 0.0))
    cylinder.set_xyz_body_rotation(vec3(0.0, 0.0, 0.2))
    cylinder.set_quadrant("x")
    thigh.addWrapObject(cylinder)
    ellipsoid = osim.WrapEllipsoid()
    ellipsoid.setName("calf_egg")
    ellipsoid.set_dimensions(vec3(0.035, 0.08, 0.05))
    ellipsoid.set_translation(vec3(-0.025, -0.03, 0.0))
    ellipsoid.set_xyz_body_rotation(vec3(0.1, 0.0, -0.2))
    ellipsoid.set_quadrant("-x")
    shank.addWrapObject(ellipsoid)


def add_wrap(muscle, body, name, start=-1, end=-1):
    path = muscle.updGeometryPath()
    path.addPathWrap(body.getWrapObject(name))
    wrap = path.updWrapSet().get(path.getWrapSet().getSize() - 1)
    wrap.set_range(0, start)
    wrap.set_range(1, end)


def add_muscles(model, thigh, shank, knee):
    knee_angle = knee.getCoordinate()
    shank_offset = knee.getChildFrame()                # rotated offset frame on the shank

    vasti = osim.Thelen2003Muscle("vasti", 3000.0, 0.09, 0.2, 0.05)
    vasti.addNewPathPoint("origin", thigh, vec3(0.03, -0.2, 0.01))
    conditional = osim.ConditionalPathPoint()
    conditional.setName("via")
    conditional.setParentFrame(thigh)
    conditional.set_location(vec3(0.04, -0.38, 0.0))
    conditional.set_range(0, -2.0)
    conditional.set_range(1, -0.8)
    conditional.connectSocket_coordinate(knee_angle)
    vasti.updGeometryPath().updPathPointSet().adoptAndAppend(conditional)
    moving = osim.MovingPathPoint()
    moving.setName("patella")
    moving.setParentFrame(shank_offset)
    moving.set_x_location(spline([-2.0, -1.2, -0.5, 0.1], [0.02, 0.035, 0.045, 0.05]))
    moving.set_y_location(spline([-2.0, -1.0, 0.1], [0.01, 0.02, 0.015]))
    moving.set_z_location(osim.Constant(0.003))
    for axis in "xyz":
        moving.getSocket(f"{axis}_coordinate").connect(knee_angle)
    vasti.updGeometryPath().updPathPointSet().adoptAndAppend(moving)
    vasti.addNewPathPoint("insertion", shank, vec3(0.035, -0.06, 0.0))
    model.addForce(vasti)

    glute = osim.Millard2012EquilibriumMuscle("glute", 1500.0, 0.14, 0.12, 0.0)
    add_wrapped_muscle(model, glute, [("origin", model.getGround(), (-0.08, 1.05, 0.0)),
                                      ("insertion", thigh, (-0.01, -0.12, 0.0))],
                       thigh, "hip_ball")
    gastroc = osim.DeGrooteFregly2016Muscle()
    gastroc.setName("gastroc")
    gastroc.set_max_isometric_force(1600.0)
    gastroc.set_optimal_fiber_length(0.06)
    gastroc.set_tendon_slack_length(0.38)
    add_wrapped_muscle(model, gastroc, [("origin", thigh, (-0.02, -0.33, 0.0)),
                                        ("belly", shank, (-0.06, -0.25, 0.0)),
                                        ("heel", shank, (-0.045, -0.4, 0.0))],
                       shank, "calf_egg", 1, 2)
    hams = osim.Millard2012EquilibriumMuscle("hams", 2000.0, 0.1, 0.3, 0.1)
    add_wrapped_muscle(model, hams, [("origin", model.getGround(), (-0.07, 0.98, 0.0)),
                                     ("insertion", shank, (-0.03, -0.05, 0.0))],
                       thigh, "femur_cyl")


def add_wrapped_muscle(model, muscle, points, body, wrap, start=-1, end=-1):
    """Fixed path points (name, frame, location), one PathWrap over ``body``'s
    wrap object ``wrap``; the muscle is added to the model."""
    for name, frame, location in points:
        muscle.addNewPathPoint(name, frame, vec3(*location))
    add_wrap(muscle, body, wrap, start, end)
    model.addForce(muscle)


def add_other_forces(model, shank, knee):
    reserve = osim.CoordinateActuator("knee_angle")
    reserve.setName("knee_reserve")
    reserve.setOptimalForce(150.0)
    reserve.setMinControl(-3.0)
    reserve.setMaxControl(2.0)
    model.addForce(reserve)
    limit = osim.CoordinateLimitForce("knee_angle", 5.0, 20.0, -110.0, 20.0, 0.1, 2.0)
    limit.setName("knee_limit")
    model.addForce(limit)
    floor = osim.ContactHalfSpace(vec3(0, 0, 0), vec3(0, 0, -0.5 * math.pi),
                                  model.getGround(), "floor")
    heel = osim.ContactSphere(0.02, vec3(0, -0.42, 0), shank, "heel")
    model.addContactGeometry(floor)
    model.addContactGeometry(heel)
    contact = osim.HuntCrossleyForce()
    contact.setName("heel_contact")
    contact.addGeometry("floor")
    contact.addGeometry("heel")
    contact.setStiffness(1e6)
    contact.setDissipation(1.0)
    model.addForce(contact)


def build_model():
    model = osim.Model()
    model.setName("forces_leg")
    model.setGravity(vec3(0, -9.80665, 0))
    thigh, shank = add_bodies(model)
    _, knee = add_joints(model, thigh, shank)
    add_wraps(thigh, shank)
    add_muscles(model, thigh, shank, knee)
    add_other_forces(model, shank, knee)
    model.finalizeConnections()
    hip_flexion = model.updCoordinateSet().get("hip_flexion")
    hip_flexion.setRangeMin(-1.0)
    hip_flexion.setRangeMax(2.0)
    return model


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--osim", default="tests/data/osim/forces.osim",
                        help="where to write the .osim file built")
    parser.add_argument("--out", default="tests/data/opensim_forces.json",
                        help="reference JSON to write")
    parser.add_argument("--poses", type=int, default=20, help="random poses (20)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (1)")
    args = parser.parse_args()
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    model = build_model()
    model.initSystem()
    os.makedirs(os.path.dirname(args.osim) or ".", exist_ok=True)
    model.printToXML(args.osim)
    # the reference is computed from the file as written, read back
    model = osim.Model(args.osim)
    state = model.initSystem()
    couplers = couplers_of(model)
    independent = [c.getName() for c in coordinates_of(model) if not c.getDefaultLocked()]
    rng = np.random.default_rng(args.seed)
    records = [pose_record(model, state, q, qdot, independent, couplers)
               for q, qdot in random_poses(model, args.poses, rng, independent, couplers)]
    forces = model.getForceSet()
    output = {
        "header": provenance_header(
            SCRIPT, "A small leg built with OpenSim's API (CustomJoint with a spline, "
            "rotated offset frames, conditional and moving path points, sphere, "
            "ellipsoid and cylinder wraps, a CoordinateActuator, a limit force and a "
            "contact force): OpenSim's muscle paths at random poses.", FIELDS,
            central_difference_step=DIFFERENCE_STEP, seed=args.seed, osim_file=args.osim),
        "forces": {forces.get(i).getName(): forces.get(i).getConcreteClassName()
                   for i in range(forces.getSize())},
        "coordinates": [c.getName() for c in coordinates_of(model)],
        "independent": independent,
        "couplers": {},
        "poses": records,
    }
    for record in records:
        wrapped = [m for m, e in record["muscles"].items() if any(e["wrap_active"].values())]
        print(f"  q = {[round(v, 3) for v in record['q'].values()]}: wraps "
              f"{', '.join(wrapped) or 'none'}")
    with open(args.out, "w") as f:
        json.dump(output, f, indent=1, allow_nan=False)
        f.write("\n")
    print(f"wrote {args.osim} and {args.out}")


if __name__ == "__main__":
    main()
