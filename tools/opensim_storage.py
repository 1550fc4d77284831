"""OpenSim .sto/.mot reference files for symmuscle's storage module
(symmuscle/opensim_io/storage.py): files OpenSim writes, and what OpenSim
reads from the files symmuscle writes.

Runs only in OpenSim's own environment (OpenSim bundles its own CasADi; this
script imports neither symmuscle nor casadi). From the repository root,
after ``python tools/storage_samples.py`` (symmuscle's environment)::

    /work/opensim-venv/bin/python tools/opensim_storage.py [--out tests/data/storage]

It builds a small model ``leg.osim`` (ground -> SliderJoint ``slider_x``
with coordinate ``pelvis_tx`` -> SliderJoint ``slider_y``, coordinate
``height`` (a translation whose name does not say so) -> PinJoint ``hip``,
coordinate ``hip_flexion_r``) and writes with OpenSim:

``opensim_table.sto``
    TimeSeriesTable by STOFileAdapter (inDegrees=no): coordinate value and
    speed paths, a muscle activation and control, a nan, tiny and large values.
``opensim_degrees.sto``
    The same kind of table with inDegrees=yes (rotational columns in degrees).
``opensim_storage.mot``
    An old-style Storage (version=1, name line ``Coordinates``, plain
    coordinate labels, inDegrees=yes) written by ``Storage.printResult``-like
    ``Storage.print``.
``opensim_moco.sto``
    A MocoTrajectory (states, controls) written by ``MocoTrajectory.write``.

and ``opensim_storage.json``: for every ``opensim_*`` and ``symmuscle_*``
file in the directory, what OpenSim reads from it: ``TimeSeriesTable(file)``
times, labels, columns (values as in the file, no unit conversion) and
metadata; ``Storage(file)`` labels, size, inDegrees and times (the class the
GUI loads motions with); for files with inDegrees=yes, the columns in radians after
OpenSim's own conversion with the leg model (``TableProcessor`` with
``TabOpConvertDegreesToRadians``, which uses the coordinates' motion types);
for files with MocoTrajectory counts, ``MocoTrajectory(file)``'s state and
control names, times and values; for ``symmuscle_arm.sto`` (the arm's
forward simulation written by symmuscle) a check against the arm model
(``arm_model_check``). NaN is written as null.
"""

import argparse
import json
import math
import os

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_storage.py"
TIMES = [0.0, 0.0125, 0.1, 0.33333333333333331, 0.5, 0.75, 1.0]


# ---------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------

def leg_model():
    model = osim.Model()
    model.setName("leg")
    bodies = []
    for name in ("pelvis", "trunk", "femur"):
        body = osim.Body(name, 1.0, osim.Vec3(0.0), osim.Inertia(0.1))
        model.addBody(body)
        bodies.append(body)
    x = osim.SliderJoint("slider_x", model.getGround(), bodies[0])
    x.updCoordinate().setName("pelvis_tx")
    y = osim.SliderJoint("slider_y", bodies[0], osim.Vec3(0.0), osim.Vec3(0.0, 0.0, math.pi / 2),
                         bodies[1], osim.Vec3(0.0), osim.Vec3(0.0, 0.0, math.pi / 2))
    y.updCoordinate().setName("height")
    hip = osim.PinJoint("hip", bodies[1], bodies[2])
    hip.updCoordinate().setName("hip_flexion_r")
    for joint in (x, y, hip):
        model.addJoint(joint)
    model.finalizeConnections()
    return model


LABELS = ["/jointset/slider_x/pelvis_tx/value", "/jointset/slider_x/pelvis_tx/speed",
          "/jointset/slider_y/height/value", "/jointset/slider_y/height/speed",
          "/jointset/hip/hip_flexion_r/value", "/jointset/hip/hip_flexion_r/speed",
          "/forceset/soleus_r/activation", "/forceset/soleus_r"]


def values(k, j, degrees=False):
    """A deterministic value with many significant digits; row k, column j."""
    v = math.sin(1.0 + 0.37 * k + 1.91 * j) * (1.0 + j) / 3.0
    if (k, j) == (2, 6):
        return float("nan")
    if (k, j) == (3, 1):
        return 1.0e-300
    if (k, j) == (4, 3):
        return -1.2345678901234567e5
    return v * 180.0 / math.pi if degrees and j in (4, 5) else v


