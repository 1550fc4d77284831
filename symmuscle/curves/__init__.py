"""Scalar curve primitives: ArtiSynth's cubic Hermite spline and the
Millard2012, Thelen2003, Blemker and DeGrooteFregly2016 curves.  Each curve accepts floats, NumPy
arrays and CasADi SX/MX and returns the same kind."""

from . import blemker, degroote2016, millard2012, thelen2003
from .hermite import CubicHermiteSpline1d

__all__ = ["CubicHermiteSpline1d", "millard2012", "thelen2003", "blemker", "degroote2016"]
