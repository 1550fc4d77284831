"""Small models for the controllers' examples, tests, benchmarks and the
``codegen`` command.

* ``"demo"`` (:func:`build_demo_model`): a 1 kg particle in the x-y plane
  held by four rigid-tendon Millard2012 muscles from anchors at
  (+-0.25, 0, 0) and (0, +-0.25, 0); no gravity.  At rest every muscle is at
  its optimal fibre length.
* ``"compliant"`` (:func:`build_compliant_model`): a 1 kg particle on the x
  axis between two Millard2012 muscles with compliant tendons (their muscle
  lengths are states); no gravity.

:func:`figure_eight` is a smooth target trajectory for the demo particle.
"""

from __future__ import annotations

import math

import numpy as np

from ..materials import Millard2012AxialMuscle
from ..model import MechModel, Muscle, Particle, equilibrium_muscle_length

#: Anchor positions of the demo model's four muscles.
DEMO_ANCHORS = {"east": (0.25, 0.0, 0.0), "west": (-0.25, 0.0, 0.0),
                "north": (0.0, 0.25, 0.0), "south": (0.0, -0.25, 0.0)}


def demo_muscle_material(rigid_tendon: bool = True) -> Millard2012AxialMuscle:
    """Millard2012: Fo 40 N, lo 0.15 m, T 0.1 m, fibre damping 0.1."""
    material = Millard2012AxialMuscle(40.0, 0.15, 0.1, 0.0)
    material.rigid_tendon = rigid_tendon
    material.fibre_damping = 0.1
    return material


def build_demo_model(excitation: float = 0.2) -> MechModel:
    """The four-muscle particle (see the module documentation)."""
    mech = MechModel("demo")
    mech.set_gravity(0, 0, 0)
    mass = mech.add_particle(Particle("mass", 1.0, 0.0, 0.0, 0.0))
    for name, position in DEMO_ANCHORS.items():
        anchor = mech.add_particle(Particle(f"{name}_anchor", 1.0, *position))
        anchor.set_dynamic(False)
        muscle = Muscle(name)
        muscle.set_material(demo_muscle_material())
        muscle.set_excitation(excitation)
        mech.attach_axial_spring(anchor, mass, muscle)
    return mech


def build_compliant_model(excitation: float = 0.2, width: float = 0.6) -> MechModel:
    """A particle between two compliant-tendon Millard2012 muscles (Fo 100 N,
    lo 0.1 m, T 0.2 m) from anchors at x = 0 and x = ``width``."""
    mech = MechModel("compliant")
    mech.set_gravity(0, 0, 0)
    mass = mech.add_particle(Particle("mass", 1.0, width / 2, 0.0, 0.0))
    for name, x in (("left", 0.0), ("right", width)):
        anchor = mech.add_particle(Particle(f"{name}_anchor", 1.0, x, 0.0, 0.0))
        anchor.set_dynamic(False)
        muscle = Muscle(name)
        material = Millard2012AxialMuscle(100.0, 0.1, 0.2, 0.0)
        material.fibre_damping = 0.1
        muscle.set_material(material)
        muscle.set_excitation(excitation)
        muscle.set_muscle_length(equilibrium_muscle_length(material, width / 2, excitation))
        mech.attach_axial_spring(anchor, mass, muscle)
    return mech


def figure_eight(t: float, amplitude: float = 0.04, period: float = 2.0) -> np.ndarray:
    """A figure eight through the origin: (A sin(w t), A/2 sin(2 w t), 0), w = 2 pi / period."""
    w = 2 * math.pi / period
    return np.array([amplitude * math.sin(w * t), 0.5 * amplitude * math.sin(2 * w * t), 0.0])


MODELS = {"demo": build_demo_model, "compliant": build_compliant_model}


def build_model(name: str) -> MechModel:
    """One of :data:`MODELS` by name."""
    if name not in MODELS:
        raise ValueError(f"model must be one of {sorted(MODELS)}, got {name!r}")
    return MODELS[name]()
