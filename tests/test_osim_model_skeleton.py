"""read_osim_model on a skeleton built with OpenSim's API (tools/opensim_leg.py):
body poses, markers, the coupler and a gravity-only simulation against OpenSim 4.6."""

import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from symmuscle.model import CoordinateCoupler, CustomJoint, SimmSpline, SolidJoint
from symmuscle.opensim_io import OsimImportWarning, read_osim_model
from symmuscle.simulation import simulate
from opensim_support import needs_opensim, run_in_opensim

DATA = Path(__file__).parent / "data"
MODEL = DATA / "osim" / "leg_skeleton.osim"
REFERENCE = json.loads((DATA / "opensim_leg_skeleton.json").read_text())
POSE_TOLERANCE = 1e-12       # m, and for rotation matrix entries


@pytest.fixture(scope="module")
def leg():
    model = read_osim_model(MODEL, strict=True)
    return model, model.dae()


def _state(dae, coordinates):
    x = dae.x0.copy()
    for name, value in coordinates.items():
        if (name, "value") in dae.states:
            x[dae.states.slice(name, "value")] = value
            x[dae.states.slice(name, "speed")] = 0.0
    return x


def _body_frames(model, outputs):
    """OpenSim body name -> (origin, rotation) from the outputs of the import."""
    frames = {}
    for name in model.opensim.frames.body_names():
        frame = model.opensim.frames.resolve(f"/bodyset/{name}")
        p = np.asarray(outputs[f"{frame.body.name}.position"])
        R = np.asarray(outputs[f"{frame.body.name}.rotation"]).reshape(3, 3)
        frames[name] = (p + R @ frame.translation, R @ frame.rotation)
    return frames


@pytest.mark.parametrize("k", range(len(REFERENCE["poses"])))
def test_body_and_marker_poses_match_opensim(leg, k):
    model, dae = leg
    pose = REFERENCE["poses"][k]
    outputs = dae.evaluate_outputs(_state(dae, pose["coordinates"]))
    frames = _body_frames(model, outputs)
    assert set(frames) == set(pose["bodies"])
    for name, expected in pose["bodies"].items():
        origin, R = frames[name]
        np.testing.assert_allclose(origin, expected["origin"], rtol=0, atol=POSE_TOLERANCE,
                                   err_msg=name)
        np.testing.assert_allclose(R, expected["rotation"], rtol=0, atol=POSE_TOLERANCE,
                                   err_msg=name)
    fixed = {p.name for p in model.particles() if not p.is_dynamic()}
    assert fixed == {"ground_marker", "slider_marker"}           # markers fixed in ground
    assert {m.name for m in model.frame_markers()} | fixed == set(pose["markers"])
    for name, expected in pose["markers"].items():
        np.testing.assert_allclose(outputs[f"{name}.position"], expected, rtol=0,
                                   atol=POSE_TOLERANCE, err_msg=name)
    # the coupled coordinate is an output that follows the independent one
    assert outputs["patella_beta.value"] == pytest.approx(pose["coordinates"]["patella_beta"],
                                                          abs=1e-14)


def test_structure_of_the_import(leg):
    model, dae = leg
    np.testing.assert_array_equal(model.get_gravity(), [0.0, -9.80665, 0.0])
    assert model.name == "leg_skeleton"
    assert model.opensim.unsupported == []
    assert model.opensim.merged == {"plate": "plate_weld"}         # massless, welded
    assert model.opensim.frames.resolve("/bodyset/plate").body is model.rigid_body("tibia")
    names = [c.name for c in model.coordinates()]
    assert set(names) == set(REFERENCE["poses"][0]["coordinates"])
    # the coupled coordinate has no state
    assert ("patella_beta", "value") not in dae.states
    assert ("knee_angle", "value") in dae.states
    knee = model.joint("knee")
    assert isinstance(knee, CustomJoint) and knee.motion_type("knee_angle") == "rotational"
    assert model.joint("patellar").motion_type("patella_beta") == "rotational"
    # the foot-rooted tree: the pin is used reversed (heel, nearer to ground, is the parent)
    pin = model.joint("shank_pin")
    assert pin.parent is model.rigid_body("heel") and pin.reverse
    assert isinstance(model.joint("mtp"), SolidJoint)
    assert model.coordinate("knee_angle").range == (-0.5, 2.0)
    assert model.coordinate("knee_angle").default_value == 0.3
    (coupler,) = model.coordinate_couplers()
    assert isinstance(coupler, CoordinateCoupler) and coupler.scale_factor == 1.2
    assert isinstance(coupler.function, SimmSpline)


