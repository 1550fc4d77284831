"""EquilibriumMuscleDemo against ArtiSynth's own numbers (spec/facts.md section 5)."""

import numpy as np
import pytest

from symmuscle.demos import build_equilibrium_muscle_demo, run_equilibrium_muscle
from symmuscle.simulation import read_csv, simulate
from symmuscle.verification import ARTISYNTH_DEMO_TABLE

# t, l, F with force-velocity, F with ignoreForceVelocity (bottom muscle forceNorm)
FACTS = ARTISYNTH_DEMO_TABLE


@pytest.fixture(scope="module", params=[False, True], ids=["fv", "ignore_fv"])
def backward_euler(request):
    mech = build_equilibrium_muscle_demo(ignore_force_velocity=request.param)
    return request.param, simulate(mech, 2.0, 0.01, "backward_euler")


def test_initial_muscle_length():
    mech = build_equilibrium_muscle_demo()
    assert mech.get("mus1").get_muscle_length() == pytest.approx(0.239253058397022, abs=1e-12)
    np.testing.assert_allclose(mech.particle("pc0").get_position()[0], 0.239253058397022,
                               atol=1e-12)


def test_equilibrium_force_matches_artisynth(backward_euler):
    ignore, r = backward_euler
    for t, length, with_fv, without_fv in FACTS:
        k = r.index(t)
        assert r.t[k] == pytest.approx(t)
        assert r["mus1.length"][k] == pytest.approx(length, abs=1e-12)
        expected = without_fv if ignore else with_fv
        # README: 1.0e-7 relative, the root tolerance of the model-level solve
        assert r["mus1.force_norm"][k] == pytest.approx(expected, rel=5e-7)


def test_separate_muscle_and_tendon_agree_with_the_equilibrium_muscle(backward_euler):
    _, r = backward_euler
    difference = np.abs(r["mus0.force_norm"] - r["mus1.force_norm"])
    assert difference.max() < 3e-4  # N, on forces of 1.5 to 17 N (README: 2.6e-4 N)
    assert difference.max() > 0  # two different models, not one
    # at the 1e-5 kg junction, tendon minus muscle force is its (backward Euler) inertia
    velocity = r["pc0.velocity"][:, 0]
    inertia = 1e-5 * np.diff(velocity) / 0.01
    np.testing.assert_allclose(r["tendon.force_norm"][1:] - r["mus0.force_norm"][1:], inertia,
                               atol=1e-9)
    assert np.abs(inertia).max() > 1e-4  # and it matters at the 1e-4 N level


def test_python_controller_gives_the_prescribed_motion_result():
    symbolic = simulate(build_equilibrium_muscle_demo(), 1.0, 0.01)
    controlled = simulate(build_equilibrium_muscle_demo(controller="python"), 1.0, 0.01)
    np.testing.assert_allclose(controlled["mus0.force_norm"], symbolic["mus0.force_norm"],
                               rtol=1e-9)
    np.testing.assert_allclose(controlled["mus1.force_norm"], symbolic["mus1.force_norm"],
                               rtol=1e-9)


def test_radau_iia_handles_the_stiff_junction():
    r = simulate(build_equilibrium_muscle_demo(), 2.0, 0.01, "radau_iia")
    assert np.max(np.abs(r["mus0.force_norm"] - r["mus1.force_norm"])) < 1e-3
    # backward Euler's table is reproduced to its own first-order accuracy
    k = r.index(0.25)
    assert r["mus1.force_norm"][k] == pytest.approx(FACTS[2][2], rel=1e-3)


def test_demo_writes_figure_and_csv(tmp_path):
    outcome = run_equilibrium_muscle(tmp_path, t_final=0.3)
    csv, png = outcome["files"]
    assert png.stat().st_size > 10000
    table = read_csv(csv)
    assert table["fv.mus1.force_norm"][0] == pytest.approx(FACTS[0][2], rel=1e-9)
    assert set(outcome["max_difference"]) == {"fv", "ignore_fv"}


def test_demo_command(tmp_path, capsys):
    from symmuscle.__main__ import main

    assert main(["demo", "equilibrium_muscle", "--out", str(tmp_path), "--t-final", "0.1"]) == 0
    printed = capsys.readouterr().out
    assert "equilibrium_muscle.png" in printed and "largest |muscle/tendon" in printed
    assert main(["demo", "simple_muscle", "--out", str(tmp_path), "--t-final", "0.2",
                 "--excitation", "0.5"]) == 0
    table = read_csv(tmp_path / "simple_muscle.csv")
    assert table["excited.mus.force_norm"][0] == pytest.approx(15.0)
    with pytest.raises(SystemExit):
        main(["demo", "simple_muscle", "--out", str(tmp_path), "--excitation", "lots"])
