"""Static muscle equilibria of whole OpenSim models, as OpenSim computes them.

Runs only in OpenSim's own virtual environment (see tools/opensim_reference.py)::

    /path/to/opensim-venv/bin/python tools/opensim_model_equilibria.py MODELS_DIR --out eq.json

For every ``.osim`` file under MODELS_DIR (or each file given) with
Millard2012EquilibriumMuscle or Thelen2003Muscle muscles, and for a few poses
(the default pose and seeded random poses inside the coordinate ranges) and
activations, each such muscle is equilibrated on its own with
``Muscle.computeEquilibrium`` (what ``Model.equilibrateMuscles`` calls per
muscle, path speed 0). The JSON holds, per model, file and muscle: the path
length, the activation state set, and OpenSim's tendon force and fibre length
(or the error message), and the normalized static residual of OpenSim's
answer (to tell answers that are not equilibria, such as a fibre held at its
minimum length).  tools/check_opensim_models.py compares symmuscle's imported
materials with it.

Each model is loaded in a fresh process: OpenSim keeps the ``<defaults>``
objects of every file it reads as process-wide defaults, so a model read after
another one can get that one's default property values (seen with Hamner2010's
Thelen defaults leaking into Tug_of_War).  The random poses are seeded by the
file name.
"""

import argparse
import json
import os
import random
import subprocess
import sys

import opensim as osim

CLASSES = ("Millard2012EquilibriumMuscle", "Thelen2003Muscle")
ACTIVATIONS = [0.0, 0.05, 0.5, 1.0]
RANDOM_POSES = 2
SEED = 20261215


def model_files(paths):
    for path in paths:
        if os.path.isdir(path):
            for root, _, files in sorted(os.walk(path)):
                for name in sorted(files):
                    if name.endswith(".osim"):
                        yield os.path.join(root, name)
        else:
            yield path


def has_supported_muscles(path):
    with open(path, errors="replace") as f:
        text = f.read()
    return any(f"<{cls} " in text for cls in CLASSES)


def poses(model, state, rng):
    """Default pose, then random poses inside each unlocked coordinate's range."""
    yield "default"
    coordinates = model.getCoordinateSet()
    for index in range(RANDOM_POSES):
        for i in range(coordinates.getSize()):
            c = coordinates.get(i)
            if c.getLocked(state) or c.isConstrained(state):
                continue
            low, high = c.getRangeMin(), c.getRangeMax()
            if not (abs(low) < 1e3 and abs(high) < 1e3 and high > low):
                continue
            c.setValue(state, low + (high - low) * rng.random(), False)
        try:
            model.assemble(state)
        except RuntimeError:
            continue
        yield f"random{index}"


def static_residual(muscle, state):
    """Fo (a fL + fP) cos(phi) - Ft / Fo at OpenSim's solution (a clamped as
    OpenSim uses it): how far the reported state is from an equilibrium."""
    fo = muscle.getMaxIsometricForce()
    fiber = muscle.getActivation(state) * muscle.getActiveForceLengthMultiplier(state) \
        + muscle.getPassiveForceMultiplier(state)
    return fiber * muscle.getCosPennationAngle(state) - muscle.getTendonForce(state) / fo


def muscle_records(model, state, muscle, pose):
    records = []
    for activation in ACTIVATIONS:
        muscle.setActivation(state, activation)
        record = {"pose": pose, "activation": activation}
        try:
            muscle.computeEquilibrium(state)
            model.realizeDynamics(state)
            # the path length of the state the forces belong to
            record.update({"l": muscle.getLength(state), "converged": True,
                           "tendon_force": muscle.getTendonForce(state),
                           "fiber_length": muscle.getFiberLength(state),
                           "lm": muscle.getFiberLengthAlongTendon(state),
                           "static_residual": static_residual(muscle, state),
                           "fiber_at_lower_bound": bool(
                               muscle.getFiberLength(state)
                               <= muscle.getMinimumFiberLength() * (1 + 1e-12))})
        except RuntimeError as error:
            record.update({"converged": False, "error": str(error).splitlines()[0][:300]})
        records.append(record)
    return records


def model_data(path, rng):
    model = osim.Model(path)
    state = model.initSystem()
    muscles = {}
    for i in range(model.getMuscles().getSize()):
        generic = model.getMuscles().get(i)
        cls = generic.getConcreteClassName()
        if cls in CLASSES:
            muscles[generic.getName()] = (cls, getattr(osim, cls).safeDownCast(generic))
    result = {name: {"class": cls, "records": []} for name, (cls, _) in muscles.items()}
    for pose in poses(model, state, rng):
        for name, (_, muscle) in muscles.items():
            result[name]["records"] += muscle_records(model, state, muscle, pose)
    return result


def one_model(path):
    """JSON of one model's equilibria (run in its own process)."""
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    rng = random.Random(f"{SEED}:{os.path.basename(path)}")
    try:
        return model_data(path, rng)
    except RuntimeError as error:
        return {"error": str(error).splitlines()[0][:300]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("paths", nargs="*", help=".osim files or directories")
    parser.add_argument("--out", help="JSON file to write")
    parser.add_argument("--one", help=argparse.SUPPRESS)   # one model, JSON to stdout
    args = parser.parse_args()
    if args.one:
        json.dump(one_model(args.one), sys.stdout)
        return
    if not args.paths or not args.out:
        parser.error("give .osim files or directories and --out")
    models = {}
    for path in model_files(args.paths):
        if not has_supported_muscles(path):
            continue
        run = subprocess.run([sys.executable, os.path.abspath(__file__), "--one", path],
                             capture_output=True, text=True)
        if run.returncode != 0:
            result = {"error": (run.stderr.strip().splitlines() or ["failed"])[-1][:300]}
        else:
            result = json.loads(run.stdout)
        models[os.path.abspath(path)] = result
        print(f"  {path}: {len(result)} muscles")
    with open(args.out, "w") as f:
        json.dump({"opensim_version": osim.GetVersion(), "activations": ACTIVATIONS,
                   "models": models}, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