# ---------------------------------------------------------------------------
# Files OpenSim writes
# ---------------------------------------------------------------------------

def write_table(path, degrees):
    table = osim.TimeSeriesTable()
    table.setColumnLabels(LABELS)
    for k, t in enumerate(TIMES):
        table.appendRow(t, osim.RowVector([values(k, j, degrees) for j in range(len(LABELS))]))
    table.addTableMetaDataString("inDegrees", "yes" if degrees else "no")
    osim.STOFileAdapter.write(table, path)


def write_storage(path):
    storage = osim.Storage()
    storage.setName("Coordinates")
    labels = osim.ArrayStr()
    for label in ("time", "pelvis_tx", "height", "hip_flexion_r"):
        labels.append(label)
    storage.setColumnLabels(labels)
    for k, t in enumerate(TIMES):
        row = osim.ArrayDouble()
        for j in (0, 2, 4):
            row.append(values(k, j, degrees=True))
        storage.append(t, row)
    storage.setInDegrees(True)
    storage.setDescription("\nUnits are S.I. units (second, meters, Newtons, ...)\n"
                           "Angles are in degrees.\n")
    storage.printToFile(path, "w") if hasattr(storage, "printToFile") else storage.print_(path)


def write_moco(path):
    states = osim.StdVectorString()
    for label in LABELS[:7]:
        states.append(label)
    controls = osim.StdVectorString()
    controls.append(LABELS[7])
    none = osim.StdVectorString()
    time = osim.Vector(len(TIMES), 0.0)
    state_values = osim.Matrix(len(TIMES), 7)
    control_values = osim.Matrix(len(TIMES), 1)
    for k, t in enumerate(TIMES):
        time.set(k, t)
        for j in range(7):
            state_values.set(k, j, values(k, j) if (k, j) != (2, 6) else 0.25)
        control_values.set(k, 0, values(k, 7))
    trajectory = osim.MocoTrajectory(time, states, controls, none, none, state_values,
                                     control_values, osim.Matrix(len(TIMES), 0),
                                     osim.RowVector(0))
    trajectory.write(path)


# ---------------------------------------------------------------------------
# What OpenSim reads
# ---------------------------------------------------------------------------

def finite_or_none(value):
    return None if math.isnan(value) else value


def table_record(table):
    labels = list(table.getColumnLabels())
    matrix = table.getMatrix().to_numpy() if hasattr(table.getMatrix(), "to_numpy") else \
        np.array([[table.getMatrix().get(i, j) for j in range(table.getNumColumns())]
                  for i in range(table.getNumRows())])
    return {"time": list(table.getIndependentColumn()), "labels": labels,
            "columns": {label: [finite_or_none(v) for v in matrix[:, j]]
                        for j, label in enumerate(labels)}}


def metadata(table):
    return {key: table.getTableMetaDataAsString(key) for key in table.getTableMetaDataKeys()}


def radians(path, model):
    processor = osim.TableProcessor(path)
    processor.append(osim.TabOpConvertDegreesToRadians())
    table = processor.process(model)
    return table_record(table)["columns"]


def moco_record(path):
    trajectory = osim.MocoTrajectory(path)
    states = trajectory.getStatesTrajectoryMat()
    controls = trajectory.getControlsTrajectoryMat()
    state_names = list(trajectory.getStateNames())
    control_names = list(trajectory.getControlNames())
    return {
        "time": [float(v) for v in trajectory.getTimeMat()],
        "state_names": state_names, "control_names": control_names,
        "states": {n: [finite_or_none(float(v)) for v in states[:, j]]
                   for j, n in enumerate(state_names)},
        "controls": {n: [finite_or_none(float(v)) for v in controls[:, j]]
                     for j, n in enumerate(control_names)},
    }


def storage_record(path):
    """What the older Storage class (used by the GUI to load motions) reads."""
    storage = osim.Storage(path)
    labels = storage.getColumnLabels()
    time = osim.ArrayDouble()
    storage.getTimeColumn(time)
    return {"labels": [labels.get(i) for i in range(labels.getSize())],
            "size": storage.getSize(), "in_degrees": bool(storage.isInDegrees()),
            "time": [time.get(i) for i in range(time.getSize())]}


def read_back(path, model):
    table = osim.TimeSeriesTable(path)
    record = {**table_record(table), "metadata": metadata(table),
              "storage": storage_record(path)}
    if record["metadata"].get("inDegrees", "no") == "yes":
        record["radians"] = radians(path, model)
    if "num_states" in record["metadata"]:
        record["moco_trajectory"] = moco_record(path)
    return record


