"""OpenSim ExternalLoads files on an imported model: inverse dynamics against
OpenSim's InverseDynamicsSolver (tests/data/opensim_external_loads.json, made
by tools/opensim_external_loads.py), and the reader's errors."""

import json
import os
import shutil
import warnings

import numpy as np
import pytest

from symmuscle.opensim_io import OsimImportWarning, read_external_loads, read_osim_model

DATA = os.path.join(os.path.dirname(__file__), "data")
MODEL = os.path.join(DATA, "osim", "loads_leg.osim")
XML = os.path.join(DATA, "osim", "loads_leg.xml")
MOT = os.path.join(DATA, "osim", "loads_leg.mot")

with open(os.path.join(DATA, "opensim_external_loads.json")) as _stream:
    REFERENCE = json.load(_stream)


def _model(xml=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        return read_osim_model(MODEL, external_loads=xml)


def _generalized_forces(model, case):
    """The model DAE's speed rows (the inverse-dynamics generalized forces) at
    the case's time, coordinates, speeds and accelerations."""
    dae = model.dae()
    names = dae.state_names
    coordinates = [n[:-len(".value")] for n in names if n.endswith(".value")]
    x, xdot = np.zeros(dae.nx), np.zeros(dae.nx)
    for c in coordinates:
        value, speed = names.index(f"{c}.value"), names.index(f"{c}.speed")
        x[value], x[speed] = case["q"][c], case["u"][c]
        xdot[value], xdot[speed] = case["u"][c], case["udot"][c]
    rows = np.asarray(dae.residual_function()(xdot, x, [], [], dae.p0, case["time"])).ravel()
    return {c: rows[names.index(f"{c}.speed")] for c in coordinates}


@pytest.mark.parametrize("table", ["spline", "linear"])
def test_inverse_dynamics_with_external_loads_matches_opensim(table):
    reference = REFERENCE["tables"][table]
    model = _model(os.path.join(DATA, reference["xml"]))
    assert [load.name for load in model.external_forces()] == ["right", "shin", "plate", "twist"]
    for case, expected, unloaded in zip(reference["cases"], reference["with_loads"],
                                        reference["without_loads"]):
        ours = _generalized_forces(model, case)
        names = sorted(expected)
        assert sorted(ours) == names
        scale = max(abs(expected[c]) for c in names)
        error = max(abs(ours[c] - expected[c]) for c in names)
        assert error <= 1e-9 * scale, (case["time"], ours, expected)
        # the loads matter: without them the generalized forces differ by the scale
        assert max(abs(expected[c] - unloaded[c]) for c in names) > 0.3 * scale


@pytest.mark.parametrize("table, kind", [("spline", "natural cubic"), ("linear", "linear")])
def test_load_values_between_samples_match_opensims_functions(table, kind):
    reference = REFERENCE["tables"][table]
    model = _model(os.path.join(DATA, reference["xml"]))
    for case, values in zip(reference["cases"], reference["load_values"]):
        for load in model.external_forces():
            assert load.table.kind == kind
            expected = np.concatenate([values[load.name][part] for part in load.parts])
            ours = load.table.evaluate([case["time"]])[0]
            np.testing.assert_allclose(ours, expected, rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(expected)))


def test_loads_can_be_added_after_reading_and_without_adding():
    model = _model()
    loads = read_external_loads(XML, model, add=False)
    assert [load.name for load in loads] == ["right", "shin", "plate", "twist"]
    assert model.external_forces() == []
    assert loads[0].parts == ["force", "point", "torque"] and loads[3].parts == ["torque"]
    read_external_loads(XML, model)
    assert len(model.external_forces()) == 4
    with pytest.raises(ValueError, match=r"names \['plate', 'right', 'shin', 'twist'\] are "
                                         r"repeated or already components"):
        read_external_loads(XML, model)
    assert len(model.external_forces()) == 4


# -- errors ---------------------------------------------------------------------
def _edited(tmp_path, old, new, count=1):
    """A copy of loads_leg.xml (next to a copy of its data) with ``old``
    replaced by ``new``."""
    text = open(XML).read()
    assert text.count(old) >= count, old
    path = tmp_path / "loads.xml"
    path.write_text(text.replace(old, new, count))
    shutil.copy(MOT, tmp_path / "loads_leg.mot")
    return path


