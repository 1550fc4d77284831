"""A model file's <defaults> section, as OpenSim 4.6 applies it
(tests/data/osim/file_defaults.osim and expected.json, written by
tools/opensim_models.py): a property a muscle element omits comes from the
default object of its class, a curve object only when the muscle has none."""

import json
from pathlib import Path

import pytest

from symmuscle.opensim_io import read_osim_muscles

DATA = Path(__file__).resolve().parent / "data" / "osim"
EXPECTED = json.loads((DATA / "expected.json").read_text())["models"]


@pytest.fixture(scope="module")
def muscles():
    return {m.name: m for m in read_osim_muscles(DATA / "file_defaults.osim")}


def test_the_file_has_a_defaults_section_and_omits_the_properties():
    text = (DATA / "file_defaults.osim").read_text()
    assert "<defaults>" in text and text.count("<FmaxTendonStrain>") == 1
    muscle = text[text.index('<Millard2012EquilibriumMuscle name="millard_default">'):]
    muscle = muscle[:muscle.index("</Millard2012EquilibriumMuscle>")]
    assert "<ActiveForceLengthCurve" not in muscle and "<TendonForceLengthCurve" in muscle


def test_properties_come_from_the_default_objects_as_in_opensim(muscles):
    expected = EXPECTED["file_defaults.osim"]
    thelen = muscles["thelen_default"]
    assert (thelen.material.fmax_tendon_strain, thelen.material.af) == (
        expected["thelen_default"]["properties"]["FmaxTendonStrain"],
        expected["thelen_default"]["properties"]["Af"]) == (0.033, 0.3)
    assert "FmaxTendonStrain" not in thelen.defaulted and "Flen" in thelen.defaulted
    millard = muscles["millard_default"]
    curves = expected["millard_default"]["curves"]
    assert millard.material.fibre_damping == \
        expected["millard_default"]["properties"]["fiber_damping"] == 0.02
    # the muscle has no active curve element: the default object's curve is used ...
    assert millard.material.active_min_norm_fibre_length == \
        curves["ActiveForceLengthCurve"]["min_norm_active_fiber_length"] == 0.3
    # ... but it has its own tendon curve element, so the default object's is not
    assert millard.material.tendon_strain_at_one_norm_force == \
        curves["TendonForceLengthCurve"]["strain_at_one_norm_force"] == 0.049


@pytest.mark.parametrize("name", ["millard_default", "thelen_default"])
def test_static_tendon_force_equals_opensims(muscles, name):
    reference = EXPECTED["file_defaults.osim"][name]["equilibrium"]
    material = muscles[name].material
    lm = material.compute_lm_with_constant_vm(reference["length"], 0.0, reference["activation"])
    force = material.tendon_force(reference["length"], lm)
    assert abs(force - reference["tendon_force"]) <= 1e-6 * material.max_iso_force
    other = EXPECTED["defaults.osim"][name]["equilibrium"]["tendon_force"]
    if name == "thelen_default":   # the default object changes the answer
        assert abs(other - reference["tendon_force"]) > 1e-4 * material.max_iso_force
