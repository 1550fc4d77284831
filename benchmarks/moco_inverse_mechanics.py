"""OpenSim's mechanics of squatToStand_3dof9musc.osim along a motion, for
``bench_moco_inverse.py`` to tell model differences from solver ones:
at each time, every muscle's path length, lengthening speed and moment arms
about the given coordinates (``GeometryPath``, the patella coordinate
``knee_angle_r_beta`` following the knee as its coupler constraint says), and
the inverse dynamics of the skeleton without forces (``InverseDynamicsSolver``;
the patella's generalized force folded into the knee's through the coupler,
beta = -knee).

Runs only in OpenSim's own virtual environment::

    /work/opensim-venv/bin/python benchmarks/moco_inverse_mechanics.py MODEL IN.json OUT.json

``IN.json``: ``{"times": [...], "coordinates": [...], "q": [[...]], "qdot":
[[...]], "qddot": [[...]]}`` (times x coordinates).
"""

import argparse
import json

import opensim as osim

PATELLA = "knee_angle_r_beta"
KNEE = "knee_angle_r"


def set_motion(model, state, names, q, qdot):
    coordinates = model.getCoordinateSet()
    for name, value, speed in zip(names, q, qdot):
        coordinates.get(name).setValue(state, value, False)
        coordinates.get(name).setSpeedValue(state, speed)
        if name == KNEE:
            coordinates.get(PATELLA).setValue(state, -value, False)
            coordinates.get(PATELLA).setSpeedValue(state, -speed)
    model.realizeVelocity(state)


def mobility_order(model, state):
    """The coordinates' names in the order of the system's generalized speeds."""
    coordinates = model.getCoordinateSet()
    for i in range(coordinates.getSize()):
        coordinates.get(i).setSpeedValue(state, float(i + 1))
    u = state.getU()
    by_value = {round(u.get(j)): j for j in range(u.size())}
    order = [None] * u.size()
    for i in range(coordinates.getSize()):
        order[by_value[i + 1]] = coordinates.get(i).getName()
    return order


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("motion")
    parser.add_argument("out")
    args = parser.parse_args()
    with open(args.motion) as f:
        motion = json.load(f)
    names = motion["coordinates"]
    model = osim.Model(args.model)
    state = model.initSystem()
    skeleton = osim.Model(args.model)
    skeleton.updForceSet().clearAndDestroy()
    skeleton_state = skeleton.initSystem()
    solver = osim.InverseDynamicsSolver(skeleton)
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    order = mobility_order(skeleton, skeleton_state)
    out = {"muscles": [m.getName() for m in muscles], "coordinates": names,
           "lengths": [], "speeds": [], "moment_arms": [], "required": []}
    for t, q, qdot, qddot in zip(motion["times"], motion["q"], motion["qdot"], motion["qddot"]):
        set_motion(model, state, names, q, qdot)
        out["lengths"].append([m.getLength(state) for m in muscles])
        out["speeds"].append([m.getLengtheningSpeed(state) for m in muscles])
        out["moment_arms"].append([[m.getGeometryPath().computeMomentArm(
            state, model.getCoordinateSet().get(c)) for m in muscles] for c in names])
        set_motion(skeleton, skeleton_state, names, q, qdot)
        udot = osim.Vector(len(order), 0.0)
        for i, name in enumerate(order):
            if name in names:
                udot.set(i, qddot[names.index(name)])
            elif name == PATELLA:
                udot.set(i, -qddot[names.index(KNEE)])
        forces = solver.solve(skeleton_state, udot)
        by_name = {name: forces.get(i) for i, name in enumerate(order)}
        out["required"].append([by_name[c] - (by_name[PATELLA] if c == KNEE else 0.0)
                                for c in names])
    with open(args.out, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
