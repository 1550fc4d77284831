"""Simulate an imported OpenSim model as tools/opensim_forward.py simulated it in
OpenSim, and print the largest coordinate differences.

Reads the model the reference names (``header.simulated_model``, or
``MODEL.osim`` given) with :func:`symmuscle.opensim_io.read_osim_model`,
gives every muscle the reference's constant excitation and initial
activation, simulates with symmuscle's simulator (Radau IIA, fixed step
``--h``) and compares the coordinates at the reference's samples.  Run from
the repository root, in symmuscle's environment::

    python tools/check_osim_forward.py REF.json [--model MODEL.osim] [--h 0.002]
        [--newton exact|simplified] [--compiled] [--t-final T] [--fit-sweeps] [--lengths]
        [--json OUT.json]

``--newton simplified`` (and ``--compiled``) are the simulator's options for
heavy models (see ``symmuscle.simulation.simulate``); ``--t-final`` simulates
and compares only the reference's samples up to ``T``; the JSON records the
wall time of our simulation (model import, DAE and step build included)
next to OpenSim's from the reference (``wall_time_s``, when it has one) and
the coordinate differences over time (every reference sample).

``--lengths`` simulates nothing: it evaluates our path length of every muscle
at the coordinates of OpenSim's trajectory and prints the largest differences
to OpenSim's own lengths there (the reference's ``length``), which separates
what the path geometry (wrapping) contributes to a coordinate difference.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from symmuscle.model.path_lengths import fit_multi_wrap_sweeps  # noqa: E402
from symmuscle.opensim_io import OsimImportWarning, read_osim_model  # noqa: E402
from symmuscle.simulation import simulate  # noqa: E402


def forward(model_path, reference, h, integrator="radau_iia", fit_sweeps=False, **options):
    """(our result, {coordinate: max |ours - OpenSim|}, {muscle: max tendon force
    difference (N)}) over the reference's samples; with ``fit_sweeps`` the
    multi-wrap sweeps are fitted to the model's coordinate ranges
    (:func:`~symmuscle.model.path_lengths.fit_multi_wrap_sweeps`, printed);
    ``options`` go to :func:`~symmuscle.simulation.simulate`."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model = read_osim_model(model_path)
    model.name = "m_" + re.sub(r"[^A-Za-z0-9]+", "_", model.name).strip("_")
    if fit_sweeps:
        print(f"multi-wrap sweeps: {fit_multi_wrap_sweeps(model)}", flush=True)
    # OpenSim's initial state: activations at default_activation, fibres in
    # equilibrium at that activation (as the model's own initial state takes them)
    for name in reference["excitations"]:
        muscle = model.axial_spring(name)
        muscle.set_excitation(reference["excitations"][name])
        if muscle.activation_dynamics:
            muscle.set_activation(reference["initial_activation"][name])
    t = np.array(reference["t"])
    result = simulate(model, float(t[-1]), h=h, integrator=integrator, **options)
    errors = {c: float(np.max(np.abs(np.interp(t, result.t, result[f"{c}.value"])
                                     - np.array(q))))
              for c, q in reference["q"].items()}
    forces = {m: float(np.max(np.abs(np.interp(t, result.t, result[f"{m}.force"])
                                     - np.array(f))))
              for m, f in reference["tendon_force"].items()}
    return result, errors, forces


def lengths_along(model_path, reference):
    """{muscle: max |our path length - OpenSim's|} (m) at the coordinates of the
    reference's samples (no simulation)."""
    from check_osim_paths import PerMuscle

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model = read_osim_model(model_path)
    model.name = "m_" + re.sub(r"[^A-Za-z0-9]+", "_", model.name).strip("_")
    paths = PerMuscle(model)
    differences = {name: 0.0 for name in reference["length"]}
    for k in range(len(reference["t"])):
        pose = {"q": {c: q[k] for c, q in reference["q"].items()},
                "qdot": {c: q[k] for c, q in reference["qdot"].items()}}
        out = paths.evaluate_outputs(pose)
        for name, lengths in reference["length"].items():
            differences[name] = max(differences[name],
                                    abs(out[f"{name}.length"] - lengths[k]))
    return differences


