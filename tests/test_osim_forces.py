"""The forces of whole OpenSim models (symmuscle.opensim_io.model_forces), against
OpenSim 4.6 and on small synthetic files.

The skeleton here is built by hand (the project's arm description without its
muscles, or a few bodies), with a frame resolver of the interface the model
reader gives, so only the force import is under test.
"""

import json
import math
import warnings
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from symmuscle.model import (CoordinateActuator, HingeJoint, MechModel, MovingPathPoint,
                             MultiPointMuscle, RigidBody, RigidCylinder, RigidEllipsoid,
                             RigidSphere, build_model)
from symmuscle.model.coordinates import Coordinate
from symmuscle.opensim_io import OsimImportWarning, read_osim_model
from symmuscle.opensim_io.model_forces import UnsupportedForce, add_osim_forces
from symmuscle.opensim_io.xml import parse_xml, parse_xml_bytes

ROOT = Path(__file__).parent.parent
REFERENCE = json.loads((ROOT / "tests" / "data" / "opensim_arm.json").read_text())
ARM_OSIM = ROOT / "tests" / "data" / "osim" / "arm.osim"
ELBOW_RANGE = next(c["range"] for j in REFERENCE["model"]["joints"] for c in j["coordinates"]
                   if c["name"] == "r_elbow_flex")


class Frames:
    """A frame resolver: socket path -> (body, rotation, translation)."""

    def __init__(self, frames):
        self.frames = frames
        self.owners = []

    def resolve(self, socket_path, owner_path):
        self.owners.append(owner_path)
        if socket_path not in self.frames:
            raise ValueError(f"no frame {socket_path!r}")
        return self.frames[socket_path]


def frame(body, rotation=np.eye(3), translation=(0, 0, 0)):
    return SimpleNamespace(body=body, rotation=np.asarray(rotation, float),
                           translation=np.asarray(translation, float))


def arm_skeleton():
    """The arm of symmuscle/data/arm.json without muscles, and its frame resolver."""
    description = json.loads((ROOT / "symmuscle" / "data" / "arm.json").read_text())
    description = {**description, "muscles": [], "wrap_surfaces": []}
    model = build_model(description)
    frames = {"/ground": frame(None)}
    for body in description["bodies"]:
        frames[f"/bodyset/{body['name']}"] = frame(model.rigid_body(body["name"]),
                                                   translation=-np.array(body["mass_center"]))
    coordinates = {c.name: c for c in model.coordinates()}
    return model, Frames(frames), coordinates


@pytest.fixture(scope="module")
def arm():
    model, frames, coordinates = arm_skeleton()
    root = parse_xml(ARM_OSIM, empty_as_absent=True)
    unsupported = add_osim_forces(model, root.find("Model"), frames, coordinates,
                                  str(ARM_OSIM), strict=False)
    return model, model.dae(), unsupported, frames


def _state(dae, pose):
    x = np.zeros(dae.states.size)
    for name, value in pose["q"].items():
        x[dae.states.slice(name, "value")] = value
        x[dae.states.slice(name, "speed")] = pose["qdot"][name]
    return x


def test_arm_imports_every_muscle_with_its_path(arm):
    model, _, unsupported, frames = arm
    assert unsupported == []
    names = [m["name"] for m in REFERENCE["model"]["muscles"]]
    muscles = [s for s in model.axial_springs() if isinstance(s, MultiPointMuscle)]
    assert [m.name for m in muscles] == names
    bra = model.axial_spring("BRA")
    assert [type(p).__name__ for p in bra.points] == ["PathPoint", "ConditionalPathPoint",
                                                      "PathPoint"]
    trilat = model.axial_spring("TRIlat")
    assert any(isinstance(p, MovingPathPoint) for p in trilat.points)
    (wrap,) = trilat.wraps
    assert isinstance(wrap.surface, RigidCylinder) and wrap.range == (-1, -1)
    # one surface shared by both triceps heads
    assert model.axial_spring("TRIlong").wraps[0].surface is wrap.surface
    assert "/forceset/TRIlat/path/TRIlat-P2" in frames.owners


