"""Muscle path lengths, lengthening speeds and moment arms of an OpenSim model
at random poses, as OpenSim 4.6 computes them: the reference that
tools/check_osim_paths.py compares symmuscle's import of the same file with.

Runs only inside OpenSim's own virtual environment (the ``opensim`` package
bundles its own CasADi and must never share a process with ``casadi``)::

    /work/osim-venv/bin/python tools/opensim_model_paths.py MODEL.osim OUT.json
        [--poses 20] [--seed 0]

Poses: every unlocked coordinate that is not the dependent coordinate of a
CoordinateCouplerConstraint uniform in its range (a translation range wider
than 2 m is narrowed to 1 m about its default value); dependent coordinates
are set from their constraint (``scale_factor * f(independent)``), speeds
likewise (``scale_factor * f'(independent) * speed``); locked coordinates
keep their default value and zero speed.  Values are set without assembling
(``enforceConstraints = false``).

Output (JSON)::

    header        provenance and the meaning of the fields
    model         the file read
    coordinates   OpenSim's CoordinateSet order
    independent   the coordinates varied (not locked, not dependent)
    couplers      {dependent: [independent coordinates]}
    poses         [{"q": {coordinate: value}, "qdot": {coordinate: speed},
                    "muscles": {muscle: {
                        "length" (m), "lengthening_speed" (m/s),
                        "moment_arm": {independent coordinate: computeMomentArm (m)},
                        "minus_dl_dq": {independent coordinate: -dL/dq along the
                                        couplers, central differences (m)},
                        "wraps": number of PathWraps of the path,
                        "wrap_active": {wrap object: in the current path}}}}]
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import opensim as osim

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from opensim_arm import coordinates_of, wrap_active  # noqa: E402
from opensim_provenance import provenance_header  # noqa: E402

SCRIPT = "tools/opensim_model_paths.py"
DIFFERENCE_STEP = 1e-6
WIDE_TRANSLATION = 2.0          # m: a wider translation range is narrowed
NARROWED_HALF_WIDTH = 0.5       # m

FIELDS = {
    "q": "coordinate values (rad or m)",
    "qdot": "coordinate speeds (rad/s or m/s), consistent with the couplers",
    "length": "GeometryPath length (m)",
    "lengthening_speed": "GeometryPath lengthening speed (m/s) at qdot",
    "moment_arm": "computeMomentArm for each independent coordinate (m)",
    "minus_dl_dq": "-(L(q + h) - L(q - h)) / 2h, h = 1e-6, dependent coordinates "
                   "moved along their couplers (m)",
    "wraps": "number of PathWraps of the muscle's path",
    "wrap_active": "wrap object -> its tangent points are in the current path",
}


def couplers_of(model):
    """[(dependent coordinate, [independent coordinates], function, scale)]."""
    result = []
    constraints = model.getConstraintSet()
    for i in range(constraints.getSize()):
        coupler = osim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
        if coupler is None or not coupler.isEnforced(model.getWorkingState()):
            continue
        names = coupler.getIndependentCoordinateNames()
        scale = osim.PropertyHelper.getValueDouble(coupler.getPropertyByName("scale_factor"))
        result.append((coupler.getDependentCoordinateName(),
                       [names.get(k) for k in range(names.getSize())],
                       coupler.getFunction(), scale))
    return result


def sample_range(coordinate):
    lo, hi = coordinate.getRangeMin(), coordinate.getRangeMax()
    if coordinate.getMotionType() == osim.Coordinate.Translational and hi - lo > WIDE_TRANSLATION:
        centre = coordinate.getDefaultValue()
        lo, hi = centre - NARROWED_HALF_WIDTH, centre + NARROWED_HALF_WIDTH
    return lo, hi


def apply_couplers(q, qdot, couplers):
    """Set the dependent values and speeds from the independent ones."""
    for dependent, independent, function, scale in couplers:
        x = osim.Vector(len(independent), 0.0)
        for k, name in enumerate(independent):
            x.set(k, q[name])
        q[dependent] = scale * function.calcValue(x)
        speed = 0.0
        for k, name in enumerate(independent):
            order = osim.StdVectorInt()
            order.push_back(k)
            speed += function.calcDerivative(order, x) * qdot[name]
        qdot[dependent] = scale * speed


def set_state(model, state, q, qdot):
    for c in coordinates_of(model):
        c.setValue(state, q[c.getName()], False)
        c.setSpeedValue(state, qdot[c.getName()])
    model.realizeVelocity(state)


def random_poses(model, count, rng, independent, couplers):
    for _ in range(count):
        q, qdot = {}, {}
        for c in coordinates_of(model):
            name = c.getName()
            q[name], qdot[name] = c.getDefaultValue(), 0.0
            if name in independent:
                q[name] = float(rng.uniform(*sample_range(c)))
                qdot[name] = float(rng.uniform(-1.0, 1.0))
        apply_couplers(q, qdot, couplers)
        yield q, qdot


def muscles_of(model):
    muscles = model.getMuscles()
    return [muscles.get(i) for i in range(muscles.getSize())]


def lengths(model, state, q, qdot):
    set_state(model, state, q, qdot)
    return {m.getName(): m.getLength(state) for m in muscles_of(model)}


def pose_record(model, state, q, qdot, independent, couplers):
    coordinates = {c.getName(): c for c in coordinates_of(model)}
    set_state(model, state, q, qdot)
    record = {"q": q, "qdot": qdot, "muscles": {}}
    for muscle in muscles_of(model):
        record["muscles"][muscle.getName()] = {
            "length": muscle.getLength(state),
            "lengthening_speed": muscle.getLengtheningSpeed(state),
            "moment_arm": {name: muscle.computeMomentArm(state, coordinates[name])
                           for name in independent},
            "wraps": muscle.getGeometryPath().getWrapSet().getSize(),
            "wrap_active": wrap_active(muscle, state),
            "minus_dl_dq": {},
        }
    for name in independent:
        shifted = []
        for sign in (1.0, -1.0):
            moved = dict(q)
            moved[name] += sign * DIFFERENCE_STEP
            apply_couplers(moved, dict(qdot), couplers)
            shifted.append(lengths(model, state, moved, qdot))
        for muscle, entry in record["muscles"].items():
            entry["minus_dl_dq"][name] = -(shifted[0][muscle] - shifted[1][muscle]) \
                / (2.0 * DIFFERENCE_STEP)
    set_state(model, state, q, qdot)
    return record


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="OpenSim model file (.osim)")
    parser.add_argument("out", help="reference JSON to write")
    parser.add_argument("--poses", type=int, default=20, help="number of random poses (20)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (0)")
    args = parser.parse_args()
    if args.poses < 1:
        parser.error(f"--poses must be >= 1, got {args.poses}")
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    model = osim.Model(args.model)
    state = model.initSystem()
    couplers = couplers_of(model)
    dependent = {d for d, _, _, _ in couplers}
    independent = [c.getName() for c in coordinates_of(model)
                   if not c.getDefaultLocked() and c.getName() not in dependent]
    rng = np.random.default_rng(args.seed)
    records = [pose_record(model, state, q, qdot, independent, couplers)
               for q, qdot in random_poses(model, args.poses, rng, independent, couplers)]
    output = {
        "header": provenance_header(
            SCRIPT, f"Muscle path lengths, speeds and moment arms of {args.model} at "
            f"{args.poses} random poses (seed {args.seed}).", FIELDS,
            central_difference_step=DIFFERENCE_STEP, seed=args.seed),
        "model": os.path.basename(args.model),
        "coordinates": [c.getName() for c in coordinates_of(model)],
        "independent": independent,
        "couplers": {d: names for d, names, _, _ in couplers},
        "poses": records,
    }
    for record in records:
        for entry in record["muscles"].values():
            if not all(math.isfinite(v) for v in [entry["length"], entry["lengthening_speed"]]):
                print(f"warning: non-finite OpenSim value at q = {record['q']}")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(output, f, indent=1, allow_nan=True)
        f.write("\n")
    print(f"wrote {args.out}: {len(records)} poses, {len(muscles_of(model))} muscles, "
          f"{len(independent)} independent coordinates")


if __name__ == "__main__":
    main()