def test_masses_and_mass_centres(leg):
    model, _ = leg
    femur = model.rigid_body("femur")
    assert femur.mass == 7.0
    np.testing.assert_allclose(femur.inertia, [[0.11, 0.004, 0.001], [0.004, 0.02, -0.002],
                                               [0.001, -0.002, 0.1]])
    frame = model.opensim.frames.resolve("/bodyset/femur")
    np.testing.assert_allclose(frame.translation, [0.0, 0.17, -0.005])   # origin - COM


def test_gravity_only_simulation_matches_opensim():
    """0.5 s from a start pose (OpenSim: Manager, RungeKuttaMerson, accuracy
    1e-9); the tree's speeds differ for the BallJoint (OpenSim: angular
    velocity, here angle rates), its angles agree."""
    reference = REFERENCE["simulation"]
    model = read_osim_model(MODEL)
    for name, value in reference["start"].items():
        model.coordinate(name).set_value(value)
    result = simulate(model, 0.5, h=0.005, integrator="radau_iia")
    worst = 0.0
    for sample in reference["samples"]:
        k = result.index(sample["t"])
        assert result.t[k] == pytest.approx(sample["t"], abs=1e-12)
        for name, value in sample["coordinates"].items():
            worst = max(worst, abs(result[f"{name}.value"][k] - value))
    assert worst <= 1e-6, worst


def _with(text, old, new):
    assert old in text
    return text.replace(old, new, 1)


def _edited(tmp_path, old, new, name="edited.osim"):
    path = tmp_path / name
    path.write_text(_with(MODEL.read_text(), old, new))
    return path


def test_unsupported_elements_warn_or_raise_with_strict(tmp_path):
    path = _edited(tmp_path, "<objects>\n\t\t\t\t<CoordinateCouplerConstraint",
                   "<objects>\n<WeldConstraint name=\"extra_weld\"/>"
                   "<CoordinateCouplerConstraint")
    with pytest.warns(OsimImportWarning, match="WeldConstraint 'extra_weld' not imported"):
        model = read_osim_model(path)
    assert [(u.kind, u.name) for u in model.opensim.unsupported] == \
        [("WeldConstraint", "extra_weld")]
    with pytest.raises(ValueError, match="strict=True.*WeldConstraint 'extra_weld'"):
        read_osim_model(path, strict=True)


def test_a_missing_frame_is_named(tmp_path):
    path = _edited(tmp_path, "<socket_parent>../../../bodyset/femur</socket_parent>",
                   "<socket_parent>../../../bodyset/femurX</socket_parent>")
    with pytest.raises(ValueError, match="'../../../bodyset/femurX' \\(resolved to "
                                         "'/bodyset/femurX'"):
        read_osim_model(path)


def test_a_kinematic_loop_is_refused(tmp_path):
    text = MODEL.read_text()
    start = text.index('<WeldJoint name="mtp">')
    end = text.index("</WeldJoint>", start) + len("</WeldJoint>")
    loop = text[start:end].replace('name="mtp"', 'name="mtp_again"')
    path = tmp_path / "loop.osim"
    path.write_text(text[:end] + loop + text[end:])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        with pytest.raises(ValueError, match="closes a kinematic loop"):
            read_osim_model(path)