@pytest.fixture(scope="module")
def whole_arm():
    """tests/data/osim/arm.osim read whole by read_osim_model."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", OsimImportWarning)     # nothing is left out
        model = read_osim_model(ARM_OSIM)
    return model, model.dae()


@pytest.mark.parametrize("reader", ["arm", "whole_arm"])
def test_arm_paths_match_opensim(reader, request):
    """Unwrapped lengths to rounding (1e-15 m), moment arms -dL/dq to OpenSim's own
    central differences (5e-10 m); wrapped: our helix geodesic against OpenSim's
    approximate tangent points, never longer and within 2e-5 m."""
    dae = request.getfixturevalue(reader)[1]
    worst = {True: [0.0, 0.0], False: [0.0, 0.0]}
    shorter, speed = [], 0.0
    for pose in REFERENCE["poses"]:
        out = dae.evaluate_outputs(_state(dae, pose))
        for name, expected in pose["muscles"].items():
            wraps = any(expected["wrap_active"].values())
            # at a range end of TRIlat's MovingPathPoint (elbow 0) OpenSim takes the
            # slope inside the range, ours is the mean of both sides (as OpenSim's
            # central differences)
            at_kink = name == "TRIlat" and pose["q"]["r_elbow_flex"] in ELBOW_RANGE
            if not wraps and not at_kink:
                speed = max(speed, abs(out[f"{name}.lengthening_speed"]
                                       - expected["lengthening_speed"]))
            length_error = out[f"{name}.length"] - expected["length"]
            if wraps:
                shorter.append(-length_error)
            arm_error = max(abs(out.get(f"{name}.moment_arm.{c}", 0.0) - expected["minus_dl_dq"][c])
                            for c in REFERENCE["coordinates"])
            worst[wraps] = [max(worst[wraps][0], abs(length_error)),
                            max(worst[wraps][1], arm_error)]
    assert worst[False][0] <= 1e-15
    assert worst[False][1] <= 5e-10
    assert speed <= 1e-15
    assert len(shorter) >= 10 and min(shorter) >= 0 and max(shorter) <= 2e-5
    assert worst[True][1] <= 3e-5


def test_arm_muscles_have_the_files_materials(arm):
    model, _, _, _ = arm
    for spec in REFERENCE["model"]["muscles"]:
        muscle = model.axial_spring(spec["name"])
        assert muscle.material.max_iso_force == pytest.approx(spec["max_isometric_force"],
                                                              rel=1e-15)
        assert muscle.material.opt_fibre_length == pytest.approx(spec["optimal_fiber_length"],
                                                                 rel=1e-15)
        assert muscle.material.rigid_tendon is True
        assert muscle.activation_dynamics is False


# -- a synthetic file --------------------------------------------------------------

SYNTHETIC = """<OpenSimDocument Version="40000"><Model name="synthetic">
<BodySet><objects>
  <Body name="a"><mass>1</mass><mass_center>0 0.1 0</mass_center>
    <WrapObjectSet><objects>
      <WrapSphere name="ball"><translation>0.01 0.02 0.03</translation>
        <xyz_body_rotation>0.1 0.2 0.3</xyz_body_rotation><quadrant>-y</quadrant>
        <radius>0.04</radius></WrapSphere>
      <WrapEllipsoid name="egg"><dimensions>0.03 0.04 0.05</dimensions>
        <active>false</active></WrapEllipsoid>
      <WrapTorus name="ring"><inner_radius>0.01</inner_radius></WrapTorus>
    </objects></WrapObjectSet>
  </Body>
