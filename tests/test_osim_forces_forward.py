"""A muscle-driven forward simulation of an imported OpenSim model against
OpenSim 4.6's Manager (tests/data/opensim_forces_forward.json, written by
tools/opensim_forward.py from the project's leg tests/data/osim/forces.osim
with its forces other than the glute removed: tests/data/osim/forces_glute.osim).

The glute is a Millard2012 muscle with a compliant tendon and activation
dynamics over a WrapSphere (where our path is OpenSim's to rounding), driving
a CustomJoint hip with a spline translation; the knee swings freely.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from opensim_support import needs_opensim, run_in_opensim

ROOT = Path(__file__).parent.parent
REFERENCE = json.loads((ROOT / "tests" / "data" / "opensim_forces_forward.json").read_text())
sys.path.insert(0, str(ROOT / "tools"))

from check_osim_forward import forward  # noqa: E402


@pytest.fixture(scope="module")
def simulated():
    return forward(ROOT / REFERENCE["header"]["simulated_model"], REFERENCE, h=0.0025)


def test_reference_is_a_moving_muscle_driven_run():
    assert REFERENCE["t"][-1] == pytest.approx(1.0)
    assert REFERENCE["excitations"] == {"glute": 0.3}
    assert REFERENCE["initial_activation"]["glute"] == pytest.approx(0.05)
    assert REFERENCE["q_error_estimate"] <= 1e-7
    for values in REFERENCE["q"].values():
        assert max(values) - min(values) > 0.2            # both coordinates move


def test_one_second_follows_opensims_manager(simulated):
    """Radau IIA, h = 2.5 ms: coordinates within 1e-5 rad over 1 s (measured
    1.4e-6 rad, the same at h = 5 ms); the tendon force (up to 154 N) within
    3e-3 N (measured 1.8e-3 N, at 0.01 s while the activation rises; 3.4e-2 N
    at h = 5 ms)."""
    result, errors, forces = simulated
    assert max(errors.values()) <= 1e-5
    assert forces["glute"] <= 3e-3
    # at t = 0 the fibre starts in OpenSim's equilibrium at the default activation
    assert result["glute.force"][0] == pytest.approx(REFERENCE["tendon_force"]["glute"][0],
                                                     rel=1e-8)




@needs_opensim
def test_forward_tools_reproduce_the_reference(tmp_path):
    """tools/opensim_forward.py (0.2 s of the reference run) and
    tools/check_osim_forward.py on what it wrote."""
    reference, used = tmp_path / "forward.json", tmp_path / "used.osim"
    result = run_in_opensim(
        ROOT / "tools" / "opensim_forward.py", ROOT / "tests" / "data" / "osim" / "forces.osim",
        reference, "--remove", "vasti", "gastroc", "hams", "knee_limit", "heel_contact",
        "--duration", "0.2", "--write-model", used, cwd=ROOT / "tools")
    assert result.returncode == 0, result.stderr[-3000:]
    fresh = json.loads(reference.read_text())
    for c, values in fresh["q"].items():
        np.testing.assert_allclose(values, REFERENCE["q"][c][:len(values)], rtol=0, atol=1e-9)
    checked = subprocess.run([sys.executable, str(ROOT / "tools" / "check_osim_forward.py"),
                              str(reference), "--h", "0.0025"],
                             env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True,
                             text=True, timeout=600)
    assert checked.returncode == 0, checked.stderr[-3000:]
    errors = [float(line.split("=")[-1]) for line in checked.stdout.splitlines()
              if "max |q - q_OpenSim|" in line]
    assert len(errors) == 2 and max(errors) <= 1e-5


@needs_opensim
def test_inactive_wraps_and_path_lengths_along_the_trajectory(tmp_path):
    """tools/opensim_forward.py --inactive-wraps writes the model with every wrap
    object inactive and records the path lengths; along that trajectory our
    lengths (tools/check_osim_forward.py --lengths) are OpenSim's to rounding
    (no wrap, so no geometric difference)."""
    reference, used = tmp_path / "forward.json", tmp_path / "used.osim"
    result = run_in_opensim(
        ROOT / "tools" / "opensim_forward.py", ROOT / "tests" / "data" / "osim" / "forces.osim",
        reference, "--remove", "vasti", "gastroc", "hams", "knee_limit", "heel_contact",
        "--duration", "0.1", "--inactive-wraps", "--write-model", used, cwd=ROOT / "tools")
    assert result.returncode == 0, result.stderr[-3000:]
    text = used.read_text()
    assert text.count("<active>false</active>") >= 2 and "<active>true</active>" not in text
    fresh = json.loads(reference.read_text())
    assert len(fresh["length"]["glute"]) == len(fresh["t"])
    out = tmp_path / "lengths.json"
    checked = subprocess.run([sys.executable, str(ROOT / "tools" / "check_osim_forward.py"),
                              str(reference), "--lengths", "--json", str(out)],
                             env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True,
                             text=True, timeout=600)
    assert checked.returncode == 0, checked.stderr[-3000:]
    assert json.loads(out.read_text())["length"]["glute"] <= 1e-12
