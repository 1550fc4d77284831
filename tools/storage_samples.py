"""Write small .sto/.mot files with symmuscle's writer, for OpenSim to read
back (tools/opensim_storage.py) in the round-trip test.

Run from the repository root with symmuscle's environment, before
tools/opensim_storage.py::

    python tools/storage_samples.py [--out tests/data/storage]

Files:

``symmuscle_table.sto``
    ``write_storage`` TimeSeriesTable style, ``inDegrees=yes``, coordinate
    paths of the ``leg`` model that tools/opensim_storage.py builds (two
    slider coordinates ``pelvis_tx``, ``height`` and the hinge
    ``hip_flexion_r``) plus a muscle activation and a control; the rotational
    columns (from the model's kinds) are written in degrees.
``symmuscle_storage.mot``
    ``write_storage`` Storage style (version=1), plain coordinate labels in
    degrees, as an IK result.
``symmuscle_solution.sto``
    ``write_solution_sto`` of the hanging-muscle optimal control problem
    (ocp.reference_problems), its states and control renamed to Moco's paths.
``symmuscle_simulation.sto``
    ``write_simulation_sto`` of the equilibrium-muscle demo simulation: the
    excitations become controls ``/forceset/mus0`` and ``/forceset/mus1``, the
    particle's x position and speed a slider coordinate.
``symmuscle_arm.sto``
    ``write_simulation_sto`` of the arm's forward simulation that OpenSim ran
    (tests/data/opensim_arm.json, ``excited``), as a SimulationResult with
    symmuscle's names (``r_elbow_flex.value``, ``BIClong.excitation``, ...)
    and the arm's {coordinate: joint}: OpenSim checks it against the arm model.
"""

import argparse
import json
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from symmuscle import demos, simulate  # noqa: E402
from symmuscle.simulation.results import SimulationResult  # noqa: E402
from symmuscle.opensim_io.storage import write_storage  # noqa: E402
from symmuscle.opensim_io.trajectory import write_simulation_sto, write_solution_sto  # noqa: E402

LEG_COORDINATES = {"pelvis_tx": "slider_x", "height": "slider_y", "hip_flexion_r": "hip"}
LEG_ROTATIONAL = ["hip_flexion_r"]


def leg_columns(t):
    """Values in radians / metres with many significant digits."""
    return {
        "/jointset/slider_x/pelvis_tx/value": 0.1 + 0.05 * np.sin(3.0 * t),
        "/jointset/slider_x/pelvis_tx/speed": 0.15 * np.cos(3.0 * t),
        "/jointset/slider_y/height/value": 0.9 + 0.01 * t ** 2,
        "/jointset/slider_y/height/speed": 0.02 * t,
        "/jointset/hip/hip_flexion_r/value": 0.7 * np.sin(2.0 * t) - 1.0 / 3.0,
        "/jointset/hip/hip_flexion_r/speed": 1.4 * np.cos(2.0 * t),
        "/forceset/soleus_r/activation": 0.5 + 0.4 * np.sin(t) / math.e,
        "/forceset/soleus_r": 0.5 + 0.4 * np.cos(t) / math.pi,
    }


def write_samples(out):
    out = pathlib.Path(out)
    t = np.linspace(0.0, 1.0, 7) ** 1.5
    write_storage(out / "symmuscle_table.sto", t, leg_columns(t), in_degrees=True,
                  rotational=LEG_ROTATIONAL)
    plain = {c: leg_columns(t)[f"/jointset/{j}/{c}/value"] for c, j in LEG_COORDINATES.items()}
    write_storage(out / "symmuscle_storage.mot", t, plain, style="storage", name="Coordinates",
                  in_degrees=True, rotational=LEG_ROTATIONAL,
                  description=["Units are S.I. units (second, meters, Newtons, ...)",
                               "Angles are in degrees."])

    from ocp.reference_problems import hanging_muscle_problem
    solution = hanging_muscle_problem(intervals=8).solve(quiet=True)
    rename = {"height.value": "/jointset/slider/height/value",
              "height.speed": "/jointset/slider/height/speed",
              "muscle.activation": "/forceset/muscle/activation",
              "muscle.normalized_tendon_force": "/forceset/muscle/normalized_tendon_force",
              "muscle.excitation": "/forceset/muscle"}
    write_solution_sto(out / "symmuscle_solution.sto", solution, rename=rename,
                       unmapped="error")

    model = demos.build_equilibrium_muscle_demo()
    result = simulate(model, 0.05, h=0.01)
    write_simulation_sto(out / "symmuscle_simulation.sto", result,
                         rename={"pc0.position.x": "/jointset/slider/pc0_x/value",
                                 "pc0.velocity.x": "/jointset/slider/pc0_x/speed"})
    write_arm_simulation(out / "symmuscle_arm.sto")
    for path in sorted(out.glob("symmuscle_*")):
        print(f"wrote {path}")


def write_arm_simulation(path):
    """OpenSim's own forward simulation of the arm (tests/data/opensim_arm.json,
    "excited"), as a symmuscle SimulationResult with symmuscle's names."""
    root = pathlib.Path(__file__).resolve().parents[1]
    reference = json.loads((root / "tests" / "data" / "opensim_arm.json").read_text())
    run = reference["simulations"]["excited"]
    joints = {c["name"]: j["name"] for j in reference["model"]["joints"]
              for c in j["coordinates"]}
    names = [f"{c}.{kind}" for kind in ("value", "speed") for c in joints]
    states = np.column_stack([run["q" if n.endswith(".value") else "qdot"][n.split(".")[0]]
                              for n in names])
    muscles = list(run["excitations"])
    inputs = np.column_stack([np.full(len(run["t"]), run["excitations"][m]) for m in muscles])
    result = SimulationResult(run["t"], states, inputs, {}, names,
                              [f"{m}.excitation" for m in muscles], {})
    write_simulation_sto(path, result, joints, unmapped="error")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="tests/data/storage")
    write_samples(parser.parse_args().out)


if __name__ == "__main__":
    main()