</objects></BodySet>
<ForceSet><objects>
  <DeGrooteFregly2016Muscle name="m1">
    <GeometryPath name="path"><PathPointSet><objects>
      <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame>
        <location>0 0.3 0</location></PathPoint>
      <MovingPathPoint name="v"><socket_parent_frame>/jointset/j/a_offset</socket_parent_frame>
        <socket_x_coordinate>/jointset/j/q</socket_x_coordinate>
        <socket_y_coordinate>/jointset/j/q</socket_y_coordinate>
        <x_location><SimmSpline><x>0 0.5 1 1.5</x><y>0.01 0.02 0.05 0.03</y></SimmSpline></x_location>
        <y_location><LinearFunction><coefficients>0.1 0.02</coefficients></LinearFunction></y_location>
        <z_location><Constant><value>0.2</value></Constant></z_location>
      </MovingPathPoint>
      <ConditionalPathPoint name="c"><socket_parent_frame>/bodyset/a</socket_parent_frame>
        <location>0.1 0 0</location><socket_coordinate>/jointset/j/q</socket_coordinate>
        <range>-0.5 0.5</range></ConditionalPathPoint>
      <PathPoint name="i"><socket_parent_frame>/bodyset/a</socket_parent_frame>
        <location>0 -0.2 0</location></PathPoint>
    </objects></PathPointSet>
    <PathWrapSet><objects>
      <PathWrap name="w1"><wrap_object>ball</wrap_object><range>1 3</range></PathWrap>
      <PathWrap name="w2"><wrap_object>egg</wrap_object><method>midpoint</method></PathWrap>
    </objects></PathWrapSet></GeometryPath>
    <max_isometric_force>300</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length>
    <tendon_slack_length>0.2</tendon_slack_length>
  </DeGrooteFregly2016Muscle>
  <Thelen2003Muscle name="m2">
    <GeometryPath><PathPointSet><objects>
      <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame><location>0 0.3 0</location></PathPoint>
      <PathPoint name="i"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0 -0.2 0</location></PathPoint>
    </objects></PathPointSet>
    <PathWrapSet><objects><PathWrap><wrap_object>ring</wrap_object></PathWrap></objects></PathWrapSet>
    </GeometryPath>
  </Thelen2003Muscle>
  <CoordinateActuator name="reserve"><coordinate>q</coordinate><optimal_force>50</optimal_force>
    <min_control>-2</min_control></CoordinateActuator>
  <HuntCrossleyForce name="contact"/>
