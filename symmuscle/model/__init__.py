"""Mechanical components."""

from .axial_spring import AxialSpring, Muscle

__all__ = ["AxialSpring", "Muscle"]