@pytest.mark.parametrize("old, new, message", [
    ("<applied_to_body>foot</applied_to_body>", "<applied_to_body>calcn_r</applied_to_body>",
     r"ExternalForce 'right' <applied_to_body>: 'calcn_r' is not ground, a body or a frame"),
    ("<applied_to_body>foot</applied_to_body>", "",
     r"ExternalForce 'right' has no <applied_to_body>"),
    ("<applied_to_body>foot</applied_to_body>", "<applied_to_body>ground</applied_to_body>",
     r"ExternalForce 'right'.*body must be a rigid body"),
    ("<force_expressed_in_body>thigh</force_expressed_in_body>",
     "<force_expressed_in_body>femur</force_expressed_in_body>",
     r"ExternalForce 'shin' <force_expressed_in_body>: 'femur' is not ground"),
    ("<point_expressed_in_body>shank</point_expressed_in_body>",
     "<point_expressed_in_body>tibia</point_expressed_in_body>",
     r"ExternalForce 'shin' <point_expressed_in_body>: 'tibia' is not ground"),
    ("<force_identifier>ground_force_v</force_identifier>",
     "<force_identifier>ground_force_</force_identifier>",
     r"'right' <force_identifier>: the identifier 'ground_force_' must match exactly 3 "
     r"columns of loads_leg, got \['ground_force_vx'"),
    ("<torque_identifier>twist_torque_</torque_identifier>",
     "<torque_identifier>no_such_column</torque_identifier>",
     r"'twist' <torque_identifier>: the identifier 'no_such_column' must match exactly 3"),
    ("<torque_identifier>twist_torque_</torque_identifier>", "",
     r"ExternalForce 'twist': .*give a force, a torque or both"),
    ("<force_identifier>plate_f</force_identifier>", "",
     r"ExternalForce 'plate': .*a point of application needs a force"),
    ("<datafile>loads_leg.mot</datafile>", "",
     r"<ExternalLoads> has no <datafile>"),
    ("<datafile>loads_leg.mot</datafile>", "<datafile>missing.mot</datafile>",
     r"<datafile> 'missing.mot' does not exist"),
    ("<ExternalLoads name=\"loads_leg\">", "<ExternalLoadz name=\"loads_leg\">",
     r"mismatched tag|not an OpenSim ExternalLoads file"),
])
def test_bad_external_loads_are_refused_naming_the_element(tmp_path, old, new, message):
    path = _edited(tmp_path, old, new)
    model = _model()
    with pytest.raises(ValueError, match=message):
        read_external_loads(path, model)
    assert model.external_forces() == []


def test_a_file_that_is_not_external_loads_is_refused(tmp_path):
    path = tmp_path / "model.xml"
    path.write_text("<OpenSimDocument><Model name='m'/></OpenSimDocument>")
    with pytest.raises(ValueError, match=r"not an OpenSim ExternalLoads file .*<OpenSimDocument>"):
        read_external_loads(path, _model())


def test_entity_declarations_are_refused(tmp_path):
    text = open(XML).read().replace(
        '<?xml version="1.0" encoding="UTF-8" ?>',
        '<?xml version="1.0"?><!DOCTYPE d [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;">]>')
    path = tmp_path / "hostile.xml"
    path.write_text(text.replace("<applied_to_body>foot", "<applied_to_body>&b;foot"))
    with pytest.raises(ValueError, match="entit"):
        read_external_loads(path, _model())


def test_disabled_loads_are_not_added(tmp_path):
    path = _edited(tmp_path, "<applied_to_body>pelvis</applied_to_body>",
                   "<applied_to_body>pelvis</applied_to_body><appliesForce>false</appliesForce>")
    model = _model()
    with pytest.warns(OsimImportWarning, match="'twist' is disabled"):
        loads = read_external_loads(path, model)
    assert [load.name for load in loads] == ["right", "shin", "plate"]
    bad = _edited(tmp_path, "<applied_to_body>pelvis</applied_to_body>",
                  "<applied_to_body>pelvis</applied_to_body><isDisabled>maybe</isDisabled>")
    with pytest.raises(ValueError, match=r"'twist': <isDisabled> must be true or false"):
        read_external_loads(bad, _model())


def test_a_model_kinematics_file_is_ignored_with_a_warning_as_in_opensim(tmp_path):
    reference = read_external_loads(XML, _model(), add=False)
    path = _edited(tmp_path, "<datafile>loads_leg.mot</datafile>",
                   "<datafile>loads_leg.mot</datafile><external_loads_model_kinematics_file>"
                   "ik.mot</external_loads_model_kinematics_file>"
                   "<lowpass_cutoff_frequency_for_load_kinematics>6"
                   "</lowpass_cutoff_frequency_for_load_kinematics>")
    with pytest.warns(OsimImportWarning, match=r"'ik.mot' is ignored, as OpenSim 4.x"):
        loads = read_external_loads(path, _model(), add=False)
    assert [load.name for load in loads] == [load.name for load in reference]
    for ours, theirs in zip(loads, reference):
        assert ours.parts == theirs.parts and ours.body.name == theirs.body.name
        np.testing.assert_array_equal(ours.table.values, theirs.table.values)
    # an empty element, as OpenSim's own files have, says nothing
    empty = _edited(tmp_path, "<datafile>loads_leg.mot</datafile>",
                    "<datafile>loads_leg.mot</datafile>"
                    "<external_loads_model_kinematics_file />")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_external_loads(empty, _model(), add=False)