</objects></ForceSet>
</Model></OpenSimDocument>"""

OFFSET_ROTATION = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
OFFSET_TRANSLATION = np.array([0.05, -0.1, 0.02])


def synthetic(text=SYNTHETIC, strict=False):
    model = MechModel("synthetic")
    body = model.add_rigid_body(RigidBody("a", 1.0, (0.01, 0.01, 0.01)))
    q = Coordinate("q", range=(-1.0, 1.0))
    model.add_joint(HingeJoint("j", None, body, coordinates=[q]))
    frames = Frames({"/ground": frame(None), "/bodyset/a": frame(body, translation=(0, -0.1, 0)),
                     "/jointset/j/a_offset": frame(body, OFFSET_ROTATION, OFFSET_TRANSLATION)})
    root = parse_xml_bytes(text.encode(), "synthetic.osim", empty_as_absent=True)
    unsupported = add_osim_forces(model, root.find("Model"), frames, {"q": q},
                                  "synthetic.osim", strict)
    return model, unsupported, q


def test_synthetic_file_lists_what_it_leaves_out():
    model, unsupported, _ = synthetic()
    assert all(isinstance(u, UnsupportedForce) for u in unsupported)
    kinds = {(u.kind, u.name): u.reason for u in unsupported}
    assert set(kinds) == {("Thelen2003Muscle", "m2"), ("HuntCrossleyForce", "contact")}
    assert "WrapTorus 'ring'" in kinds[("Thelen2003Muscle", "m2")]
    assert "contact" in kinds[("HuntCrossleyForce", "contact")]
    assert model.find("m2") is None and model.find("contact") is None


def test_synthetic_strict_raises_naming_the_force():
    with pytest.raises(ValueError, match="Thelen2003Muscle 'm2' is not supported"):
        synthetic(strict=True)


def test_coordinate_actuator_is_imported_with_openims_default_bounds():
    model, _, q = synthetic()
    (actuator,) = model.actuators()
    assert isinstance(actuator, CoordinateActuator) and actuator.coordinate is q
    assert actuator.name == "reserve" and actuator.optimal_force == 50.0
    assert actuator.control_bounds == (-2.0, math.inf)


def test_wrap_objects_keep_pose_quadrant_and_active():
    model, _, _ = synthetic()
    m1 = model.axial_spring("m1")
    (ball, w1), (egg, w2) = ((w.surface, w.range) for w in m1.wraps)
    assert isinstance(ball, RigidSphere) and ball.radius == 0.04 and w1 == (1, 3)
    np.testing.assert_allclose(ball.translation, [0.01, -0.08, 0.03], atol=1e-17)
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(0.1), -s(0.1)], [0, s(0.1), c(0.1)]])
    ry = np.array([[c(0.2), 0, s(0.2)], [0, 1, 0], [-s(0.2), 0, c(0.2)]])
    rz = np.array([[c(0.3), -s(0.3), 0], [s(0.3), c(0.3), 0], [0, 0, 1]])
    np.testing.assert_allclose(ball.rotation, rx @ ry @ rz, atol=1e-15)
    assert ball.quadrant == (1, -1.0) and ball.active
    assert isinstance(egg, RigidEllipsoid) and not egg.active and w2 == (-1, -1)
    np.testing.assert_array_equal(egg.dimensions, [0.03, 0.04, 0.05])


def test_moving_point_in_a_rotated_offset_frame():
    """Local position = offset translation + offset rotation @ (fx, fy, fz)(clamped q);
    the unconnected z socket evaluates its function at 0; the spline is OpenSim's
    (knots reproduced exactly)."""
    model, _, q = synthetic()
    point = model.axial_spring("m1").points[1]
    assert isinstance(point, MovingPathPoint) and point.coordinate is q
    symbol = ca.SX.sym("q")
    kinematics = SimpleNamespace(coordinate_value=lambda c: symbol)
    f = ca.Function("f", [symbol], [point.local_location(kinematics)])
    for value, fx in ((0.0, 0.01), (0.5, 0.02), (1.0, 0.05), (1.7, 0.05)):
        expected = OFFSET_TRANSLATION + OFFSET_ROTATION @ np.array(
            [fx, 0.1 * min(value, 1.0) + 0.02, 0.2])
        np.testing.assert_allclose(np.array(f(value)).ravel(), expected, rtol=0, atol=1e-16)


def test_conditional_and_fixed_points_are_shifted_to_the_centre_of_mass():
    model, _, q = synthetic()
    origin, _, conditional, insertion = model.axial_spring("m1").points
    assert origin.frame is None
    np.testing.assert_array_equal(origin.location, [0, 0.3, 0])
    np.testing.assert_allclose(conditional.location, [0.1, -0.1, 0], atol=1e-17)
    assert conditional.coordinate is q and conditional.range == (-0.5, 0.5)
    np.testing.assert_allclose(insertion.location, [0, -0.3, 0], atol=1e-17)


@pytest.mark.parametrize("old, new, message", [
    ("<wrap_object>ball</wrap_object>", "<wrap_object>none</wrap_object>",
     "no wrap object named 'none'"),
    ("<socket_coordinate>/jointset/j/q</socket_coordinate>",
     "<socket_coordinate>/jointset/j/knee</socket_coordinate>", "unknown coordinate"),
    ("<location>0.1 0 0</location>", "<location>0.1 zero 0</location>", "<location>"),
    ("<socket_parent_frame>/bodyset/a</socket_parent_frame>\n        <location>0.1",
     "<socket_parent_frame>/bodyset/b</socket_parent_frame>\n        <location>0.1",
     "frame '/bodyset/b'"),
    ("<range>-0.5 0.5</range>", "<range>0.5 -0.5</range>", "lo <= hi"),
    ("<radius>0.04</radius>", "<radius>-0.04</radius>", "radius"),
    ("<optimal_force>50</optimal_force>", "<optimal_force>fifty</optimal_force>",
     "<optimal_force> must be a number"),
])
def test_bad_values_are_errors_naming_the_element(old, new, message):
    assert old in SYNTHETIC
    with pytest.raises(ValueError, match=message):
        synthetic(SYNTHETIC.replace(old, new, 1))


def test_moving_point_on_two_coordinates_is_unsupported():
    text = SYNTHETIC.replace("<socket_y_coordinate>/jointset/j/q</socket_y_coordinate>",
                             "<socket_y_coordinate>/jointset/j/r</socket_y_coordinate>")
    model, unsupported, _ = synthetic(text)
    assert model.find("m1") is None
    assert any(u.name == "m1" and "several coordinates" in u.reason for u in unsupported)