def arm_check(path, arm_file):
    """MocoTrajectory(file) checked against the arm model: compatible with a
    MocoProblem of the model (every state and control named), exported to a
    StatesTrajectory, and the muscle path lengths at its states."""
    model = osim.Model(arm_file)
    model.initSystem()
    study = osim.MocoStudy()
    study.updProblem().setModel(model)
    rep = study.updProblem().createRep()
    trajectory = osim.MocoTrajectory(path)
    compatible = trajectory.isCompatible(rep, False, True)
    states = trajectory.exportToStatesTrajectory(rep.getModelBase())
    model = rep.getModelBase()
    muscles = model.getMuscles()
    lengths = {muscles.get(i).getName(): [] for i in range(muscles.getSize())}
    values = {c: [] for c in ("r_shoulder_elev", "r_elbow_flex")}
    for k in range(states.getSize()):
        state = states.get(k)
        model.realizePosition(state)
        for i in range(muscles.getSize()):
            lengths[muscles.get(i).getName()].append(muscles.get(i).getLength(state))
        for c in values:
            values[c].append(model.getCoordinateSet().get(c).getValue(state))
    return {"compatible": bool(compatible), "num_states_trajectory": states.getSize(),
            "coordinate_values": values, "lengths": lengths}


FIELDS = {
    "files.<name>.time, labels, columns": "TimeSeriesTable(file): times, column labels and "
                                          "values as in the file (no unit conversion); "
                                          "null = NaN",
    "files.<name>.metadata": "the table's metadata as strings (header = the name line of "
                             "a version=1 Storage file)",
    "files.<name>.storage": "osim.Storage(file) (the class the GUI loads motions with): "
                            "column labels (with time), number of rows, isInDegrees, times",
    "files.<name>.radians": "inDegrees=yes files only: the columns after OpenSim's "
                            "TableProcessor + TabOpConvertDegreesToRadians with leg.osim",
    "files.<name>.moco_trajectory": "files with num_states: MocoTrajectory(file) state and "
                                    "control names, times and values",
    "files.symmuscle_arm.sto.arm_model_check": "MocoTrajectory(file).isCompatible with a "
        "MocoProblem of tests/data/osim/arm.osim (requireAccelerations false, "
        "throwOnError true), exportToStatesTrajectory, and at each of its states the "
        "coordinate values and the muscle path lengths (getLength)",
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="tests/data/storage")
    parser.add_argument("--arm", default="tests/data/osim/arm.osim",
                        help="the arm model (tools/opensim_arm.py) for symmuscle_arm.sto")
    args = parser.parse_args()
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    os.makedirs(args.out, exist_ok=True)
    model = leg_model()
    model.printToXML(os.path.join(args.out, "leg.osim"))
    model.initSystem()
    write_table(os.path.join(args.out, "opensim_table.sto"), degrees=False)
    write_table(os.path.join(args.out, "opensim_degrees.sto"), degrees=True)
    write_storage(os.path.join(args.out, "opensim_storage.mot"))
    write_moco(os.path.join(args.out, "opensim_moco.sto"))
    files = {}
    for name in sorted(os.listdir(args.out)):
        if name.startswith(("opensim_", "symmuscle_")) and name.endswith((".sto", ".mot")):
            files[name] = read_back(os.path.join(args.out, name), model)
            if name == "symmuscle_arm.sto":
                files[name]["arm_model_check"] = arm_check(os.path.join(args.out, name),
                                                           args.arm)
                print(f"  {name} against {args.arm}: compatible "
                      f"{files[name]['arm_model_check']['compatible']}")
            print(f"read {name}: {len(files[name]['time'])} rows, "
                  f"{len(files[name]['labels'])} columns, metadata {files[name]['metadata']}")
    output = {"header": provenance_header(
        SCRIPT, "OpenSim .sto/.mot files and what OpenSim reads from them and from the "
        "files symmuscle writes (tools/storage_samples.py).", FIELDS,
        model="leg.osim: pelvis_tx (slider x), height (slider y), hip_flexion_r (pin)"),
        "files": files}
    path = os.path.join(args.out, "opensim_storage.json")
    with open(path, "w") as f:
        json.dump(output, f, indent=1, allow_nan=False)
        f.write("\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
