"""The path reference and check tools (tools/opensim_model_paths.py in OpenSim's
environment, tools/check_osim_paths.py in ours) on the project's models."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from opensim_support import needs_opensim, run_in_opensim

ROOT = Path(__file__).parent.parent
ARM = ROOT / "tests" / "data" / "osim" / "arm.osim"
sys.path.insert(0, str(ROOT / "tools"))

from check_osim_paths import compare, report  # noqa: E402


def _run_check(*arguments):
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / "tools" / "check_osim_paths.py"),
                           *map(str, arguments)], env=environment, capture_output=True,
                          text=True, timeout=900)


def test_check_reports_worst_errors_per_muscle_and_group():
    """On the project's leg (its ellipsoid path left out for speed): the unwrapped
    vasti and the sphere path glute to rounding, vasti's knee moment arm against
    computeMomentArm at OpenSim's same-body-segment difference."""
    reference = json.loads((ROOT / "tests" / "data" / "opensim_forces.json").read_text())
    results = compare(ROOT / "tests" / "data" / "osim" / "forces.osim", reference,
                      per_muscle=True, skip={"gastroc"})
    assert results["vasti"]["length"][0] <= 1e-15 and not results["vasti"]["wraps"]
    assert results["vasti"]["minus_dl_dq"][0] <= 5e-10
    assert results["vasti"]["moment_arm"][0] > 1e-3
    assert results["glute"]["wraps"] and results["glute"]["moment_arm"][0] <= 1e-15
    assert results["gastroc"].get("missing")
    text = report(results, reference, "forces.osim")
    assert "paths without wrapping (1):" in text and "paths with wrapping (2):" in text
    assert "not imported: gastroc" in text


@needs_opensim
def test_path_tool_and_check_tool_on_the_arm(tmp_path):
    reference = tmp_path / "arm_paths.json"
    result = run_in_opensim(ROOT / "tools" / "opensim_model_paths.py", ARM, reference,
                            "--poses", "4", cwd=ROOT / "tools")
    assert result.returncode == 0, result.stderr[-3000:]
    data = json.loads(reference.read_text())
    assert len(data["poses"]) == 4 and data["independent"] == ["r_shoulder_elev",
                                                               "r_elbow_flex"]
    assert set(data["poses"][0]["muscles"]["TRIlat"]["moment_arm"]) == set(data["independent"])
    checked = _run_check(ARM, reference, "--json", tmp_path / "worst.json")
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "paths without wrapping (3):" in checked.stdout
    worst = json.loads((tmp_path / "worst.json").read_text())["muscles"]
    assert max(worst[m]["length"][0] for m in ("BIClong", "BICshort", "BRA")) <= 1e-15
