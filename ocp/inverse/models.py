"""Imported OpenSim models with the muscles ``MuscleRedundancyProblem`` needs."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable

from symmuscle.model import MechModel
from symmuscle.opensim_io import read_osim_model, replace_muscles


def degroote_inverse_model(model_path: str | os.PathLike, *, force_scale: float = 1.0,
                           width_scale: float = 1.0,
                           no_passive_force: bool | Iterable[str] = ()) -> MechModel:
    """The model of ``model_path`` with every muscle a DeGrooteFregly2016
    muscle with a compliant tendon whose normalized force is the state (as
    ``ModOpReplaceMusclesWithDeGrooteFregly2016`` and an implicit tendon
    compliance mode make it): maximum isometric forces times
    ``force_scale``, active force-length width scale ``width_scale``
    (``ModOpScaleActiveFiberForceCurveWidthDGF``), no passive fibre force for
    the muscles named in ``no_passive_force`` (True: all,
    ``ModOpIgnorePassiveFiberForcesDGF``).  Import warnings (visual
    geometry and the like) are silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = read_osim_model(model_path)
    replace_muscles(model, "DeGrooteFregly2016")
    passive_off = set() if no_passive_force is True else set(no_passive_force or ())
    for muscle in model.axial_springs():
        material = muscle.material
        material.rigid_tendon = False
        material.tendon_force_state = True
        material.max_iso_force = force_scale * material.max_iso_force
        material.active_force_width_scale = width_scale
        material.ignore_passive_fibre_force = no_passive_force is True or \
            muscle.name in passive_off
    return model
