"""Build a small leg with external loads with the OpenSim API, and write the
generalized forces OpenSim's inverse dynamics gives with them: reference data
for ``read_external_loads`` and the ExternalForce component.

Runs only in OpenSim's own virtual environment. From the repository root::

    /work/osim-venv/bin/python tools/opensim_external_loads.py --out tests/data

Writes into ``tests/data/osim/``: ``loads_leg.osim``; ``loads_leg.mot`` (12
rows: OpenSim splines the columns as natural cubic splines) with
``loads_leg.xml``; ``loads_leg_linear.mot`` (3 rows: piecewise linear) with
``loads_leg_linear.xml``; and ``tests/data/opensim_external_loads.json``.

The model (gravity -y, no forces of its own): ``pelvis`` on a PlanarJoint,
``thigh`` on a GimbalJoint hip, ``shank`` on a PinJoint knee with an oblique
axis, ``foot`` on a PinJoint ankle, a massless ``plate`` welded to the foot
with a rotated offset; every body has its mass centre off its origin and
an inertia with products.  The loads:

* ``right`` on the foot: force, point and torque in ground (as ground
  reaction force files have them);
* ``shin`` on the shank: force expressed in the thigh, point in the shank;
* ``plate`` on the massless plate: force and torque in the plate, point in
  the foot;
* ``twist`` on the pelvis: a torque in ground only.

For each data file and each of 6 (time, pose) cases (random coordinate
values, speeds and accelerations; times between and at samples, the ends
included) the JSON holds the generalized forces of OpenSim's
``InverseDynamicsSolver`` with the loads (``with_loads``) and without them
(``without_loads``), per coordinate; and each load's force, point and
torque at the case's time (``getForceAtTime`` etc., in their frames).
"""

import argparse
import json
import os

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_external_loads.py"
GRAVITY = (0.0, -9.80665, 0.0)
LOADS = [  # name, applied to, force in, point in, force id, point id, torque id
    ("right", "foot", "ground", "ground", "ground_force_v", "ground_force_p", "ground_torque_"),
    ("shin", "shank", "thigh", "shank", "shin_force_", "shin_point_", ""),
    ("plate", "plate", "plate", "foot", "plate_f", "plate_p", "plate_m"),
    ("twist", "pelvis", "ground", "ground", "", "", "twist_torque_"),
]


def vec(values):
    return osim.Vec3(*values)


def body(model, name, mass, com, inertia):
    b = osim.Body(name, mass, vec(com), osim.Inertia(*inertia))
    model.addBody(b)
    return b


def build():
    model = osim.Model()
    model.setName("loads_leg")
    model.setGravity(vec(GRAVITY))
    ground = model.getGround()
    pelvis = body(model, "pelvis", 10.0, (0.02, 0.05, -0.01),
                  (0.1, 0.09, 0.08, 0.01, -0.005, 0.002))
    thigh = body(model, "thigh", 7.0, (0.01, -0.18, 0.02),
                 (0.12, 0.03, 0.11, 0.004, 0.002, -0.003))
    shank = body(model, "shank", 3.5, (-0.01, -0.2, 0.005),
                 (0.05, 0.01, 0.05, -0.002, 0.001, 0.0015))
    foot = body(model, "foot", 1.2, (0.05, -0.02, 0.01),
                (0.004, 0.006, 0.005, 0.0004, -0.0002, 0.0003))
    plate = body(model, "plate", 0.0, (0, 0, 0), (0, 0, 0, 0, 0, 0))
    joints = [
        osim.PlanarJoint("ground_pelvis", ground, vec((0, 0.9, 0)), vec((0, 0, 0)), pelvis,
                         vec((0, 0, 0)), vec((0, 0, 0))),
        osim.GimbalJoint("hip", pelvis, vec((-0.05, -0.07, 0.08)), vec((0.1, -0.2, 0.05)), thigh,
                         vec((0, 0.02, 0)), vec((0, 0, 0))),
        osim.PinJoint("knee", thigh, vec((0.0, -0.4, 0.0)), vec((0.2, 0.3, 0.0)), shank,
                      vec((0.0, 0.01, 0.0)), vec((0.2, 0.3, 0.0))),
        osim.PinJoint("ankle", shank, vec((0.0, -0.42, 0.0)), vec((0.0, 0.0, 0.1)), foot,
                      vec((-0.05, 0.03, 0.0)), vec((0.0, 0.0, 0.0))),
        osim.WeldJoint("foot_plate", foot, vec((0.1, -0.04, 0.02)), vec((0.3, -0.1, 0.2)), plate,
                       vec((0.0, 0.0, 0.0)), vec((0.0, 0.0, 0.0))),
    ]
    for joint in joints:
        model.addJoint(joint)
    names = {"ground_pelvis": ["pelvis_tilt", "pelvis_tx", "pelvis_ty"],
             "hip": ["hip_rx", "hip_ry", "hip_rz"], "knee": ["knee_angle"],
             "ankle": ["ankle_angle"]}
    for joint in joints:
        for k, name in enumerate(names.get(joint.getName(), [])):
            joint.upd_coordinates(k).setName(name)
    model.finalizeConnections()
    return model


