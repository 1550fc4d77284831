"""Running the project's OpenSim-side scripts (tools/, benchmarks/) from tests.

OpenSim 4.6 bundles its own CasADi, so it lives in a separate virtual
environment whose interpreter ``SYMMUSCLE_OPENSIM_PYTHON`` names; tests that
need it are skipped without it."""

import os
import subprocess

import pytest

OPENSIM_PYTHON = os.environ.get("SYMMUSCLE_OPENSIM_PYTHON", "/work/osim-venv/bin/python")

needs_opensim = pytest.mark.skipif(not os.path.exists(OPENSIM_PYTHON),
                                   reason="needs OpenSim's environment (SYMMUSCLE_OPENSIM_PYTHON)")


def run_in_opensim(script, *arguments, cwd, timeout: float = 600) -> subprocess.CompletedProcess:
    """``script`` with ``arguments`` run by OpenSim's interpreter in ``cwd``,
    its output captured as text."""
    return subprocess.run([OPENSIM_PYTHON, str(script), *map(str, arguments)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)
