"""Reading muscles and their paths from an OpenSim model file."""

from __future__ import annotations

import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from .xml import parse_xml
from ..materials import DeGrooteFregly2016AxialMuscle, EquilibriumAxialMuscle
from ..model import Muscle
from .defaults import OPENSIM_CURVE_DEFAULTS, OPENSIM_DEFAULTS
from .mapping import ACTIVATION_MAPPINGS, MILLARD_CURVE_TAGS, PATH_TAGS, SUPPORTED_CLASSES


class OsimImportWarning(UserWarning):
    """Something in an OpenSim file that the imported material cannot represent."""


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class OsimPathPoint:
    """A fixed path point: ``frame`` is the name of its body or frame (the last
    component of the socket path, e.g. ``"femur_r"`` for ``/bodyset/femur_r``),
    ``location`` its (x, y, z) in that frame.  Unpacks as ``frame, location``."""

    frame: str
    location: tuple
    name: str = ""
    socket: str = ""

    def __iter__(self):
        return iter((self.frame, self.location))


@dataclass
class OsimMuscle:
    """One muscle read from an OpenSim file.

    ``material``: the symmuscle material built from the properties.
    ``opensim_properties``: every property read, by OpenSim name, as in force
    (from the muscle's element, else the file's ``<defaults>`` object of the
    class, else OpenSim 4.6's default); ``defaulted``: the names that took
    OpenSim 4.6's default.  ``ignored``: properties written in the file that the
    material (and the Muscle of :func:`muscle_from_osim`) does not represent,
    name -> text as written (a property of a Millard curve object as
    ``curve/property``).
    ``unsupported_path``: (class, name) of path elements that are not fixed
    path points (ConditionalPathPoint, MovingPathPoint, PathWrap, a
    non-GeometryPath path); they are not in ``path_points``.
    ``activation_dynamics``: OpenSim's ``not ignore_activation_dynamics``,
    with its time constants.
    """

    name: str
    opensim_class: str
    material: EquilibriumAxialMuscle
    path_points: list = field(default_factory=list)
    ignored: dict = field(default_factory=dict)
    unsupported_path: list = field(default_factory=list)
    opensim_properties: dict = field(default_factory=dict)
    defaulted: list = field(default_factory=list)
    activation_dynamics: bool = True
    activation_time_constant: float = 0.015
    deactivation_time_constant: float = 0.06
    source: str = ""

    @property
    def path_is_supported(self) -> bool:
        """True when the path consists of fixed path points only."""
        return not self.unsupported_path


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

def read_osim_muscles(path: str | os.PathLike, names: Iterable[str] | str | None = None,
                      strict: bool = False) -> list:
    """The supported muscles of an OpenSim model file, as :class:`OsimMuscle`.

    ``names``: only these muscles, in this order (a single name may be a
    string); ``ValueError`` for a name that is missing or of an unsupported
    class.  Without ``names``, muscles of other classes are skipped with an
    :class:`OsimImportWarning` listing them.  ``strict``: raise ``ValueError``
    for path elements that are not fixed ``PathPoint`` s instead of listing
    them in :attr:`OsimMuscle.unsupported_path`.

    Raises ``ValueError`` (naming the file, the muscle and the property) for
    XML that cannot be parsed, a file that is not an OpenSim model, unreadable
    or out-of-range values; ``OSError`` if the file cannot be opened.
    """
    source = os.fspath(path)
    model = _parse_model(source)
    force_sets = _force_sets(model, source)
    file_defaults = model.find("defaults")
    supported, unsupported, duplicates = _muscle_elements(force_sets)
    if duplicates:
        warnings.warn(f"{source}: muscle names used more than once (the first is read): "
                      f"{', '.join(repr(n) for n in duplicates)}", OsimImportWarning,
                      stacklevel=2)
    if isinstance(names, str):
        names = [names]
    if names is None:
        if unsupported:
            listed = ", ".join(f"{n!r} ({tag})" for n, tag in unsupported.items())
            warnings.warn(f"{source}: skipped muscles of unsupported classes: {listed}; "
                          f"supported: {', '.join(SUPPORTED_CLASSES)}",
                          OsimImportWarning, stacklevel=2)
        selected = list(supported.values())
    else:
        selected = [_select(name, supported, unsupported, source) for name in names]
    return [read_muscle_element(element, source, strict, file_defaults)
            for element in selected]


def _parse_model(source: str) -> ET.Element:
    """The Model element of the file (ValueError if there is none)."""
    root = parse_xml(source, empty_as_absent=True)   # OpenSim: an empty property = default
    model = root if root.tag == "Model" else root.find("Model")
    if model is None:
        raise ValueError(f"{source}: not an OpenSim model file (no <Model> element; "
                         f"root element is <{root.tag}>)")
    return model


def _force_sets(model: ET.Element, source: str) -> list:
    sets = list(model.iter("ForceSet"))
    for force_set in sets:
        if force_set.get("file"):
            raise ValueError(f"{source}: <ForceSet file={force_set.get('file')!r}> refers "
                             "to a separate file, which is not supported")
    return sets


