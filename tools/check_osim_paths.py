"""Compare symmuscle's import of an OpenSim model with OpenSim's own muscle paths.

Reads ``MODEL.osim`` with :func:`symmuscle.opensim_io.read_osim_model` and
the reference that tools/opensim_model_paths.py wrote from OpenSim 4.6, and
prints, per muscle and overall, the worst differences at the reference's
poses of

* the path length (m),
* the lengthening speed (m/s) at the reference speeds,
* the moment arms: ours (-dL/dq) against OpenSim's ``computeMomentArm`` and
  against OpenSim's own -dL/dq (central differences, step 1e-6: about 1e-10 m
  of rounding noise),

separating paths with wrapping (where our geodesic is documented to differ
from OpenSim's approximate tangent points: symmuscle.model.wrapping) from
those without.  Run from the repository root, in symmuscle's environment::

    python tools/check_osim_paths.py MODEL.osim REF.json [--json OUT.json]

A coordinate coupled to another by a CoordinateCouplerConstraint that the
import keeps as a coordinate of its own contributes to the independent
coordinate's moment arm by the chain rule (the coupler's slope is the
reference's ratio of the two speeds).  Exit status 0 (the numbers are for a
reader to judge; nothing is asserted).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from symmuscle.model.path_lengths import path_length_function  # noqa: E402
from symmuscle.opensim_io import OsimImportWarning, read_osim_model  # noqa: E402

QUANTITIES = ("length", "lengthening_speed", "moment_arm", "minus_dl_dq")


def _state(dae, pose):
    x = np.zeros(dae.states.size)
    names = set(dae.states.names)
    for coordinate, value in pose["q"].items():
        if f"{coordinate}.value" in names:
            x[dae.states.slice(coordinate, "value")] = value
            x[dae.states.slice(coordinate, "speed")] = pose["qdot"][coordinate]
    return x


def _coupler_slopes(reference, pose):
    """{independent: [(dependent, slope)]} from the reference's consistent speeds."""
    slopes = {}
    for dependent, independent in reference["couplers"].items():
        if len(independent) != 1:
            continue
        (name,) = independent
        speed = pose["qdot"][name]
        if speed != 0:
            slopes.setdefault(name, []).append((dependent, pose["qdot"][dependent] / speed))
    return slopes


def our_moment_arm(out, muscle, coordinate, slopes):
    value = out.get(f"{muscle}.moment_arm.{coordinate}", 0.0)
    for dependent, slope in slopes.get(coordinate, []):
        value += slope * out.get(f"{muscle}.moment_arm.{dependent}", 0.0)
    return float(value)


class PerMuscle:
    """Lengths, speeds and moment arms one muscle at a time, each from its own
    CasADi function of the coordinates (the kinematics of the model's DAE
    builder, without building the DAE): for models whose paths are too large
    to hold all at once, or to leave slow paths out with ``--skip``."""

    def __init__(self, model, skip=()):
        self.functions = {}
        for spring in model.axial_springs():
            if spring.name in skip:
                continue
            function, self.names = path_length_function(model, [spring], moment_arms=True)
            self.functions[spring.name] = function
            print(f"  built {spring.name}: {function.n_nodes()} nodes", flush=True)

    def evaluate_outputs(self, pose):
        q = [pose["q"][n] for n in self.names]
        qdot = np.array([pose["qdot"][n] for n in self.names])
        out = {}
        for name, function in self.functions.items():
            length, arms = function(q)
            arms = np.array(arms).ravel()
            out[f"{name}.length"] = float(length)
            out[f"{name}.lengthening_speed"] = float(-arms @ qdot)
            for coordinate, value in zip(self.names, arms):
                out[f"{name}.moment_arm.{coordinate}"] = float(value)
        return out


def compare(model_path, reference, per_muscle=False, skip=()) -> dict:
    """{muscle: {"wraps": bool, quantity: (worst |difference|, pose index)}}."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model = read_osim_model(model_path)
    model.name = "m_" + re.sub(r"[^A-Za-z0-9]+", "_", model.name).strip("_")
    if per_muscle:
        paths = PerMuscle(model, skip)
        evaluate = paths.evaluate_outputs
    else:
        dae = model.dae()
        def evaluate(pose):
            return dae.evaluate_outputs(_state(dae, pose))
    results = {}
    for index, pose in enumerate(reference["poses"]):
        out = evaluate(pose)
        slopes = _coupler_slopes(reference, pose)
        for muscle, expected in pose["muscles"].items():
            entry = results.setdefault(muscle, {"wraps": expected["wraps"] > 0,
                                                "wrapped_poses": 0,
                                                **{q: (0.0, None) for q in QUANTITIES}})
            if f"{muscle}.length" not in out:
                entry["missing"] = True
                continue
            entry["wrapped_poses"] += any(expected["wrap_active"].values())
            differences = {
                "length": out[f"{muscle}.length"] - expected["length"],
                "lengthening_speed": out[f"{muscle}.lengthening_speed"]
                - expected["lengthening_speed"],
                "moment_arm": max(abs(our_moment_arm(out, muscle, c, slopes) - r)
                                  for c, r in expected["moment_arm"].items()),
                "minus_dl_dq": max(abs(our_moment_arm(out, muscle, c, slopes) - r)
                                   for c, r in expected["minus_dl_dq"].items()),
            }
            for quantity, difference in differences.items():
                if abs(difference) > entry[quantity][0] or entry[quantity][1] is None:
                    entry[quantity] = (abs(float(difference)), index)
    return results


def _row(name, entry):
    cells = [f"{entry[q][0]:9.2e}" for q in QUANTITIES]
    return f"  {name:24s} " + " ".join(cells)


def report(results, reference, model_path) -> str:
    header = (f"  {'muscle':24s} {'length':>9s} {'speed':>9s} {'arm(OS)':>9s} "
              f"{'-dL/dq':>9s}")
    lines = [f"{model_path}: {len(reference['poses'])} poses, {len(results)} muscles "
             f"(worst |ours - OpenSim|: length m, lengthening speed m/s, moment arm m "
             f"against computeMomentArm and against OpenSim's -dL/dq)"]
    missing = [m for m, e in results.items() if e.get("missing")]
    for wraps in (False, True):
        group = {m: e for m, e in results.items() if e["wraps"] == wraps and m not in missing}
        if not group:
            continue
        lines.append(f"paths {'with' if wraps else 'without'} wrapping ({len(group)}):")
        lines.append(header)
        for name, entry in group.items():
            extra = f"   wraps at {entry['wrapped_poses']} poses" if wraps else ""
            lines.append(_row(name, entry) + extra)
        overall = {q: (max(e[q][0] for e in group.values()), None) for q in QUANTITIES}
        lines.append(_row("worst", overall))
    if missing:
        lines.append(f"not imported: {', '.join(missing)}")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="the OpenSim model file (.osim)")
    parser.add_argument("reference", help="JSON written by tools/opensim_model_paths.py")
    parser.add_argument("--json", help="also write the worst differences to this JSON file")
    parser.add_argument("--per-muscle", action="store_true",
                        help="evaluate each path in its own function instead of the "
                             "model's DAE (for very large paths)")
    parser.add_argument("--skip", nargs="*", default=(),
                        help="with --per-muscle: muscles not evaluated")
    args = parser.parse_args()
    with open(args.reference) as f:
        reference = json.load(f)
    results = compare(args.model, reference, args.per_muscle, set(args.skip))
    print(report(results, reference, args.model))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"model": os.path.basename(args.model), "muscles": results}, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
