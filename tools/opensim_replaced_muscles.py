"""The muscles of OpenSim models after OpenSim's
``DeGrooteFregly2016Muscle.replaceMuscles``: the reference that
``symmuscle.opensim_io.replace_muscles`` is tested against.

Runs only inside OpenSim's own virtual environment (never with ``casadi``)::

    /work/opensim-venv/bin/python tools/opensim_replaced_muscles.py OUT.json MODEL.osim ...

Muscles of other classes than Millard2012EquilibriumMuscle and
Thelen2003Muscle are kept as they are (``allowUnsupportedMuscles``), as
symmuscle's replacement keeps them.
"""

import argparse
import json
import os
import sys

import opensim as osim

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from opensim_provenance import provenance_header  # noqa: E402

SCRIPT = "tools/opensim_replaced_muscles.py"

#: DeGrooteFregly2016Muscle property -> getter
PROPERTIES = ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
              "pennation_angle_at_optimal", "max_contraction_velocity",
              "ignore_tendon_compliance", "ignore_activation_dynamics",
              "activation_time_constant", "deactivation_time_constant",
              "activation_dynamics_smoothing", "fiber_damping",
              "tendon_strain_at_one_norm_force", "passive_fiber_strain_at_one_norm_force",
              "active_force_width_scale", "ignore_passive_fiber_force",
              "tendon_compliance_dynamics_mode", "default_activation")


def replaced(path):
    """{muscle: {property: value}} after replaceMuscles, with each muscle's
    class before the replacement."""
    model = osim.Model(path)
    model.finalizeConnections()
    before = {m.getName(): m.getConcreteClassName() for m in model.getMuscles()}
    osim.DeGrooteFregly2016Muscle.replaceMuscles(model, True)
    out = {}
    for muscle in model.getMuscles():
        dgf = osim.DeGrooteFregly2016Muscle.safeDownCast(muscle)
        values = {name: getattr(dgf, "get_" + name)() for name in PROPERTIES}
        values.update(min_control=dgf.getMinControl(), max_control=dgf.getMaxControl(),
                      class_before=before[muscle.getName()])
        out[muscle.getName()] = values
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("output")
    parser.add_argument("models", nargs="+")
    args = parser.parse_args()
    result = provenance_header(
        SCRIPT, "Properties of every muscle after DeGrooteFregly2016Muscle.replaceMuscles"
        "(model, allowUnsupportedMuscles=True)",
        {"models": "{model file name: {muscle: {DeGrooteFregly2016Muscle property: value, "
                   "min_control, max_control, class_before}}}"})
    result["models"] = {os.path.basename(p): replaced(p) for p in args.models}
    with open(args.output, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