def _is_muscle_element(element: ET.Element) -> bool:
    """A muscle of any class: a 'Muscle' tag, or a max_isometric_force property."""
    return "Muscle" in element.tag or element.find("max_isometric_force") is not None


def _muscle_elements(force_sets):
    """(name -> element of a supported class, name -> tag of other muscles,
    repeated names), searching the ForceSets at any depth (a muscle's own
    children excluded)."""
    supported, unsupported, duplicates = {}, {}, []

    def visit(parent):
        for child in parent:
            name = child.get("name")
            if child.tag in SUPPORTED_CLASSES:
                if name in supported and name is not None:
                    duplicates.append(name)
                supported.setdefault(name, child)
            elif parent.tag == "objects" and name is not None and _is_muscle_element(child):
                unsupported.setdefault(name, child.tag)
            else:
                visit(child)

    for force_set in force_sets:
        visit(force_set)
    return supported, unsupported, duplicates


def _select(name, supported, unsupported, source):
    if name in supported:
        return supported[name]
    if name in unsupported:
        raise ValueError(f"{source}: muscle {name!r} is a {unsupported[name]}, which is not "
                         f"supported (supported classes: {', '.join(SUPPORTED_CLASSES)})")
    available = ", ".join(repr(n) for n in supported) or "none"
    raise ValueError(f"{source}: no muscle named {name!r}; supported muscles in the file: "
                     f"{available}")


def _where(source, element) -> str:
    return f"{source}: {element.tag} {element.get('name')!r}"


def read_muscle_element(element: ET.Element, source: str, strict: bool = False,
                        file_defaults: ET.Element | None = None,
                        path: bool = True) -> OsimMuscle:
    """The :class:`OsimMuscle` of one muscle element of a supported class
    (``source`` names the file in errors); ``file_defaults`` is the model's
    ``<defaults>`` element (or None).  ``path=False`` skips the fixed-point
    path reading (``path_points`` and ``unsupported_path`` stay empty), for a
    caller that reads the whole GeometryPath itself."""
    opensim_class = element.tag
    if element.get("name") is None:
        raise ValueError(f"{source}: a <{opensim_class}> has no name attribute")
    where = _where(source, element)
    material_class, mappings = SUPPORTED_CLASSES[opensim_class]
    all_mappings = mappings + [m for m in ACTIVATION_MAPPINGS
                               if m.opensim not in {n.opensim for n in mappings}]
    default_object = None if file_defaults is None else file_defaults.find(opensim_class)
    values, defaulted = _read_properties(element, all_mappings, where, default_object)
    material = _build_material(material_class, mappings, values, where)
    path_points, unsupported_path = _read_path(element, where, strict) if path else ([], [])
    ignored = _ignored_properties(element, all_mappings)
    muscle = OsimMuscle(
        name=element.get("name"), opensim_class=opensim_class, material=material,
        path_points=path_points, ignored=ignored, unsupported_path=unsupported_path,
        opensim_properties=values, defaulted=defaulted,
        activation_dynamics=not values["ignore_activation_dynamics"],
        activation_time_constant=values["activation_time_constant"],
        deactivation_time_constant=values["deactivation_time_constant"],
        source=source)
    return muscle


def _read_properties(element, mappings, where, default_object=None):
    """OpenSim values of ``mappings``: the file's text, else (as OpenSim) the
    property of the file's default object of the class (``<defaults>``), else
    OpenSim 4.6's default.  A curve property comes from the default object only
    when the muscle has no element for that curve at all (OpenSim replaces a
    nested object as a whole)."""
    defaults = {**OPENSIM_DEFAULTS[element.tag], **OPENSIM_CURVE_DEFAULTS.get(element.tag, {})}
    values, defaulted = {}, []
    for mapping in mappings:
        child = element.find(mapping.opensim)
        if child is None and default_object is not None:
            curve = mapping.opensim.split("/")[0] if "/" in mapping.opensim else None
            if curve is None or element.find(curve) is None:
                child = default_object.find(mapping.opensim)
        if child is None:
            values[mapping.opensim] = defaults[mapping.opensim]
            defaulted.append(mapping.opensim)
            continue
        text = (child.text or "").strip()
        try:
            values[mapping.opensim] = mapping.parse(text)
        except ValueError:
            raise ValueError(f"{where}: property <{mapping.opensim}> must be {mapping.kind}, "
                             f"got {text!r}") from None
    return values, defaulted


def _build_material(material_class, mappings, values, where):
    """The material with every mapped property set (errors name the property)."""
    material = material_class()
    for mapping in mappings:
        if mapping.symmuscle is None:
            continue
        value = mapping.to_material(values[mapping.opensim])
        try:
            setattr(material, mapping.symmuscle, value)
        except ValueError as error:
            raise ValueError(f"{where}: property <{mapping.opensim}> = "
                             f"{values[mapping.opensim]!r} is not accepted: {error}") from None
    try:
        material.check_properties()
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None
    return material


# -- ignored properties ---------------------------------------------------------------

