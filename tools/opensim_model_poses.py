"""Body and marker poses of an OpenSim model at random coordinate values, as
reference data for symmuscle's whole-model importer (``read_osim_model``).

Runs only in OpenSim's own virtual environment (its Python package bundles its
own CasADi)::

    /work/opensim-venv/bin/python tools/opensim_model_poses.py MODEL.osim OUT.json [--poses 20]

Each pose sets every unlocked coordinate to a uniform random value in its
range (every other pose up to 0.3 beyond either end; infinite ranges are read
as [-1, 1]) with ``enforceConstraints=false``; the dependent coordinate of
each CoordinateCouplerConstraint is then set to ``scale_factor *
f(independent)`` so the pose satisfies the coupler.  Written per pose: the
coordinate values, every body's origin and rotation in ground
(``getTransformInGround``; rotation rows), and every marker's location in
ground.  Pose 0 is the model's default pose.
"""

import argparse
import json

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_model_poses.py"
BEYOND = 0.3


def couplers(model):
    out = []
    for k in range(model.getConstraintSet().getSize()):
        constraint = model.getConstraintSet().get(k)
        coupler = osim.CoordinateCouplerConstraint.safeDownCast(constraint)
        if coupler is None or not coupler.get_isEnforced():
            continue
        names = coupler.getIndependentCoordinateNames()
        out.append(([names.get(i) for i in range(names.getSize())],
                    coupler.getDependentCoordinateName(), coupler.getFunction(),
                    osim.PropertyHelper.getValueDouble(
                        coupler.getPropertyByName("scale_factor"))))
    return out


def random_values(model, rng, beyond):
    values = {}
    coordinates = model.getCoordinateSet()
    for k in range(coordinates.getSize()):
        c = coordinates.get(k)
        if c.get_locked(0):
            continue
        low, high = c.getRangeMin(), c.getRangeMax()
        if not (np.isfinite(low) and np.isfinite(high)) or high - low > 100:
            low, high = -1.0, 1.0
        margin = BEYOND if beyond else 0.0
        values[c.getName()] = float(rng.uniform(low - margin, high + margin))
    return values


def pose(model, state, values, coupled):
    coordinates = model.getCoordinateSet()
    for name, value in values.items():
        coordinates.get(name).setValue(state, value, False)
    for independent, dependent, function, scale in coupled:
        argument = osim.Vector(len(independent), 0.0)
        for i, name in enumerate(independent):
            argument.set(i, coordinates.get(name).getValue(state))
        coordinates.get(dependent).setValue(state, scale * function.calcValue(argument), False)
    model.realizePosition(state)
    record = {"coordinates": {coordinates.get(k).getName(): coordinates.get(k).getValue(state)
                              for k in range(coordinates.getSize())},
              "bodies": {}, "markers": {}}
    bodies = model.getBodySet()
    for k in range(bodies.getSize()):
        X = bodies.get(k).getTransformInGround(state)
        R = X.R().asMat33()
        record["bodies"][bodies.get(k).getName()] = {
            "origin": [X.p().get(i) for i in range(3)],
            "rotation": [[R.get(i, j) for j in range(3)] for i in range(3)]}
    markers = model.getMarkerSet()
    for k in range(markers.getSize()):
        p = markers.get(k).getLocationInGround(state)
        record["markers"][markers.get(k).getName()] = [p.get(i) for i in range(3)]
    return record


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("out")
    parser.add_argument("--poses", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    model = osim.Model(args.model)
    state = model.initSystem()
    coupled = couplers(model)
    rng = np.random.default_rng(args.seed)
    poses = [pose(model, state, {}, coupled)]
    for k in range(1, args.poses):
        poses.append(pose(model, state, random_values(model, rng, k % 2 == 0), coupled))
    out = provenance_header(
        SCRIPT, f"body origins/rotations and marker locations in ground of {args.model} at "
        f"{args.poses} poses (pose 0: defaults; even poses up to {BEYOND} beyond the ranges)",
        {"poses[].coordinates": "coordinate values (rad or m), couplers satisfied",
         "poses[].bodies.NAME.origin": "body frame origin in ground (m)",
         "poses[].bodies.NAME.rotation": "rotation of the body frame in ground (rows)",
         "poses[].markers.NAME": "marker location in ground (m)"},
        model=args.model.rsplit("/", 1)[-1], seed=args.seed)
    out["poses"] = poses
    with open(args.out, "w") as stream:
        json.dump(out, stream, indent=1)


if __name__ == "__main__":
    main()
