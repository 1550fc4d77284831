"""Muscle replacement on an imported model, as OpenSim's
``DeGrooteFregly2016Muscle.replaceMuscles``: every Millard2012 and Thelen2003
muscle becomes a De Groote-Fregly (2016) muscle with the same path.

What is carried over (OpenSim 4.6's mapping, checked against
``tools/opensim_replaced_muscles.py``):

======================================  ==========================================
every replaced muscle                   max isometric force, optimal fibre length,
                                        tendon slack length, pennation at optimal,
                                        max contraction velocity, rigid tendon
                                        (``ignore_tendon_compliance``), activation
                                        dynamics on/off and its two time constants
Millard2012                             fibre damping, the passive curve's strain at
                                        one normalized force, the tendon curve's
                                        strain at one normalized force
Thelen2003                              ``FmaxMuscleStrain`` (passive), ``FmaxTendonStrain``
                                        (tendon); fibre damping 0
======================================  ==========================================

Everything else takes the De Groote muscle's defaults (active force width
scale 1, activation smoothing 0.1, passive force on, muscle-length state).
The excitation range of a replaced muscle is ``[minimum_activation, 1]``:
OpenSim's Millard and Thelen muscles set their ``min_control`` to their
activation floor, and Moco bounds excitations (and activations) by it.
"""

from __future__ import annotations

from ..materials import (DeGrooteFregly2016AxialMuscle, Millard2012AxialMuscle,
                         Thelen2003AxialMuscle)
from ..model import MechModel, Muscle

#: Muscle models :func:`replace_muscles` can replace with.
MUSCLE_MODELS = ("DeGrooteFregly2016",)


def _material_specific(material) -> dict:
    """The De Groote properties that depend on the replaced material's class."""
    if isinstance(material, Millard2012AxialMuscle):
        return {"fibre_damping": material.fibre_damping,
                "passive_fibre_strain_at_one_norm_force": material.passive_strain_at_one_norm_force,
                "tendon_strain_at_one_norm_force": material.tendon_strain_at_one_norm_force}
    return {"fibre_damping": 0.0,
            "passive_fibre_strain_at_one_norm_force": material.fmax_muscle_strain,
            "tendon_strain_at_one_norm_force": material.fmax_tendon_strain}


def degroote_material_of(muscle: Muscle) -> DeGrooteFregly2016AxialMuscle:
    """The De Groote-Fregly material that replaces the Millard2012 or
    Thelen2003 material of ``muscle`` (a model Muscle or MultiPointMuscle)."""
    old = muscle.material
    new = DeGrooteFregly2016AxialMuscle(old.max_iso_force, old.opt_fibre_length,
                                        old.tendon_slack_length, old.opt_pennation_angle)
    new.max_contraction_velocity = old.max_contraction_velocity
    new.rigid_tendon = old.rigid_tendon
    new.activation_time_constant = muscle.activation_time_constant
    new.deactivation_time_constant = muscle.deactivation_time_constant
    for name, value in _material_specific(old).items():
        setattr(new, name, value)
    return new


def replace_muscles(model: MechModel, muscle_model: str = "DeGrooteFregly2016") -> dict:
    """Replace, in place, the material of every muscle of ``model`` (a
    :class:`~symmuscle.model.MechModel`, e.g. from
    :func:`~symmuscle.opensim_io.read_osim_model`) that is a Millard2012 or
    Thelen2003 one by a :class:`~symmuscle.materials.DeGrooteFregly2016AxialMuscle`
    (see the module for what is carried over); the muscle's activation law
    becomes the De Groote one (OpenSim's activation floor is dropped).
    Other muscles (De Groote ones already) are left as they are.

    Returns ``{muscle name: (min excitation, max excitation)}`` of the
    replaced muscles: ``(minimum_activation, 1)``, the range Moco uses."""
    if muscle_model not in MUSCLE_MODELS:
        raise ValueError(f"muscle_model must be one of {MUSCLE_MODELS}, got {muscle_model!r}")
    ranges = {}
    for muscle in model.axial_springs():
        if not (isinstance(muscle, Muscle) and isinstance(
                muscle.material, (Millard2012AxialMuscle, Thelen2003AxialMuscle))):
            continue
        material = degroote_material_of(muscle)
        ranges[muscle.name] = (float(muscle.minimum_activation), 1.0)
        muscle.set_material(material)
        muscle.opensim_activation = False
        muscle.activation_smoothing = material.activation_dynamics_smoothing
    return ranges