def columns(time, rng):
    """Smooth load samples plus noise: {label: values}."""
    data = {}
    for name, _, _, _, force_id, point_id, torque_id in LOADS:
        for identifier, scale, offset in ((force_id, 300.0, (20.0, 500.0, -10.0)),
                                          (point_id, 0.05, (0.1, 0.02, 0.03)),
                                          (torque_id, 4.0, (1.0, -2.0, 0.5))):
            if not identifier:
                continue
            for axis, base in zip("xyz", offset):
                frequency = rng.uniform(2.0, 8.0)
                wave = np.sin(frequency * time + rng.uniform(0, 6))
                data[f"{identifier}{axis}"] = base + scale * (
                    wave + 0.1 * rng.normal(size=time.size))
    return data


def write_mot(path, name, time, data):
    labels = ["time"] + list(data)
    with open(path, "w") as stream:
        stream.write(f"{name}\nversion=1\nnRows={time.size}\nnColumns={len(labels)}\n"
                     "inDegrees=no\nendheader\n")
        stream.write("\t".join(labels) + "\n")
        for i, t in enumerate(time):
            row = [repr(float(t))] + [repr(float(data[k][i])) for k in data]
            stream.write("\t".join(row) + "\n")


def write_loads(path, datafile):
    loads = osim.ExternalLoads()
    loads.setName(os.path.splitext(os.path.basename(path))[0])
    loads.setDataFileName(datafile)
    for name, applied, force_in, point_in, force_id, point_id, torque_id in LOADS:
        force = osim.ExternalForce()
        force.setName(name)
        force.set_applied_to_body(applied)
        force.set_force_expressed_in_body(force_in)
        force.set_point_expressed_in_body(point_in)
        if force_id:
            force.set_force_identifier(force_id)
        if point_id:
            force.set_point_identifier(point_id)
        if torque_id:
            force.set_torque_identifier(torque_id)
        loads.cloneAndAppend(force)
    loads.printToXML(path)


def speed_order(model, state):
    """The coordinates' names in the order of the state's speeds U."""
    order = [None] * state.getNU()
    for coordinate in model.getCoordinateSet():
        state.updU().setToZero()
        coordinate.setSpeedValue(state, 1.0)
        u = [state.getU().get(i) for i in range(state.getNU())]
        order[int(np.argmax(u))] = coordinate.getName()
    return order


def inverse_dynamics(model, cases):
    state = model.initSystem()
    order = speed_order(model, state)
    solver = osim.InverseDynamicsSolver(model)
    results = []
    for case in cases:
        state.setTime(case["time"])
        for name in order:
            coordinate = model.getCoordinateSet().get(name)
            coordinate.setValue(state, case["q"][name], False)
            coordinate.setSpeedValue(state, case["u"][name])
        udot = osim.Vector(len(order), 0.0)
        for i, name in enumerate(order):
            udot.set(i, case["udot"][name])
        tau = solver.solve(state, udot)
        results.append({name: tau.get(i) for i, name in enumerate(order)})
    return results


