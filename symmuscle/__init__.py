"""symmuscle: ArtiSynth's point-to-point muscle, tendon and ligament materials as
CasADi expressions, for simulation, optimal control and C code generation.

The materials are importable from the top level (``symmuscle.Millard2012AxialMuscle``);
``symmuscle.model`` has the mechanical components and ``symmuscle.simulation``
the simulator.
"""

from . import curves, materials
from .materials import *  # noqa: F401,F403
from .materials import __all__ as _materials
from .model import AxialSpring, FrameMarker, MechModel, Muscle, Particle, RigidBody
from .simulation import simulate

__version__ = "0.1.0"

__all__ = ["curves", "materials", "AxialSpring", "Muscle", "MechModel", "Particle",
           "RigidBody", "FrameMarker", "simulate", *_materials]
