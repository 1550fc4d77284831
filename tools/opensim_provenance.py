"""The provenance header of the reference files the OpenSim tools write
(run inside OpenSim's own virtual environment, like the tools themselves)."""

import datetime
import sys

import opensim as osim


def provenance_header(script, description, fields, **extra):
    """OpenSim version and build, date, script, command line, Python version,
    a description of the file and of its fields, plus ``extra`` entries."""
    return {
        "opensim_version": osim.__version__,
        "opensim_build": osim.GetVersionAndDate(),
        "generated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "script": script,
        "command": "/work/opensim-venv/bin/python " + " ".join([script] + sys.argv[1:]),
        "python": sys.version.split()[0],
        "description": description,
        "fields": fields,
        **extra,
    }
