"""Material properties: ArtiSynth's names in snake_case, defaults, and range checks.

A :class:`Property` is a descriptor.  Setting it checks the value against its
allowed range and raises ``ValueError`` naming the property and the range; the
old value is kept when the check fails.  Numbers must be real numbers (not
strings, not booleans) and finite: no property of the package gives infinity
a meaning, so a :class:`Range` excludes NaN and +-inf unless it is built with
``infinite=True``.  Switches (``kind=bool``) accept only ``True`` and
``False``.  Properties may also be set to CasADi symbols (for parameter
estimation); symbols are not range-checked.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import casadi as ca
import numpy as np

from ..evaluation import is_symbolic


class Range:
    """An interval of allowed values, ``[low, high]`` with optionally open ends.

    Infinite values are outside the range unless ``infinite`` is true (then
    an unbounded end admits its infinity); NaN never is inside.
    """

    def __init__(self, low=-math.inf, high=math.inf, low_open=False, high_open=False,
                 infinite=False):
        self.low, self.high = low, high
        self.low_open, self.high_open = low_open, high_open
        self.infinite = infinite

    def contains(self, value: float) -> bool:
        """True when ``value`` is in the range (never for NaN; infinities only with
        ``infinite``)."""
        if math.isnan(value) or (math.isinf(value) and not self.infinite):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def __str__(self) -> str:
        open_low = self.low_open or (self.low == -math.inf and not self.infinite)
        open_high = self.high_open or (self.high == math.inf and not self.infinite)
        left = "(" if open_low else "["
        right = ")" if open_high else "]"
        return f"{left}{_fmt(self.low)}, {_fmt(self.high)}{right}"


def _fmt(x) -> str:
    if x == math.inf:
        return "inf"
    if x == -math.inf:
        return "-inf"
    if abs(x - math.pi / 2) < 1e-15:
        return "pi/2"
    return repr(float(x)) if isinstance(x, float) else str(x)


POSITIVE = Range(0.0, low_open=True)


class Property:
    """A scalar material property with a default and an allowed range.

    ``kind`` is ``float`` or ``bool``.  ``artisynth`` is ArtiSynth's camelCase
    name, kept for documentation and for reading ArtiSynth property lists.
    """

    def __init__(self, default, doc, allowed: Range | None = None, kind=float, artisynth=None):
        self.default = default
        self.doc = doc
        self.allowed = allowed
        self.kind = kind
        self.artisynth = artisynth
        self.name = None

    def __set_name__(self, owner, name):
        self.name = name
        if self.artisynth is None:
            head, *rest = name.split("_")
            self.artisynth = head + "".join(w.capitalize() for w in rest)

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return obj.__dict__.get(self.name, self.default)

    def __set__(self, obj, value):
        value = self.check(type(obj).__name__, value)
        obj.__dict__[self.name] = value
        obj._property_changed(self.name)

    def check(self, owner_name: str, value: Any) -> Any:
        """Return ``value`` converted to the property's kind, or raise ``ValueError``."""
        if self.kind is bool:
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            if is_symbolic(value):
                raise ValueError(f"{owner_name}.{self.name} is a switch and cannot be symbolic")
            raise ValueError(f"{owner_name}.{self.name} is a switch: it must be True or False, "
                             f"got {value!r}")
        if is_symbolic(value):
            if value.numel() != 1:
                raise ValueError(f"{owner_name}.{self.name} must be a scalar")
            return value
        number = real_number(value)
        if number is None:
            raise ValueError(f"{owner_name}.{self.name} must be a real number in "
                             f"{self.allowed or Range()}, got {value!r}")
        if not math.isfinite(number) and (self.allowed is None or not self.allowed.infinite):
            raise ValueError(f"{owner_name}.{self.name} must be a finite number in "
                             f"{self.allowed or Range()}, got {number!r}")
        if self.allowed is not None and not self.allowed.contains(number):
            raise ValueError(
                f"{owner_name}.{self.name} must be in {self.allowed}, got {number!r}")
        return number


def real_number(value: Any) -> float | None:
    """``value`` as a float when it is a real number (int, float, NumPy scalar,
    one-element array or ``casadi.DM``; not a bool or a string), else ``None``."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, ca.DM) and value.numel() == 1:
        return float(value)
    if isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "iuf":
        return float(value.reshape(()))
    return None
