"""Compare symmuscle's import of an OpenSim model with OpenSim's body and marker poses.

``REF.json`` is written by ``tools/opensim_model_poses.py`` (in OpenSim's own
environment).  From the repository root, in symmuscle's environment::

    python tools/check_osim_model.py MODEL.osim REF.json

For every pose it sets the coordinates of the imported model
(``read_osim_model``), evaluates the body poses and marker positions
(``outputs`` of the model's DAE), places each OpenSim body frame on its
symmuscle body (``model.opensim.frames.resolve("/bodyset/NAME")``) and prints
the largest origin, rotation and marker errors and where they occur.  Exit
status 1 if an error exceeds ``--tolerance`` (default 1e-6 m / 1e-6).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from symmuscle.opensim_io import OsimImportWarning, read_osim_model  # noqa: E402


def body_frames(model, dae, x, u, p):
    """OpenSim body name -> (origin, rotation) in ground of the imported model."""
    outputs = dae.evaluate_outputs(x, u, p)
    poses = {None: (np.zeros(3), np.eye(3))}
    for body in model.rigid_bodies():
        R = np.asarray(outputs[f"{body.name}.rotation"]).reshape(3, 3) \
            if f"{body.name}.rotation" in outputs else body.get_rotation()
        position = outputs.get(f"{body.name}.position", body.get_position())
        poses[body.name] = (np.asarray(position), R)
    frames = {}
    for name in model.opensim.frames.body_names():
        frame = model.opensim.frames.resolve(f"/bodyset/{name}")
        p, R = poses[None if frame.body is None else frame.body.name]
        frames[name] = (p + R @ frame.translation, R @ frame.rotation)
    markers = {m.name: np.asarray(outputs[f"{m.name}.position"]) for m in model.frame_markers()}
    return frames, markers


def compare(model_path, reference_path):
    """(worst origin error, where), (worst rotation error, where), (worst marker error,
    where), number of poses."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model = read_osim_model(model_path)
    dae = model.dae()
    reference = json.loads(Path(reference_path).read_text())
    u, p = dae.read_inputs(), dae.read_parameters()
    worst = {"origin": (0.0, None), "rotation": (0.0, None), "marker": (0.0, None)}

    def record(kind, error, where):
        if error > worst[kind][0]:
            worst[kind] = (error, where)

    for k, pose in enumerate(reference["poses"]):
        x = dae.x0.copy()
        for name, value in pose["coordinates"].items():
            if (name, "value") in dae.states:
                x[dae.states.slice(name, "value")] = value
                x[dae.states.slice(name, "speed")] = 0.0
            else:
                model.coordinate(name)          # a locked or coupled coordinate
        frames, markers = body_frames(model, dae, x, u, p)
        for name, expected in pose["bodies"].items():
            origin, R = frames[name]
            record("origin", float(np.max(np.abs(origin - expected["origin"]))),
                   f"pose {k} body {name}")
            record("rotation", float(np.max(np.abs(R - np.array(expected["rotation"])))),
                   f"pose {k} body {name}")
        for name, expected in pose["markers"].items():
            if name in markers:
                record("marker", float(np.max(np.abs(markers[name] - expected))),
                       f"pose {k} marker {name}")
    return worst, len(reference["poses"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("reference")
    parser.add_argument("--tolerance", type=float, default=1e-6)
    args = parser.parse_args(argv)
    worst, count = compare(args.model, args.reference)
    print(f"{args.model}: {count} poses")
    for kind, (error, where) in worst.items():
        unit = "" if kind == "rotation" else " m"
        print(f"  worst {kind} error {error:.3e}{unit} ({where or 'none'})")
    return 1 if any(e > args.tolerance for e, _ in worst.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
