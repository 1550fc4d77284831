"""Material properties: ArtiSynth's names in snake_case, defaults, and range checks.

A :class:`Property` is a descriptor.  Setting it checks the value against its
allowed range and raises ``ValueError`` naming the property and the range; the
old value is kept when the check fails.  Properties may also be set to CasADi
symbols (for parameter estimation); symbols are not range-checked.
"""

from __future__ import annotations

import math

from ..evaluation import is_symbolic


class Range:
    """An interval of allowed values, ``[low, high]`` with optionally open ends."""

    def __init__(self, low=-math.inf, high=math.inf, low_open=False, high_open=False):
        self.low, self.high = low, high
        self.low_open, self.high_open = low_open, high_open

    def contains(self, value) -> bool:
        if math.isnan(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def __str__(self) -> str:
        left = "(" if self.low_open or self.low == -math.inf else "["
        right = ")" if self.high_open or self.high == math.inf else "]"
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

    def check(self, owner_name: str, value):
        """Return ``value`` converted to the property's kind, or raise ``ValueError``."""
        if self.kind is bool:
            if is_symbolic(value):
                raise ValueError(f"{owner_name}.{self.name} is a switch and cannot be symbolic")
            return bool(value)
        if is_symbolic(value):
            if value.numel() != 1:
                raise ValueError(f"{owner_name}.{self.name} must be a scalar")
            return value
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{owner_name}.{self.name} must be a number, got {value!r}") from None
        if self.allowed is not None and not self.allowed.contains(number):
            raise ValueError(
                f"{owner_name}.{self.name} must be in {self.allowed}, got {number!r}")
        return number
