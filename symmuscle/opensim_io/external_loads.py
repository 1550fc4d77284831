"""OpenSim ``ExternalLoads`` files (ground reaction forces) as model loads.

:func:`read_external_loads` reads an ExternalLoads XML file (``grf_walk.xml``
naming ``grf_walk.mot``) and adds one
:class:`~symmuscle.model.ExternalForce` per ``ExternalForce`` element to a
model read by :func:`~symmuscle.opensim_io.read_osim_model`, as OpenSim
does when the loads are added to a model (``ModOpAddExternalLoads``, the
InverseDynamicsTool's ``external_loads_file``)::

    model = read_osim_model("gait10dof18musc.osim")
    loads = read_external_loads("subject01_walk_grf.xml", model)
    # or: read_osim_model("gait10dof18musc.osim", external_loads="subject01_walk_grf.xml")

Read per ``ExternalForce`` (name kept): ``applied_to_body``,
``force_expressed_in_body`` and ``point_expressed_in_body`` (default
``ground``; a body name, or a path to a body or offset frame),
``force_identifier``, ``point_identifier``, ``torque_identifier`` (each the
common prefix of exactly three columns of the data table, taken in the
table's order as x, y, z, as OpenSim's ``Storage::getDataForIdentifier``; an
empty or absent identifier: no such part), and ``isDisabled`` /
``appliesForce`` (a disabled load is not added).  The data come from the
ExternalLoads' ``datafile``, a ``.mot``/``.sto`` path relative to the XML
file (or absolute); its values are used as written, whatever its
``inDegrees`` says (OpenSim converts no column of a load table).  A
``data_source_name`` is overridden by the datafile, as in OpenSim.  Points
and frames are OpenSim's: a point given in a body is relative to the body's
OpenSim origin, and without a point the force acts at that origin.

Differences from OpenSim: a body or frame that is not in the model is an
error (OpenSim falls back to ground for the force and point frames with a
warning).  A non-empty ``external_loads_model_kinematics_file`` is ignored
with a warning, as OpenSim 4.x does (it dropped that re-expression of ground
points in the bodies along filtered kinematics; points given in ground stay
in ground), and so is ``lowpass_cutoff_frequency_for_load_kinematics``.
Malformed or hostile XML is refused as for model files
(:func:`~symmuscle.opensim_io.parse_xml`).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..model.external_forces import ExternalForce
from ..model.mech_model import MechModel
from .reader import OsimImportWarning
from .storage import read_storage
from .xml import parse_xml

PARTS = ("force", "point", "torque")


def _text(element, tag) -> str | None:
    child = element.find(tag)
    text = (child.text or "").strip() if child is not None else ""
    return text or None


def _frame(model: MechModel, name: str, where: str):
    """The frame called ``name`` (ground, a body name, or a frame path) in
    ``model``: an OpenSim frame of an imported model, else the body."""
    frames = getattr(getattr(model, "opensim", None), "frames", None)
    if frames is None:
        if name in ("ground", "/ground"):
            return None
        body = model.find(name.rsplit("/", 1)[-1])
        if body is None or body not in model.rigid_bodies():
            raise ValueError(f"{where}: {name!r} is not ground or a rigid body of model "
                             f"{model.name!r}")
        return body
    candidates = ["/ground"] if name in ("ground", "/ground") else \
        [f"/bodyset/{name}", name] if "/" not in name else [name]
    for candidate in candidates:
        try:
            return frames.resolve(candidate, "/", where)
        except (ValueError, KeyError):
            continue
    raise ValueError(f"{where}: {name!r} is not ground, a body or a frame of model "
                     f"{model.name!r} (bodies: {frames.body_names()})")


def _columns(table, identifier: str, where: str) -> np.ndarray:
    labels = [label for label in table.labels if label.startswith(identifier)]
    if len(labels) != 3:
        raise ValueError(f"{where}: the identifier {identifier!r} must match exactly 3 columns "
                         f"of {table.name or 'the data table'}, got {labels} (columns: "
                         f"{table.labels})")
    return np.column_stack([table[label] for label in labels])


def _disabled(element, where) -> bool:
    for tag, disabled_when in (("isDisabled", "true"), ("appliesForce", "false")):
        text = _text(element, tag)
        if text is not None:
            if text.lower() not in ("true", "false"):
                raise ValueError(f"{where}: <{tag}> must be true or false, got {text!r}")
            if text.lower() == disabled_when:
                return True
    return False


def _loads_element(root, source):
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise ValueError(f"{source}: not an OpenSim ExternalLoads file (no <ExternalLoads> "
                         f"element; root element is <{root.tag}>)")
    return loads


def read_external_loads(xml_path: str | os.PathLike, model: MechModel, add: bool = True
                        ) -> list[ExternalForce]:
    """The loads of an OpenSim ExternalLoads file (module docstring) on
    ``model``'s bodies, added to ``model`` unless ``add`` is False.  Raises
    ``ValueError`` naming the file and element for a missing datafile, an
    unknown body or frame, an identifier that does not match three columns,
    a load with neither force nor torque, or a point without a force; then
    no load is added."""
    source = os.fspath(xml_path)
    loads = _loads_element(parse_xml(source), source)
    datafile = _text(loads, "datafile")
    if datafile is None:
        raise ValueError(f"{source}: <ExternalLoads> has no <datafile> (loads with their own "
                         "data sources are not supported)")
    data_path = datafile if os.path.isabs(datafile) else \
        os.path.join(os.path.dirname(os.path.abspath(source)), datafile)
    if not os.path.exists(data_path):
        raise ValueError(f"{source}: <datafile> {datafile!r} does not exist (looked for "
                         f"{data_path!r})")
    table = read_storage(data_path, to_radians=False)
    kinematics = _text(loads, "external_loads_model_kinematics_file")
    if kinematics is not None:
        warnings.warn(f"{source}: <external_loads_model_kinematics_file> {kinematics!r} is "
                      "ignored, as OpenSim 4.x ignores it: points expressed in ground stay in "
                      "ground", OsimImportWarning, stacklevel=2)
    objects = loads.find("objects")
    elements = [e for e in (objects if objects is not None else []) if e.tag == "ExternalForce"]
    created = []
    for element in elements:
        name = element.get("name")
        where = f"{source}: ExternalForce {name!r}"
        if _disabled(element, where):
            warnings.warn(f"{where} is disabled: not added", OsimImportWarning, stacklevel=2)
            continue
        body_name = _text(element, "applied_to_body")
        if body_name is None:
            raise ValueError(f"{where} has no <applied_to_body>")
        body = _frame(model, body_name, f"{where} <applied_to_body>")
        samples = {}
        for part in PARTS:
            identifier = _text(element, f"{part}_identifier")
            if identifier is not None:
                samples[part] = _columns(table, identifier, f"{where} <{part}_identifier>")
        # as OpenSim, the point's frame is looked up only for a load with a point
        frames = {role: _frame(model, _text(element, f"{role}_expressed_in_body") or "ground",
                               f"{where} <{role}_expressed_in_body>")
                  if role == "force" or "point" in samples else None
                  for role in ("force", "point")}
        try:
            load = ExternalForce(body, table.time, force_frame=frames["force"],
                                 point_frame=frames["point"], name=name, **samples)
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
        created.append(load)
    names = [load.name for load in created]
    taken = [n for n in names if model.find(n) is not None or names.count(n) > 1]
    if add and taken:
        raise ValueError(f"{source}: the ExternalForce names {sorted(set(taken))} are "
                         f"repeated or already components of model {model.name!r}")
    if add:                   # only once every load is read: a bad file adds none
        for load in created:
            model.add_external_force(load)
    return created
