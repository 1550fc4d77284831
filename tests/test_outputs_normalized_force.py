"""``normalized_force`` (F/Fo, dimensionless) next to ArtiSynth's ``force_norm``
(|F| in N): values against OpenSim 4.6 (tests/data, written by tools/)."""

import json
from pathlib import Path

import pytest

import symmuscle as sm
from symmuscle.model.description import build_model
from symmuscle.simulation.results import unit_of

DATA = Path(__file__).parent / "data"
BEZIER = json.loads((DATA / "opensim_millard2012_bezier_equilibrium.json").read_text())
ARM = json.loads((DATA / "opensim_arm.json").read_text())


def _initial_outputs(mech):
    dae = mech.dae()
    return dae.evaluate_outputs(dae.x0)


def _point_to_point(material, l, excitation):
    mech = sm.MechModel("mech")
    fixed = mech.add_particle(sm.Particle("fixed", 1.0, 0, 0, 0))
    end = mech.add_particle(sm.Particle("end", 1.0, l, 0, 0))
    fixed.set_dynamic(False)
    end.set_dynamic(False)
    muscle = sm.Muscle("mus")
    muscle.set_material(material)
    muscle.set_excitation(excitation)
    mech.attach_axial_spring(fixed, end, muscle)
    return mech


def _default_case_records():
    case = next(c for c in BEZIER["cases"] if c["name"] == "default_damped")
    records = [r for r in case["records"] if r["converged"] and r["tendon_force"] > 1.0
               and r["activation"] in (0.3, 1.0)]
    return case, records[::4]


CASE, RECORDS = _default_case_records()


@pytest.mark.parametrize("record", RECORDS, ids=lambda r: f"l={r['l']:.4f},a={r['activation']}")
def test_point_to_point_normalized_force_is_opensims_tendon_force_over_fo(record):
    fo = CASE["parameters"]["max_isometric_force"]
    material = sm.Millard2012AxialMuscle(curves="opensim")
    material.set_properties(max_iso_force=fo,
                            opt_fibre_length=CASE["parameters"]["optimal_fiber_length"],
                            tendon_slack_length=CASE["parameters"]["tendon_slack_length"])
    out = _initial_outputs(_point_to_point(material, record["l"], record["activation"]))
    # OpenSim's equilibrium tolerance is 1e-8 Fo on the force error
    assert out["mus.normalized_force"] == pytest.approx(record["tendon_force"] / fo, abs=1e-7)
    assert out["mus.force_norm"] == pytest.approx(record["tendon_force"], abs=1e-4)   # N
    assert out["mus.normalized_force"] * fo == pytest.approx(out["mus.force"], rel=1e-14)


def test_path_muscles_of_the_arm_have_opensims_normalized_force():
    sim = ARM["simulations"]["excited"]
    model = build_model("arm")
    for muscle, excitation in sim["excitations"].items():
        model.axial_spring(muscle).set_excitation(excitation)
    dae = model.dae()
    out = dae.evaluate_outputs(dae.x0)
    for muscle in ARM["model"]["muscles"]:
        name = muscle["name"]
        expected = sim["muscle_force"][name][0] / muscle["max_isometric_force"]
        assert 0.01 < expected < 1.5
        assert out[f"{name}.normalized_force"] == pytest.approx(expected, rel=1e-12)


def test_no_normalized_force_without_a_maximum_isometric_force():
    out = _initial_outputs(_point_to_point(sm.SimpleAxialMuscle(20, 10, 10), 0.5, 1.0))
    assert out["mus.force_norm"] == pytest.approx(20.0)
    assert "mus.normalized_force" not in out
    with pytest.raises(ValueError, match="max_iso_force"):
        sm.Muscle("m", material=sm.SimpleAxialMuscle(20, 10, 10)).get_normalized_force(0.5)


def test_get_normalized_force_of_a_rigid_tendon_muscle():
    material = sm.Millard2012AxialMuscle(10.0, 0.5, 0.0)
    material.rigid_tendon = True
    muscle = sm.Muscle("m", material=material)
    muscle.set_excitation(1.0)
    assert muscle.get_normalized_force(0.5) == pytest.approx(
        muscle.compute_f(0.5) / 10.0, rel=1e-15)
    assert muscle.get_normalized_force(0.5) == pytest.approx(1.0, rel=1e-9)   # lm = lo


def test_units_of_both_norms():
    assert unit_of("mus.force_norm") == "N"
    assert unit_of("mus.normalized_force") == "F/Fo"
