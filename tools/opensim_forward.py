"""A muscle-driven forward simulation of an OpenSim model with constant
excitations, by OpenSim 4.6's Manager: the reference that
tools/check_osim_forward.py compares symmuscle's simulation of the same file with.

Runs only inside OpenSim's own virtual environment (never with ``casadi``)::

    /work/osim-venv/bin/python tools/opensim_forward.py MODEL.osim OUT.json
        [--excitation 0.3] [--excite NAME=VALUE ...] [--remove NAME ...]
        [--duration 1.0] [--accuracy 1e-8] [--inactive-wraps]
        [--write-model USED.osim]

Every muscle gets a constant excitation (``--excitation``, or per muscle
``--excite``) through a PrescribedController; ``--remove`` deletes forces
first and ``--inactive-wraps`` sets ``active`` false on every wrap object
(then ``--write-model`` writes the model actually simulated, for the
comparison to read).  Initial state: coordinates at their default values and
speeds, muscles at their ``default_activation``, fibres equilibrated
(``equilibrateMuscles``).  Integrator: the Manager's default
(RungeKuttaMerson) at ``--accuracy``; the error estimate is the largest
coordinate difference to a run at 1/100 of the accuracy.

Output (JSON): header, ``excitations``, ``initial_activation``,
``initial_fiber_length``, ``t``, ``q`` and ``qdot`` {coordinate: samples
every 0.01 s}, ``tendon_force`` and ``length`` (the path's) {muscle:
samples}, ``q_error_estimate``, ``wall_time_s`` (the run at ``--accuracy``,
initSystem and equilibration included).
"""

import argparse
import json
import os
import sys
import time

import opensim as osim

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from opensim_arm import coordinates_of  # noqa: E402
from opensim_provenance import provenance_header  # noqa: E402

SCRIPT = "tools/opensim_forward.py"
SAMPLE_INTERVAL = 0.01

FIELDS = {
    "excitations": "constant excitation per muscle",
    "initial_activation": "default_activation per muscle (the initial activation)",
    "initial_fiber_length": "fibre length after equilibrateMuscles (m)",
    "t": "sample times (s)",
    "q": "coordinate values (rad or m) at t",
    "qdot": "coordinate speeds at t",
    "tendon_force": "tendon force (N) at t",
    "length": "muscle path length (m) at t",
    "q_error_estimate": "max |q - q of a run at accuracy / 100| (rad or m)",
    "wall_time_s": "wall time of the run at the accuracy (s), initSystem included",
}


def muscles_of(model):
    muscles = model.getMuscles()
    return [muscles.get(i) for i in range(muscles.getSize())]


def edited(path, removed, inactive_wraps):
    """The model of ``path`` with the forces ``removed`` deleted and, if
    ``inactive_wraps``, every wrap object inactive."""
    model = osim.Model(path)
    forces = model.updForceSet()
    for name in removed:
        index = forces.getIndex(name)
        if index < 0:
            raise SystemExit(f"--remove: no force named {name!r}")
        forces.remove(index)
    if inactive_wraps:
        frames = [model.updGround()] + [model.updBodySet().get(i)
                                        for i in range(model.getBodySet().getSize())]
        for frame in frames:
            wraps = frame.upd_WrapObjectSet()
            for i in range(wraps.getSize()):
                wraps.get(i).set_active(False)
    return model


def prepare(path, removed, excitations, inactive_wraps=False):
    model = edited(path, removed, inactive_wraps)
    controller = osim.PrescribedController()
    controller.setName("constant_excitations")
    for muscle in muscles_of(model):
        controller.addActuator(muscle)
        controller.prescribeControlForActuator(muscle.getName(),
                                               osim.Constant(excitations[muscle.getName()]))
    model.addController(controller)
    return model


def simulate(model, duration, accuracy):
    state = model.initSystem()
    model.equilibrateMuscles(state)
    start = {"activation": {m.getName(): m.getActivation(state) for m in muscles_of(model)},
             "fiber_length": {m.getName(): m.getFiberLength(state) for m in muscles_of(model)}}
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(accuracy)
    manager.initialize(state)
    samples = {"t": [], "q": {}, "qdot": {}, "tendon_force": {}, "length": {}}
    steps = int(round(duration / SAMPLE_INTERVAL))
    for k in range(steps + 1):
        if k:
            state = manager.integrate(k * SAMPLE_INTERVAL)
        model.realizeDynamics(state)
        samples["t"].append(state.getTime())
        for c in coordinates_of(model):
            samples["q"].setdefault(c.getName(), []).append(c.getValue(state))
            samples["qdot"].setdefault(c.getName(), []).append(c.getSpeedValue(state))
        for m in muscles_of(model):
            samples["tendon_force"].setdefault(m.getName(), []).append(m.getTendonForce(state))
            samples["length"].setdefault(m.getName(), []).append(m.getLength(state))
    return start, samples


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="OpenSim model file (.osim)")
    parser.add_argument("out", help="reference JSON to write")
    parser.add_argument("--excitation", type=float, default=0.3,
                        help="constant excitation of every muscle (0.3)")
    parser.add_argument("--excite", nargs="*", default=[], metavar="NAME=VALUE",
                        help="per-muscle excitations")
    parser.add_argument("--remove", nargs="*", default=[], help="forces to delete first")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time (1 s)")
    parser.add_argument("--accuracy", type=float, default=1e-8,
                        help="integrator accuracy (1e-8)")
    parser.add_argument("--inactive-wraps", action="store_true",
                        help="make every wrap object inactive first")
    parser.add_argument("--write-model", help="write the simulated model (.osim) here")
    args = parser.parse_args()
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    names = [m.getName() for m in muscles_of(osim.Model(args.model))
             if m.getName() not in args.remove]
    excitations = {name: args.excitation for name in names}
    for item in args.excite:
        name, _, value = item.partition("=")
        if name not in excitations:
            parser.error(f"--excite: no muscle named {name!r}")
        excitations[name] = float(value)
    model = prepare(args.model, args.remove, excitations, args.inactive_wraps)
    if args.write_model:
        plain = edited(args.model, args.remove, args.inactive_wraps)
        plain.finalizeConnections()
        plain.printToXML(args.write_model)
    began = time.perf_counter()
    start, samples = simulate(model, args.duration, args.accuracy)
    wall_time = time.perf_counter() - began
    _, fine = simulate(prepare(args.model, args.remove, excitations, args.inactive_wraps),
                       args.duration, args.accuracy / 100)
    error = max(abs(a - b) for c in samples["q"] for a, b in zip(samples["q"][c],
                                                                 fine["q"][c]))
    output = {
        "header": provenance_header(
            SCRIPT, f"Forward simulation of {os.path.basename(args.model)} with constant "
            f"excitations (removed: {', '.join(args.remove) or 'none'}"
            f"{'; wrap objects inactive' if args.inactive_wraps else ''}), OpenSim's "
            f"Manager at accuracy {args.accuracy}.", FIELDS, accuracy=args.accuracy,
            integrator="RungeKuttaMerson", sample_interval=SAMPLE_INTERVAL,
            simulated_model=args.write_model or args.model),
        "excitations": excitations,
        "initial_activation": start["activation"],
        "initial_fiber_length": start["fiber_length"],
        **samples,
        "q_error_estimate": error,
        "wall_time_s": wall_time,
    }
    with open(args.out, "w") as f:
        json.dump(output, f, indent=1, allow_nan=False)
        f.write("\n")
    print(f"wrote {args.out}: q error estimate {error:.2e}, {wall_time:.2f} s")


if __name__ == "__main__":
    main()