def up_to(reference, t_final):
    """The reference with only its samples at times up to ``t_final`` (at least two)."""
    keep = [k for k, t in enumerate(reference["t"]) if t <= t_final + 1e-12]
    if len(keep) < 2:
        raise SystemExit(f"--t-final {t_final} keeps fewer than two of the reference's "
                         f"samples (from t = {reference['t'][0]})")
    trimmed = dict(reference, t=[reference["t"][k] for k in keep])
    for field in ("q", "qdot", "tendon_force", "length"):
        trimmed[field] = {name: [values[k] for k in keep]
                          for name, values in reference[field].items()}
    return trimmed


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("reference", help="JSON written by tools/opensim_forward.py")
    parser.add_argument("--model", help="the .osim file (default: the reference's "
                                        "simulated_model)")
    parser.add_argument("--h", type=float, default=0.002, help="time step (0.002 s)")
    parser.add_argument("--newton", choices=("exact", "simplified"), default="exact",
                        help="the simulator's Newton iterations (exact)")
    parser.add_argument("--compiled", action="store_true",
                        help="compiled C stage functions (with --newton simplified)")
    parser.add_argument("--t-final", type=float,
                        help="compare only up to this time (default: the reference's end)")
    parser.add_argument("--fit-sweeps", action="store_true",
                        help="fit the multi-wrap sweeps to the coordinate ranges first")
    parser.add_argument("--lengths", action="store_true",
                        help="only compare path lengths along OpenSim's trajectory")
    parser.add_argument("--json", help="also write the differences to this JSON file")
    args = parser.parse_args()
    with open(args.reference) as f:
        reference = json.load(f)
    model_path = args.model or reference["header"]["simulated_model"]
    if args.t_final is not None:
        reference = up_to(reference, args.t_final)
    if args.lengths:
        differences = lengths_along(model_path, reference)
        for name, value in differences.items():
            print(f"  {name:24s} max |length - OpenSim's| = {value:.2e} m")
        if args.json:
            with open(args.json, "w") as f:
                json.dump({"length": differences}, f, indent=1)
                f.write("\n")
        return
    began = time.perf_counter()
    result, errors, forces = forward(model_path, reference, args.h, newton=args.newton,
                                     compiled=args.compiled, fit_sweeps=args.fit_sweeps)
    wall_time = time.perf_counter() - began
    print(f"{model_path}: {reference['t'][-1]:.3g} s, h = {args.h} (OpenSim's error "
          f"estimate {reference['q_error_estimate']:.1e}); {wall_time:.1f} s "
          f"(OpenSim's: {reference.get('wall_time_s', float('nan')):.2f} s)")
    for name, value in errors.items():
        print(f"  {name:24s} max |q - q_OpenSim| = {value:.2e}")
    for name, value in forces.items():
        print(f"  {name:24s} max |tendon force - OpenSim's| = {value:.2e} N")
    if args.json:
        with open(args.json, "w") as f:
            t = np.array(reference["t"])
            over_time = {c: (np.interp(t, result.t, result[f"{c}.value"]) - np.array(q)).tolist()
                         for c, q in reference["q"].items()}
            stats = {k: v for k, v in result.stats.items() if not isinstance(v, str)}
            json.dump({"h": args.h, "t_final": reference["t"][-1], "newton": args.newton,
                       "compiled": args.compiled, "fit_sweeps": args.fit_sweeps,
                       "q": errors, "tendon_force": forces, "wall_time_s": wall_time,
                       "opensim_wall_time_s": reference.get("wall_time_s"),
                       "stats": stats, "t": t.tolist(), "q_difference": over_time},
                      f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
