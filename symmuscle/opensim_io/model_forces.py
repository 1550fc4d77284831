"""The ForceSet of an OpenSim model, for :func:`~symmuscle.opensim_io.read_osim_model`.

This version imports no forces: :func:`add_osim_forces` lists every ForceSet
element as not imported.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET


def add_osim_forces(model, root: ET.Element, frames, coordinates: dict, source: str,
                    strict: bool) -> list:
    """Add the forces of the ``<Model>`` element ``root`` to ``model``.

    ``frames`` is the model's :class:`~symmuscle.opensim_io.model_reader.OsimFrames`
    (``frames.resolve(socket_path, owner_path)``), ``coordinates`` maps
    coordinate names to :class:`~symmuscle.model.Coordinate`, ``source``
    names the file in messages; ``strict`` asks for ``ValueError`` instead of
    entries for what cannot be imported.  Returns the elements not imported,
    as ``(kind, name, reason)`` tuples (the reader warns or raises for them).
    """
    entries = []
    for force_set in root.findall("ForceSet"):
        objects = force_set.find("objects")
        for element in (objects if objects is not None else []):
            entries.append((element.tag, element.get("name"), "ForceSet elements are not "
                            "imported"))
    return entries
