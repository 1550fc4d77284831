"""Compare symmuscle's imported muscles with OpenSim's static equilibria, model by model.

Runs in symmuscle's environment, from the repository root; OpenSim runs in
its own environment (a separate process, never imported here)::

    python tools/check_opensim_models.py MODELS_DIR --opensim-python /path/to/opensim-venv/bin/python
    python tools/check_opensim_models.py MODELS_DIR --reference eq.json   # reuse a run

The OpenSim side is tools/opensim_model_equilibria.py: every
Millard2012EquilibriumMuscle and Thelen2003Muscle of every ``.osim`` file under
MODELS_DIR, equilibrated by OpenSim at a few poses and activations.  Here each
muscle is read with :func:`symmuscle.opensim_io.read_osim_muscles`, its static
equilibrium solved at OpenSim's path length, and the tendon forces compared.
Prints, per model, the worst |F - F_OpenSim| / Fo, where it occurs, and how
many equilibria were compared (``--json`` writes the same as JSON).  OpenSim
answers that are not equilibria (an exception, or a static residual above
1e-6 Fo with the fibre above its minimum length) are counted as OpenSim
failures and not compared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import warnings

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from symmuscle.opensim_io import read_osim_muscles  # noqa: E402

OPENSIM_SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                              "opensim_model_equilibria.py")


def opensim_reference(paths, opensim_python):
    with tempfile.TemporaryDirectory() as directory:
        out = os.path.join(directory, "equilibria.json")
        subprocess.run([opensim_python, OPENSIM_SCRIPT, *paths, "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)


def static_tendon_force(material, l, activation):
    """symmuscle's static equilibrium tendon force at path length l."""
    if material.rigid_tendon:
        return float(material.compute_f(l, 0.0, 0.0, activation))
    lm = material.compute_lm_with_constant_vm(l, 0.0, activation)
    return float(material.tendon_force(l, lm))


def compare_model(path, reference):
    """{class: summary} for one model file."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        muscles = {m.name: m for m in read_osim_muscles(path)}
    summary = {}
    for name, data in reference.items():
        entry = summary.setdefault(data["class"], {"muscles": 0, "compared": 0,
                                                   "opensim_failed": 0, "worst": 0.0,
                                                   "worst_at": None, "errors": []})
        entry["muscles"] += 1
        material = muscles[name].material
        fo = material.max_iso_force
        for record in data["records"]:
            at_bound = record.get("fiber_at_lower_bound", False)
            if not record["converged"] or (abs(record.get("static_residual", 0.0)) > 1e-6
                                           and not at_bound):
                entry["opensim_failed"] += 1      # OpenSim has no equilibrium here
                continue
            try:
                force = static_tendon_force(material, record["l"], record["activation"])
            except (RuntimeError, ValueError) as error:
                entry["errors"].append(f"{name}: {error}")
                continue
            entry["compared"] += 1
            difference = abs(force - record["tendon_force"]) / fo
            if difference >= entry["worst"]:
                entry["worst"] = difference
                entry["worst_at"] = {"muscle": name, "pose": record["pose"],
                                     "activation": record["activation"], "l": record["l"],
                                     "force": force, "opensim_force": record["tendon_force"]}
    return summary


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("paths", nargs="+", help=".osim files or directories")
    parser.add_argument("--opensim-python", default=os.environ.get("OPENSIM_PYTHON"),
                        help="python of OpenSim's environment (or $OPENSIM_PYTHON)")
    parser.add_argument("--reference", help="JSON of tools/opensim_model_equilibria.py "
                                            "instead of running OpenSim")
    parser.add_argument("--json", help="write the summary here")
    args = parser.parse_args()
    if args.reference:
        with open(args.reference) as f:
            reference = json.load(f)
    elif args.opensim_python:
        reference = opensim_reference(args.paths, args.opensim_python)
    else:
        parser.error("give --opensim-python (or $OPENSIM_PYTHON) or --reference")
    root = os.path.commonpath(list(reference["models"])) if reference["models"] else ""
    results = {}
    for path, muscles in reference["models"].items():
        label = os.path.relpath(path, root) if root else path
        if "error" in muscles:
            print(f"{label}: OpenSim could not load it ({muscles['error']})")
            continue
        try:
            results[label] = compare_model(path, muscles)
        except ValueError as error:
            print(f"{label}: symmuscle could not read it ({error})")
            continue
        for cls, s in results[label].items():
            at = s["worst_at"] or {}
            print(f"{label:58s} {cls:29s} {s['muscles']:3d} muscles {s['compared']:5d} "
                  f"equilibria  worst {s['worst']:.1e} Fo ({at.get('muscle')}, "
                  f"{at.get('pose')}, a={at.get('activation')})"
                  + (f"  {s['opensim_failed']} without OpenSim equilibrium" if s["opensim_failed"]
                     else "")
                  + (f"  {len(s['errors'])} symmuscle errors" if s["errors"] else ""))
            for error in s["errors"][:3]:
                print(f"    {error}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"opensim_version": reference.get("opensim_version"),
                       "models": results}, f, indent=1)


if __name__ == "__main__":
    main()
