"""Helpers of the scripts that run OpenSim Moco (``moco_*.py``).

They run only inside OpenSim's own virtual environment, so nothing here
imports casadi or symmuscle.
"""

import datetime
import os
import sys
import tempfile

import opensim as osim


def provenance(benchmark: str) -> dict:
    """Where a result comes from: the script, OpenSim's version and build, when,
    Python's version and the number of CPUs."""
    return {
        "benchmark": benchmark,
        "opensim_version": osim.__version__,
        "opensim_build": osim.GetVersionAndDate(),
        "generated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "cpu_count": os.cpu_count(),
    }


def trajectory(solution, derivatives: bool = False) -> dict:
    """Times, states and controls of a MocoSolution as plain lists (and, with
    ``derivatives``, its derivative variables: implicit accelerations and
    tendon-force rates)."""
    out = {"time": [solution.getTime()[i] for i in range(solution.getNumTimes())],
           "states": {name: [float(v) for v in solution.getStateMat(name)]
                      for name in solution.getStateNames()},
           "controls": {name: [float(v) for v in solution.getControlMat(name)]
                        for name in solution.getControlNames()}}
    if derivatives:
        out["derivatives"] = {name: [float(v) for v in solution.getDerivativeMat(name)]
                              for name in solution.getDerivativeNames()}
    return out


def in_scratch_directory(function, *args):
    """``function(*args)`` run in a temporary working directory (Moco may write
    files into the current one)."""
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as scratch:
        os.chdir(scratch)
        try:
            return function(*args)
        finally:
            os.chdir(cwd)


def degroote_muscles(model, force_scale: float = 1.0, width_scale: float = 1.0,
                     no_passive_force=()):
    """Replace ``model``'s muscles by DeGrooteFregly2016 muscles with activation
    dynamics and an implicit compliant tendon, excitations from 0, maximum
    isometric forces times ``force_scale``, active force-length width scale
    ``width_scale``, no passive fibre force for the muscles named in
    ``no_passive_force`` (True: all)."""
    model.finalizeConnections()
    osim.DeGrooteFregly2016Muscle().replaceMuscles(model)
    muscles = model.updMuscles()
    for i in range(muscles.getSize()):
        muscle = muscles.get(i)
        muscle.setMinControl(0.0)
        muscle.set_ignore_activation_dynamics(False)
        muscle.set_ignore_tendon_compliance(False)
        muscle.set_max_isometric_force(force_scale * muscle.get_max_isometric_force())
        dgf = osim.DeGrooteFregly2016Muscle.safeDownCast(muscle)
        dgf.set_active_force_width_scale(width_scale)
        dgf.set_tendon_compliance_dynamics_mode("implicit")
        if no_passive_force is True or muscle.getName() in no_passive_force:
            dgf.set_ignore_passive_fiber_force(True)
    return model