def test_coordinate_properties_prescribed_and_locked(tmp_path):
    text = _with(MODEL.read_text(), '<Coordinate name="pelvis_tx">',
                 '<Coordinate name="pelvis_tx"><default_speed_value>0.25</default_speed_value>'
                 '<range>-0.4 0.6</range><clamped>true</clamped><prescribed>true</prescribed>'
                 '<prescribed_function><PolynomialFunction><coefficients>0.5 0.2 0.1'
                 '</coefficients></PolynomialFunction></prescribed_function>')
    text = _with(text, '<Coordinate name="ankle_angle">',
                 '<Coordinate name="ankle_angle"><default_value>-0.3</default_value>'
                 '<locked>true</locked>')
    path = tmp_path / "properties.osim"
    path.write_text(text)
    model = read_osim_model(path, strict=True)
    pelvis, ankle = model.coordinate("pelvis_tx"), model.coordinate("ankle_angle")
    assert pelvis.range == (-0.4, 0.6) and pelvis.clamped and pelvis.default_speed == 0.25
    assert pelvis.has_prescribed_motion() and ankle.locked and ankle.get_value() == -0.3
    dae = model.dae()
    assert ("pelvis_tx", "value") not in dae.states and ("ankle_angle", "value") not in dae.states
    y = dae.evaluate_outputs(dae.x0, t=2.0)
    assert y["pelvis_tx.value"] == pytest.approx(0.5 * 4 + 0.2 * 2 + 0.1, abs=1e-15)
    assert y["pelvis_tx.speed"] == pytest.approx(2 * 0.5 * 2 + 0.2, abs=1e-15)
    assert y["ankle_angle.value"] == -0.3


def test_prescribed_without_a_function_is_listed(tmp_path):
    path = _edited(tmp_path, '<Coordinate name="pelvis_tx">',
                   '<Coordinate name="pelvis_tx"><prescribed>true</prescribed>')
    with pytest.warns(OsimImportWarning, match="prescribed without a prescribed_function"):
        model = read_osim_model(path)
    assert model.coordinate("pelvis_tx").is_free


ROOT = Path(__file__).resolve().parent.parent


def _check_tool(reference):
    return subprocess.run([sys.executable, str(ROOT / "tools" / "check_osim_model.py"),
                           str(MODEL), str(reference), "--tolerance", "1e-12"],
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_check_tool_reports_the_leg():
    result = _check_tool(DATA / "opensim_leg_skeleton.json")
    assert result.returncode == 0, result.stdout + result.stderr
    errors = [float(v) for v in re.findall(r"worst \w+ error ([0-9.e+-]+)", result.stdout)]
    assert len(errors) == 3 and max(errors) <= 1e-12 and max(errors) > 0


@needs_opensim
def test_pose_tool_and_check_tool_agree_on_the_leg(tmp_path):
    reference = tmp_path / "leg_poses.json"
    result = run_in_opensim(ROOT / "tools" / "opensim_model_poses.py", MODEL, reference,
                            "--poses", "6", cwd=ROOT / "tools")
    assert result.returncode == 0, result.stderr[-3000:]
    poses = json.loads(reference.read_text())["poses"]
    assert len(poses) == 6 and poses[3]["coordinates"]["patella_beta"] != 0.0
    checked = _check_tool(reference)
    assert checked.returncode == 0, checked.stdout + checked.stderr


def test_a_body_without_a_joint_is_a_free_body(tmp_path):
    text = MODEL.read_text()
    start = text.index('<FreeJoint name="float_free">')
    end = text.index("</FreeJoint>", start) + len("</FreeJoint>")
    path = tmp_path / "free.osim"
    path.write_text(text[:start] + text[end:])
    model = read_osim_model(path, strict=True)
    dae = model.dae()
    assert ("float", "orientation") in dae.states and "float_tx" not in \
        {c.name for c in model.coordinates()}
