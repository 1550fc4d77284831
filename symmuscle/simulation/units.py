"""SI units of named quantities, for CSV headers and plot axes.

Most units follow from the last part of a name (:data:`UNITS`):
``mass.position.x`` is in m, ``mus.force`` in N.  Quantities of joint
coordinates depend on the coordinate's kind (a hinge angle is in rad, a
slider's displacement in m); :func:`model_units` gives those, by full name,
for one model, and every function here takes such a mapping as ``units``.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Mapping

if TYPE_CHECKING:
    from ..model import MechModel

#: Unit of a quantity by the last part of its name (vector components
#: ``.x .y .z .w`` and ``[i]`` removed); "-" for dimensionless quantities.
UNITS = {
    "t": "s", "time": "s",
    "position": "m", "velocity": "m/s", "orientation": "-", "angular_velocity": "rad/s",
    "length": "m", "length_rate": "m/s", "muscle_length": "m",
    "force": "N", "force_norm": "N", "tension": "N",
    "excitation": "-", "activation": "-", "normalized_tendon_force": "F/Fo",
    "normalized_force": "F/Fo",
    "energy": "J", "kinetic_energy": "J", "potential_energy": "J",
    "lengthening_speed": "m/s", "control": "-", "rotation": "-",
    "reaction_force": "N", "reaction_torque": "N m",
}

#: Units of a coordinate's quantities by its kind: value, speed, generalized
#: force, and the moment arm -dl/dq of a length l about it.
COORDINATE_UNITS = {
    "rotational": {"value": "rad", "speed": "rad/s", "force": "N m", "moment_arm": "m"},
    "translational": {"value": "m", "speed": "m/s", "force": "N", "moment_arm": "-"},
}

_COMPONENT = re.compile(r"(\.[xyzw]|\[\d+\])$")


def model_units(model: MechModel) -> dict[str, str]:
    """``name -> unit`` of the quantities of ``model`` (a MechModel) whose unit
    depends on a coordinate's kind: ``C.value``, ``C.speed``,
    ``C.constraint_force`` and ``C.prescribed_force`` of every coordinate C,
    ``S.moment_arm.C`` of every spring S, and ``A.force`` of coordinate
    actuators and coordinate forces (a torque on a rotational coordinate)."""
    units = {}
    for c in model.coordinates():
        kind = COORDINATE_UNITS[c.kind]
        units.update({f"{c.name}.value": kind["value"], f"{c.name}.speed": kind["speed"],
                      f"{c.name}.constraint_force": kind["force"],
                      f"{c.name}.prescribed_force": kind["force"]})
        for spring in model.axial_springs():
            units[f"{spring.name}.moment_arm.{c.name}"] = kind["moment_arm"]
    for component in model.actuators() + model.force_effectors():
        coordinate = getattr(component, "coordinate", None)
        if coordinate is not None:
            units[f"{component.name}.force"] = COORDINATE_UNITS[coordinate.kind]["force"]
    return units


def _quantity(name: str) -> str:
    """What a name measures: its last part, or ``moment_arm`` for ``S.moment_arm.C``."""
    parts = _COMPONENT.sub("", name).split(".")
    return "moment_arm" if len(parts) >= 3 and parts[-2] == "moment_arm" else parts[-1]


def unit_of(name: str, units: Mapping[str, str] | None = None) -> str | None:
    """The unit of a named quantity (``"mass.position.x"`` -> ``"m"``): from
    ``units`` (e.g. :func:`model_units`) when it names the quantity, else by
    the last part of the name (:data:`UNITS`); None when unknown.  Without
    ``units`` a moment arm is taken to be about a rotational coordinate (m)."""
    base = _COMPONENT.sub("", name)
    if units and base in units:
        return units[base]
    quantity = _quantity(base)
    if quantity == "moment_arm":                          # MUSCLE.moment_arm.COORDINATE
        return COORDINATE_UNITS["rotational"]["moment_arm"]
    return UNITS.get(quantity)


def with_unit(name: str, units: Mapping[str, str] | None = None) -> str:
    """``"NAME (unit)"``, or the name alone when its unit is unknown."""
    unit = unit_of(name, units)
    return f"{name} ({unit})" if unit else name


def quantity_label(names: list[str], units: Mapping[str, str] | None = None) -> str | None:
    """A y-axis label from the quantities' common unit (``"force (N)"``), or
    None if they differ or one is unknown."""
    found = {unit_of(name, units) for name in names}
    if len(found) != 1 or None in found:
        return None
    quantity = {_quantity(name).replace("_", " ") for name in names}
    what = quantity.pop() if len(quantity) == 1 else "value"
    return f"{what} ({found.pop()})"
