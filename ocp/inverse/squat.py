"""MocoInverse on opensim-core's exampleSquatToStand, posed as
``benchmarks/moco_inverse_squat.py`` gives it to Moco: the model
``squatToStand_3dof9musc.osim`` (not part of this project) with every muscle
a DeGrooteFregly2016 muscle with activation dynamics and a compliant tendon
whose normalized force is the state, twice the file's maximum isometric
forces, an active force-length width scale of 1.5, the soleus without
passive fibre force, excitations in [0, 1]; reserves of optimal force 2 on
every coordinate; the kinematics low-pass filtered at 6 Hz; 0 to 1 s, mesh
interval 0.05 s, tolerances 1e-4; squared activations minimized too.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from symmuscle.model import MechModel

from .models import degroote_inverse_model
from .problem import MuscleRedundancyProblem, reserve_name

#: The example's settings (``INVERSE`` of ``benchmarks/moco_inverse_squat.py``).
SETTINGS = {"mesh_interval": 0.05, "tolerance": 1e-4, "reserve_optimal_force": 2.0,
            "width_scale": 1.5, "force_scale": 2.0, "lowpass_cutoff": 6.0,
            "initial_time": 0.0, "final_time": 1.0}
NO_PASSIVE_FORCE = ("soleus_r",)


def squat_inverse_model(model_path: str | os.PathLike) -> MechModel:
    """The imported model with its muscles processed as the example does."""
    return degroote_inverse_model(model_path, force_scale=SETTINGS["force_scale"],
                                  width_scale=SETTINGS["width_scale"],
                                  no_passive_force=NO_PASSIVE_FORCE)


def squat_inverse_problem(model: str | os.PathLike | MechModel,
                          kinematics_path: str | os.PathLike,
                          **options: Any) -> MuscleRedundancyProblem:
    """The example's :class:`MuscleRedundancyProblem` (``options`` override
    keyword arguments) on ``model``: the path of ``squatToStand_3dof9musc.osim``,
    or :func:`squat_inverse_model`'s result."""
    arguments = dict(reserves=SETTINGS["reserve_optimal_force"],
                     initial_time=SETTINGS["initial_time"], final_time=SETTINGS["final_time"],
                     mesh_interval=SETTINGS["mesh_interval"], tolerance=SETTINGS["tolerance"],
                     minimize_sum_squared_activations=True, excitation_bounds=(0.0, 1.0),
                     lowpass_cutoff=SETTINGS["lowpass_cutoff"])
    arguments.update(options)
    if not isinstance(model, MechModel):
        model = squat_inverse_model(model)
    return MuscleRedundancyProblem(model, kinematics_path, **arguments)


def moco_solution_check(problem: MuscleRedundancyProblem, moco_solution: Mapping) -> dict:
    """Moco's solution (``benchmarks/moco_inverse_squat.py``'s ``solution``, at
    the same points) seen by our problem: its effort terms by our goals'
    quadrature (to check they are Moco's) and, per coordinate, the largest
    residual of our equations of motion under its tendon forces and reserves
    (N m): how far the two models' mechanics are apart."""
    states, controls = moco_solution["states"], moco_solution["controls"]
    times = np.asarray(moco_solution["time"], dtype=float)
    if times.shape != problem.times.shape or np.max(np.abs(times - problem.times)) > 1e-9:
        raise ValueError("Moco's solution is not on the problem's points")
    muscles = [m.name for m in problem.muscles]
    a = np.array([states[f"/forceset/{m}/activation"] for m in muscles])
    ft = np.array([states[f"/forceset/{m}/normalized_tendon_force"] for m in muscles])
    e = np.array([controls[f"/forceset/{m}"] for m in muscles])
    reserves = np.array([controls[f"/forceset/{reserve_name(problem.model, c)}"]
                         for c in problem.reserves])
    weights = problem.quadrature_weights()
    forces = np.array([m.material.max_iso_force for m in problem.muscles])
    mech = problem.mechanics()
    if problem.actuators:
        raise ValueError("the squat model has no actuators besides the reserves")
    gains = problem.control_gains(mech)
    residual = np.array([mech.required[k] + mech.tension_gains[k] @ (forces * ft[:, k])
                         + gains[k] @ reserves[:, k] for k in range(len(times))])
    return {"excitation_effort": float(weights @ ((e ** 2).sum(0) + problem.reserves_weight
                                                   * (reserves ** 2).sum(0))),
            "activation_effort": float(weights @ (a ** 2).sum(0)),
            "our_motion_residual_on_moco_solution_nm": dict(zip(
                problem.coordinates, (float(v) for v in np.max(np.abs(residual), axis=0)))),
            "residual_by_time_nm": {c: residual[:, j].tolist()
                                    for j, c in enumerate(problem.coordinates)}}
