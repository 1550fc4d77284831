"""The jointed demos on the command line: python -m symmuscle demo double_pendulum | arm."""

import numpy as np

from symmuscle import demos
from symmuscle.__main__ import main


def test_demo_arm_writes_csv_and_plot(tmp_path, capsys):
    assert main(["demo", "arm", "--out", str(tmp_path), "--t-final", "0.3"]) == 0
    printed = capsys.readouterr().out
    for name in ("arm.csv", "arm.png"):
        assert (tmp_path / name).stat().st_size > 0
        assert name in printed
    header = (tmp_path / "arm.csv").read_text().splitlines()[0]
    assert "r_elbow_flex.value" in header and "TRIlat.moment_arm.r_elbow_flex" in header


def test_demo_double_pendulum_keeps_its_energy(tmp_path):
    outcome = demos.run_double_pendulum(out_dir=tmp_path, t_final=2.0, h=0.005)
    energy = outcome["result"]["double_pendulum.energy"]
    assert np.ptp(energy) <= 1e-7 * np.max(np.abs(energy))
    assert np.ptp(outcome["result"]["elbow_theta.value"]) > 1.0     # a chaotic swing
    assert all(path.exists() for path in outcome["files"])


def test_arm_demo_flexes_then_extends_within_the_range():
    result = demos.simulate(demos.build_arm(), 1.5, 0.005, "radau_iia")
    elbow = result["r_elbow_flex.value"]
    lo, hi = 0.0, 2.618 + 0.1       # the range, and the overshoot the demo allows
    assert lo < np.min(elbow) and np.max(elbow) < hi
    assert np.max(elbow) - elbow[0] > 1.5                  # the flexor pulse
    np.testing.assert_allclose(result["r_shoulder_elev.value"], 0.0)   # locked