def load_values(model, cases):
    loads = [c for c in model.getComponentsList() if c.getConcreteClassName() == "ExternalForce"]
    out = []
    for case in cases:
        entry = {}
        for component in loads:
            force = osim.ExternalForce.safeDownCast(component)
            values = {}
            t = case["time"]
            if force.appliesForce():
                values["force"] = list(force.getForceAtTime(t).to_numpy())
            if force.specifiesPoint():
                values["point"] = list(force.getPointAtTime(t).to_numpy())
            if force.appliesTorque():
                values["torque"] = list(force.getTorqueAtTime(t).to_numpy())
            entry[force.getName()] = values
        out.append(entry)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="tests/data")
    args = parser.parse_args()
    folder = os.path.join(args.out, "osim")
    os.makedirs(folder, exist_ok=True)
    model = build()
    model_path = os.path.join(folder, "loads_leg.osim")
    model.printToXML(model_path)
    rng = np.random.default_rng(2026)
    coordinates = [c.getName() for c in model.getCoordinateSet()]
    tables = {"spline": ("loads_leg", np.linspace(0.0, 0.55, 12)),
              "linear": ("loads_leg_linear", np.array([0.1, 0.25, 0.32]))}
    out = provenance_header(
        SCRIPT, "OpenSim inverse dynamics of tests/data/osim/loads_leg.osim with the external "
        "loads of loads_leg.xml (12 rows) and loads_leg_linear.xml (3 rows)",
        {"tables.NAME.cases[k]": "time, q, u, udot (per coordinate: rad, m, per s, per s^2)",
         "tables.NAME.with_loads[k]": "InverseDynamicsSolver generalized forces with the loads",
         "tables.NAME.without_loads[k]": "the same without the loads",
         "tables.NAME.load_values[k]": "each load's force, point, torque at the case's time "
                                       "(getForceAtTime etc., in the frames they are "
                                       "expressed in)"},
        gravity=list(GRAVITY), tables={})
    for key, (stem, time) in tables.items():
        write_mot(os.path.join(folder, f"{stem}.mot"), stem, time, columns(time, rng))
        write_loads(os.path.join(folder, f"{stem}.xml"), f"{stem}.mot")
        t0, t1 = float(time[0]), float(time[-1])
        times = [t0, t0 + 0.37 * (t1 - t0), float(time[1]), t0 + 0.81 * (t1 - t0),
                 t0 + 0.5 * (t1 - t0), t1]
        cases = [{"time": t,
                  "q": {c: float(rng.uniform(-0.2, 0.2)) if c in ("pelvis_tx", "pelvis_ty")
                        else float(rng.uniform(-0.9, 0.9)) for c in coordinates},
                  "u": {c: float(rng.uniform(-2, 2)) for c in coordinates},
                  "udot": {c: float(rng.uniform(-5, 5)) for c in coordinates}} for t in times]
        without = inverse_dynamics(osim.Model(model_path), cases)
        loaded = osim.Model(model_path)
        loaded.addModelComponent(osim.ExternalLoads(os.path.join(folder, f"{stem}.xml"), True))
        loaded.finalizeConnections()
        with_loads = inverse_dynamics(loaded, cases)
        out["tables"][key] = {"xml": f"osim/{stem}.xml", "cases": cases,
                              "with_loads": with_loads, "without_loads": without,
                              "load_values": load_values(loaded, cases)}
    path = os.path.join(args.out, "opensim_external_loads.json")
    with open(path, "w") as stream:
        json.dump(out, stream, indent=1)
    print(f"wrote {model_path} and {path}")


if __name__ == "__main__":
    main()
