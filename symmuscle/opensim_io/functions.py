"""OpenSim function elements as :mod:`symmuscle.model.path_functions` functions.

:func:`read_function` turns one element (``<SimmSpline name="function">``
with its ``x`` and ``y``, ...) into the matching function.  Elements read:

============================  =============================================
OpenSim element               symmuscle function (properties; default)
============================  =============================================
``Constant``                  :class:`Constant` (``value``; 0)
``LinearFunction``            :class:`LinearFunction` (``coefficients`` = slope
                              intercept; 1 0)
``PolynomialFunction``        :class:`PolynomialFunction` (``coefficients``,
                              highest power first; 0)
``SimmSpline``,               :class:`SimmSpline` (``x``, ``y``): OpenSim reads a
``NaturalCubicSpline``        NaturalCubicSpline as a SimmSpline
``PiecewiseLinearFunction``   :class:`PiecewiseLinearFunction` (``x``, ``y``)
``MultiplierFunction``        :class:`MultiplierFunction` (``function`` holding one
                              function element, nested; ``scale``; 1)
============================  =============================================

Anything else is a ``ValueError`` naming the element and where it was found.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
from numpy.typing import ArrayLike

from ..model.path_functions import (Constant, LinearFunction, MultiplierFunction,
                                    PathFunction, PiecewiseLinearFunction, PolynomialFunction,
                                    SimmSpline)

FUNCTION_TAGS = ("Constant", "LinearFunction", "PolynomialFunction", "SimmSpline",
                 "NaturalCubicSpline", "PiecewiseLinearFunction", "MultiplierFunction")


def numbers(element: ET.Element, tag: str, where: str,
            default: ArrayLike | None = None, count: int | None = None) -> np.ndarray:
    """The numbers of child ``tag`` of ``element`` (``default`` when it is
    absent; ``ValueError`` naming ``where`` if unreadable or, with ``count``,
    of another length)."""
    child = element.find(tag)
    if child is None or not (child.text or "").strip():
        if default is None:
            raise ValueError(f"{where}: <{element.tag}> has no <{tag}>")
        return np.asarray(default, dtype=float)
    text = child.text.strip()
    try:
        values = np.asarray(text.split(), dtype=float)
    except ValueError:
        raise ValueError(f"{where}: <{tag}> of <{element.tag}> must hold numbers, got "
                         f"{text!r}") from None
    if count is not None and values.size != count:
        raise ValueError(f"{where}: <{tag}> of <{element.tag}> must hold {count} number(s), "
                         f"got {text!r}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{where}: <{tag}> of <{element.tag}> must be finite, got {text!r}")
    return values


def read_function(element: ET.Element, where: str) -> PathFunction:
    """The function of an OpenSim function element (see the module table).

    ``where`` names the owner in error messages (e.g.
    ``"model.osim: CustomJoint 'knee_r' translation1"``).
    """
    tag = element.tag
    label = f"{where}: {tag}"
    try:
        if tag == "Constant":
            return Constant(numbers(element, "value", label, [0.0], 1)[0])
        if tag == "LinearFunction":
            return LinearFunction(*numbers(element, "coefficients", label, [1.0, 0.0], 2))
        if tag == "PolynomialFunction":
            return PolynomialFunction(numbers(element, "coefficients", label, [0.0]))
        if tag in ("SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction"):
            cls = PiecewiseLinearFunction if tag == "PiecewiseLinearFunction" else SimmSpline
            return cls(numbers(element, "x", label), numbers(element, "y", label))
        if tag == "MultiplierFunction":
            holder = element.find("function")
            inner = [] if holder is None else list(holder)
            if len(inner) != 1:
                raise ValueError(f"{label}: <function> must hold exactly one function element, "
                                 f"got {len(inner)}")
            return MultiplierFunction(read_function(inner[0], f"{where} (multiplied)"),
                                      numbers(element, "scale", label, [1.0], 1)[0])
    except ValueError as error:
        message = str(error)
        raise ValueError(message if message.startswith(where) else f"{label}: {message}") \
            from None
    raise ValueError(f"{label} {element.get('name', '')!r} is not a supported function "
                     f"(supported: {', '.join(FUNCTION_TAGS)})")
