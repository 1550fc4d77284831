"""Functions of one coordinate value, as OpenSim's ``Constant``,
``LinearFunction`` and ``PolynomialFunction``.

They give the local coordinates of a :class:`~symmuscle.model.paths.MovingPathPoint`
(and later joint transforms).  Each is a callable ``f(x)`` that accepts a
float, a NumPy array (elementwise) or a CasADi SX/MX and returns the same
kind, so a path length stays one symbolic expression; ``f.derivative(x)`` is
the exact first derivative.
"""

from __future__ import annotations

import numpy as np

from .points import finite_number


class PathFunction:
    """Base class: a scalar function of one coordinate value."""

    def __call__(self, x):
        raise NotImplementedError

    def derivative(self, x):
        raise NotImplementedError


class PolynomialFunction(PathFunction):
    """``PolynomialFunction(coefficients)``: sum of c_k x^(n-k), highest power first
    (OpenSim's order: ``[1, 2, 3]`` is x^2 + 2x + 3), evaluated by Horner's rule."""

    def __init__(self, coefficients):
        coefficients = [coefficients] if np.ndim(coefficients) == 0 else list(coefficients)
        if not coefficients:
            raise ValueError("PolynomialFunction.coefficients must hold at least one number")
        self.coefficients = tuple(finite_number(c, "PolynomialFunction.coefficients entry")
                                  for c in coefficients)

    def __call__(self, x):
        value = 0.0 * x + self.coefficients[0]
        for c in self.coefficients[1:]:
            value = value * x + c
        return value

    def derivative(self, x):
        degree = len(self.coefficients) - 1
        value = 0.0 * x
        for k, c in enumerate(self.coefficients[:-1]):
            value = value * x + (degree - k) * c
        return value

    def __repr__(self):
        return f"PolynomialFunction({list(self.coefficients)!r})"


class LinearFunction(PolynomialFunction):
    """``LinearFunction(slope=1, intercept=0)``: slope * x + intercept (OpenSim's
    ``coefficients = "slope intercept"``)."""

    def __init__(self, slope=1.0, intercept=0.0):
        super().__init__([finite_number(slope, "LinearFunction.slope"),
                          finite_number(intercept, "LinearFunction.intercept")])

    @property
    def slope(self) -> float:
        return self.coefficients[0]

    @property
    def intercept(self) -> float:
        return self.coefficients[1]

    def __repr__(self):
        return f"LinearFunction({self.slope!r}, {self.intercept!r})"


class Constant(PolynomialFunction):
    """``Constant(value=0)``: the same value for every x."""

    def __init__(self, value=0.0):
        super().__init__([finite_number(value, "Constant.value")])

    @property
    def value(self) -> float:
        return self.coefficients[0]

    def __repr__(self):
        return f"Constant({self.value!r})"


def as_path_function(f, name) -> PathFunction:
    """A number becomes a :class:`Constant`; a callable is used as given."""
    if isinstance(f, (int, float, np.floating, np.integer)):
        return Constant(f)
    if not callable(f):
        raise ValueError(f"{name} must be a number or a function of the coordinate value, "
                         f"got {f!r}")
    return f
