"""ArtiSynth's point-to-point materials (manual section 4.5) as CasADi expressions."""

from .base import AxialMaterial, ScaledMuscleMaterial
from .blemker import BlemkerAxialMuscle
from .degroote2016 import DeGrooteFregly2016AxialMuscle
from .equilibrium import EquilibriumAxialMuscle
from .ligament import Blankevoort1991AxialLigament
from .linear import LinearAxialMaterial, SimpleAxialMuscle
from .millard2012 import Millard2012AxialMuscle
from .properties import Property, Range
from .simple_muscles import ConstantAxialMuscle, LinearAxialMuscle, PeckAxialMuscle
from .tendons import Millard2012AxialTendon, TendonMaterial, Thelen2003AxialTendon
from .thelen2003 import Thelen2003AxialMuscle

__all__ = [
    "AxialMaterial", "ScaledMuscleMaterial", "Property", "Range",
    "LinearAxialMaterial", "SimpleAxialMuscle",
    "ConstantAxialMuscle", "LinearAxialMuscle", "PeckAxialMuscle", "BlemkerAxialMuscle",
    "TendonMaterial", "Millard2012AxialTendon", "Thelen2003AxialTendon",
    "Blankevoort1991AxialLigament",
    "EquilibriumAxialMuscle", "Millard2012AxialMuscle", "Thelen2003AxialMuscle",
    "DeGrooteFregly2016AxialMuscle",
]
