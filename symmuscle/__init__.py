"""symmuscle: ArtiSynth's point-to-point muscle, tendon and ligament materials as
CasADi expressions, for simulation, optimal control and C code generation."""

from . import curves, materials
from .materials import *  # noqa: F401,F403
from .model import AxialSpring, Muscle

__version__ = "0.1.0"