def _ignored_properties(element, mappings):
    """name -> text of the child elements the material does not represent; a
    property of a Millard curve object is named ``curve/property``."""
    used = {m.opensim for m in mappings} | set(PATH_TAGS)
    ignored = {}
    for child in element:
        if child.tag in used:
            continue
        if child.tag in MILLARD_CURVE_TAGS and element.tag == "Millard2012EquilibriumMuscle":
            for part in child:
                path = f"{child.tag}/{part.tag}"
                if path not in used and isinstance(part.tag, str):
                    ignored[path] = _element_text(part)
            continue
        ignored[child.tag] = _element_text(child)
    return ignored


def _element_text(child) -> str:
    if len(child):
        return f"<{child.tag}> with {len(child)} child element(s)"
    return (child.text or "").strip()


# -- the path -----------------------------------------------------------------------

def _read_path(element, where, strict):
    """(fixed path points, unsupported path elements) of the muscle."""
    path = element.find("GeometryPath")
    unsupported = []
    if path is None:
        others = [c for c in element if c.tag.endswith("Path")]
        unsupported = [(c.tag, c.get("name", "")) for c in others]
        points = []
    else:
        points = []
        for point in _set_objects(path, "PathPointSet"):
            if point.tag == "PathPoint":
                points.append(_read_path_point(point, where))
            else:
                unsupported.append((point.tag, point.get("name", "")))
        unsupported += [(wrap.tag, wrap.get("name", ""))
                        for wrap in _set_objects(path, "PathWrapSet")]
    if strict and unsupported:
        listed = ", ".join(f"{tag} {name!r}" for tag, name in unsupported)
        raise ValueError(f"{where}: unsupported path elements: {listed} (only fixed "
                         "PathPoints in a GeometryPath are supported)")
    return points, unsupported


def _set_objects(path, set_tag):
    """The objects of an OpenSim Set child (<set_tag><objects>...</objects>)."""
    found = path.find(set_tag)
    if found is None:
        return []
    objects = found.find("objects")
    return list(objects) if objects is not None else []


def _read_path_point(point, where) -> OsimPathPoint:
    name = point.get("name", "")
    label = f"{where}: PathPoint {name!r}"
    frame_element = point.find("socket_parent_frame")
    if frame_element is None:
        frame_element = point.find("body")          # OpenSim 3.x files
    socket = (frame_element.text or "").strip() if frame_element is not None else ""
    if not socket:
        raise ValueError(f"{label} has no <socket_parent_frame> (or <body>)")
    location = point.find("location")
    text = (location.text or "").strip() if location is not None else ""
    try:
        xyz = tuple(float(v) for v in np.asarray(text.split(), dtype=float))
    except ValueError:
        xyz = ()
    if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
        raise ValueError(f"{label}: <location> must be three numbers, got {text!r}")
    frame = socket.rstrip("/").split("/")[-1]
    return OsimPathPoint(frame=frame, location=xyz, name=name, socket=socket)


# ---------------------------------------------------------------------------
# Muscle component
# ---------------------------------------------------------------------------

def muscle_from_osim(osim_muscle: OsimMuscle, activation_dynamics: bool | None = None,
                     rest_length: float = 0.0) -> Muscle:
    """A :class:`symmuscle.model.Muscle` named as the OpenSim muscle, carrying a
    copy of its material, with the activation dynamics of the file.

    ``activation_dynamics``: ``None`` (default) follows the file
    (``not ignore_activation_dynamics``); ``True`` or ``False`` turn them on or
    off.  The law is the OpenSim class's own: for DeGrooteFregly2016 De
    Groote's smooth switch with the file's smoothing, for Millard2012 and
    Thelen2003 OpenSim's first-order law with the material's
    ``minimum_activation`` (``Muscle.opensim_activation``); the time constants
    are the file's.
    """
    muscle = Muscle(osim_muscle.name, rest_length=rest_length, material=osim_muscle.material)
    return set_osim_activation(muscle, osim_muscle, activation_dynamics)


def set_osim_activation(muscle: Muscle, osim_muscle: OsimMuscle,
                        activation_dynamics: bool | None = None) -> Muscle:
    """Give ``muscle`` (a :class:`~symmuscle.model.Muscle` or
    :class:`~symmuscle.model.MultiPointMuscle` with the material of
    ``osim_muscle``) the activation dynamics of the file, as described in
    :func:`muscle_from_osim`; returns ``muscle``."""
    material = osim_muscle.material
    is_degroote = isinstance(material, DeGrooteFregly2016AxialMuscle)
    if activation_dynamics is None:
        activation_dynamics = osim_muscle.activation_dynamics
    muscle.activation_dynamics = bool(activation_dynamics)
    if is_degroote:
        muscle.activation_time_constant = material.activation_time_constant
        muscle.deactivation_time_constant = material.deactivation_time_constant
        muscle.activation_smoothing = material.activation_dynamics_smoothing
    else:
        muscle.activation_time_constant = osim_muscle.activation_time_constant
        muscle.deactivation_time_constant = osim_muscle.deactivation_time_constant
        muscle.opensim_activation = True
        muscle.minimum_activation = material.minimum_activation
    return muscle
