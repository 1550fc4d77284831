"""Checked attribute names: a misspelled property is an error, not a new attribute.

Python stores any attribute assigned to an ordinary object, so
``muscle.max_isometric_force = 500`` (OpenSim's name) or
``material.fiber_damping = 0.1`` (the American spelling) would be kept and
silently ignored.  Materials and model components derive from
:class:`CheckedAttributes`, which raises ``AttributeError`` for an assignment
from outside the object to a name the object does not know, naming the
closest known names (and the name used here when the given one is OpenSim's
or ArtiSynth's spelling).

Known names are those of the class hierarchy (properties, descriptors,
methods) and the attributes the object already has; private names (leading
underscore) are never checked.  Code running in a method of the object itself
(``__init__`` of any subclass, setters, ...) and code of the package may
create new attributes, so subclasses need no declaration of their own: only
assignments from user code are checked.
"""

from __future__ import annotations

import difflib
import sys

#: OpenSim's property names (Millard2012EquilibriumMuscle, Thelen2003Muscle,
#: DeGrooteFregly2016Muscle, PathSpring, Ligament) and the names used here.
OPENSIM_NAMES = {
    "max_isometric_force": "max_iso_force",
    "optimal_fiber_length": "opt_fibre_length",
    "optimal_fibre_length": "opt_fibre_length",
    "tendon_slack_length": "tendon_slack_length",
    "pennation_angle_at_optimal": "opt_pennation_angle",
    "max_contraction_velocity": "max_contraction_velocity",
    "fiber_damping": "fibre_damping",
    "ignore_tendon_compliance": "rigid_tendon",
    "ignore_activation_dynamics": "activation_dynamics",
    "passive_fiber_strain_at_one_norm_force": "passive_fibre_strain_at_one_norm_force",
    "ignore_passive_fiber_force": "ignore_passive_fibre_force",
    "tendon_compliance_dynamics_mode": "tendon_force_state",
    "FmaxTendonStrain": "fmax_tendon_strain",
    "FmaxMuscleStrain": "fmax_muscle_strain",
    "KshapeActive": "k_shape_active",
    "KshapePassive": "k_shape_passive",
    "Af": "af",
    "Flen": "flen",
    "resting_length": "rest_length",
    "stiffness": "stiffness",
    "dissipation": "damping",
    "linear_stiffness": "linear_stiffness",
    "slack_length": "slack_length",
}

#: OpenSim names whose meaning is the opposite of the name used here.
_INVERTED = {"ignore_activation_dynamics"}


def known_names(obj: object) -> set:
    """The public attribute names ``obj`` accepts: its class hierarchy's and its own."""
    names = {n for klass in type(obj).__mro__ for n in vars(klass)}
    names.update(getattr(obj, "__dict__", {}))
    return {n for n in names if not n.startswith("_")}


def _settable_names(obj) -> list:
    """Names worth suggesting: data attributes, not methods."""
    found = set(getattr(obj, "__dict__", {}))
    for klass in type(obj).__mro__:
        for name, value in vars(klass).items():
            if hasattr(value, "__set__") and getattr(value, "fset", True) is not None:
                found.add(name)
    return sorted(n for n in found if not n.startswith("_"))


def _artisynth_names(obj) -> dict:
    """ArtiSynth's camelCase names of ``obj``'s material properties, if it has any."""
    descriptors = getattr(type(obj), "property_descriptors", None)
    if descriptors is None:
        return {}
    return {d.artisynth: name for name, d in descriptors().items()
            if getattr(d, "artisynth", None)}


def _translation(obj, name):
    """(our name, whose spelling) for an OpenSim, ArtiSynth or American spelling."""
    if name in OPENSIM_NAMES:
        return OPENSIM_NAMES[name], "OpenSim's"
    artisynth = _artisynth_names(obj)
    if name in artisynth:
        return artisynth[name], "ArtiSynth's"
    british = name.replace("fiber", "fibre")
    if british != name:
        return british, "the American spelling"
    return None, None


def unknown_attribute_message(obj: object, name: str) -> str:
    """The error text for an assignment of unknown attribute ``name`` to ``obj``."""
    cls = type(obj).__name__
    settable = _settable_names(obj)
    message = f"{cls} has no attribute {name!r}"
    ours, whose = _translation(obj, name)
    material = obj.__dict__.get("_material") if hasattr(obj, "__dict__") else None
    if ours is not None and ours in settable:
        opposite = " (with the opposite meaning)" if name in _INVERTED else ""
        return f"{message}: {whose} {name!r} is {ours!r} here{opposite}"
    if material is not None and (name in known_names(material) or ours in known_names(material)):
        target = name if name in known_names(material) else ours
        return (f"{message}: {target!r} is a property of the material; set "
                f"{cls.lower()}.material.{target} (or use set_material)")
    if hasattr(obj, f"set_{name}"):
        return f"{message}; use set_{name}(...)"
    close = [n for n in settable if n.startswith(name) or name.startswith(n)][:3] or \
        difflib.get_close_matches(name, settable, n=3, cutoff=0.6)
    if close:
        return f"{message}; did you mean {' or '.join(repr(c) for c in close)}?"
    setters = sorted(n for n in known_names(obj) if n.startswith("set_"))
    return f"{message}; settable attributes are {settable}" + \
        (f", setters {setters}" if setters else "")


#: Packages whose code may create attributes on any object (their own objects'
#: bookkeeping, e.g. a joint recording itself on the bodies it connects).
_INTERNAL_PACKAGES = ("symmuscle", "ocp")


def _assigned_internally(obj, frame) -> bool:
    """True when ``frame`` runs a method of ``obj`` (its first argument is ``obj``)
    or code of the package itself."""
    module = frame.f_globals.get("__name__", "")
    if module.split(".")[0] in _INTERNAL_PACKAGES:
        return True
    code = frame.f_code
    if code.co_argcount == 0:
        return False
    return frame.f_locals.get(code.co_varnames[0]) is obj


class CheckedAttributes:
    """Mixin: assigning an unknown public attribute from outside raises ``AttributeError``."""

    __slots__ = ()

    def __setattr__(self, name, value):
        if name.startswith("_") or name in self.__dict__ or \
                any(name in vars(klass) for klass in type(self).__mro__) or \
                _assigned_internally(self, sys._getframe(1)):
            object.__setattr__(self, name, value)
            return
        raise AttributeError(unknown_attribute_message(self, name))
