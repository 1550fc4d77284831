"""A whole project-built OpenSim model (tests/data/osim/forces.osim) read with
read_osim_model, against OpenSim 4.6's paths of the same file
(tests/data/opensim_forces.json; both written by tools/opensim_force_model.py).

The model has a CustomJoint with a spline, rotated offset frames, conditional
and moving path points, a sphere, an ellipsoid and a cylinder wrap, a
CoordinateActuator, a CoordinateLimitForce and a contact force.
"""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from symmuscle.model import CoordinateActuator, RigidCylinder, RigidEllipsoid, RigidSphere
from symmuscle.opensim_io import OsimImportWarning, read_osim_model

DATA = Path(__file__).parent / "data"
REFERENCE = json.loads((DATA / "opensim_forces.json").read_text())
MODEL = DATA / "osim" / "forces.osim"


@pytest.fixture(scope="module")
def imported():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", OsimImportWarning)
        model = read_osim_model(MODEL)
    dae = model.dae()
    rows = []
    for pose in REFERENCE["poses"]:
        x = np.zeros(dae.states.size)
        for name in REFERENCE["coordinates"]:
            x[dae.states.slice(name, "value")] = pose["q"][name]
            x[dae.states.slice(name, "speed")] = pose["qdot"][name]
        out = dae.evaluate_outputs(x)
        for muscle, expected in pose["muscles"].items():
            rows.append(dict(
                muscle=muscle, wraps=any(expected["wrap_active"].values()),
                expected=expected, length=out[f"{muscle}.length"],
                speed=out[f"{muscle}.lengthening_speed"],
                arms={c: out.get(f"{muscle}.moment_arm.{c}", 0.0)
                      for c in REFERENCE["independent"]}))
    return model, [str(w.message) for w in caught], rows


def _worst(rows, key):
    return max(key(r) for r in rows)


def _length(r):
    return abs(r["length"] - r["expected"]["length"])


def _speed(r):
    return abs(r["speed"] - r["expected"]["lengthening_speed"])


def _arm(reference):
    return lambda r: max(abs(r["arms"][c] - r["expected"][reference][c]) for c in r["arms"])


def test_forces_read_and_left_out(imported):
    model, messages, _ = imported
    assert {s.name for s in model.axial_springs()} == {"vasti", "glute", "gastroc", "hams"}
    assert REFERENCE["forces"]["knee_limit"] == "CoordinateLimitForce"
    for name in ("knee_limit", "heel_contact"):
        assert model.find(name) is None
        assert any(f"{REFERENCE['forces'][name]} {name!r} not imported" in m for m in messages)
    (actuator,) = model.actuators()
    assert isinstance(actuator, CoordinateActuator) and actuator.name == "knee_reserve"
    assert actuator.coordinate.name == "knee_angle"
    assert actuator.optimal_force == 150.0 and actuator.control_bounds == (-3.0, 2.0)
    surfaces = {w.surface.name: type(w.surface) for s in model.axial_springs() for w in s.wraps}
    assert surfaces == {"hip_ball": RigidSphere, "calf_egg": RigidEllipsoid,
                        "femur_cyl": RigidCylinder}


def test_unwrapped_paths_match_opensim_to_rounding(imported):
    """Fixed, conditional and moving points (on a rotated offset frame, splines), a
    spline joint: lengths and speeds to 1e-15, -dL/dq to OpenSim's central
    differences (step 1e-6)."""
    _, _, rows = imported
    straight = [r for r in rows if not r["wraps"]]
    assert len(straight) >= 20 and {r["muscle"] for r in straight} >= {"vasti", "glute"}
    assert _worst(straight, _length) <= 1e-15
    assert _worst(straight, _speed) <= 1e-15
    assert _worst(straight, _arm("minus_dl_dq")) <= 5e-10
    fixed_ends = [r for r in straight if r["muscle"] != "vasti"]
    assert _worst(fixed_ends, _arm("moment_arm")) <= 1e-15


def test_moving_point_segment_on_one_body_is_where_opensims_moment_arm_differs(imported):
    """vasti's last segment joins a MovingPathPoint and a point on the shank:
    OpenSim's computeMomentArm applies no force along it, so its knee moment arm
    is not -dL/dq (ours is); about the hip the two agree."""
    _, _, rows = imported
    vasti = [r for r in rows if r["muscle"] == "vasti"]
    knee = [abs(r["arms"]["knee_angle"] - r["expected"]["moment_arm"]["knee_angle"])
            for r in vasti]
    assert min(knee) > 1e-4
    assert max(abs(r["arms"]["hip_flexion"] - r["expected"]["moment_arm"]["hip_flexion"])
               for r in vasti) <= 1e-15


def test_sphere_wrap_matches_opensim(imported):
    _, _, rows = imported
    glute = [r for r in rows if r["muscle"] == "glute" and r["wraps"]]
    assert len(glute) >= 10
    assert _worst(glute, _length) <= 1e-15
    assert _worst(glute, _speed) <= 1e-15
    assert _worst(glute, _arm("moment_arm")) <= 1e-15


def test_cylinder_wrap_is_the_shorter_geodesic(imported):
    """OpenSim's cylinder tangent points are approximate (axial slide), ours are
    the helix geodesic's: never longer (measured 5.7e-7 m at most; moment arms
    2.5e-5 m)."""
    _, _, rows = imported
    wrapped = [r for r in rows if r["muscle"] == "hams" and r["wraps"]]
    assert len(wrapped) == 20
    assert min(r["expected"]["length"] - r["length"] for r in wrapped) >= 0
    assert _worst(wrapped, _length) <= 1e-6
    assert _worst(wrapped, _arm("moment_arm")) <= 5e-5


def test_ellipsoid_wrap_against_opensims_polyline(imported):
    """OpenSim's ellipsoid path is a planar cut through a heuristic surface point,
    its arc a polyline of 1 mm chords, which lies inside the surface curve it
    samples: on shallow wraps (short arcs) OpenSim's length is the shorter, by
    2e-8 m here; elsewhere ours, the geodesic, is shorter (1.7e-4 m at most)."""
    _, _, rows = imported
    wrapped = [r for r in rows if r["muscle"] == "gastroc" and r["wraps"]]
    assert len(wrapped) >= 8
    assert min(r["expected"]["length"] - r["length"] for r in wrapped) >= -1e-7
    assert _worst(wrapped, _length) <= 2e-4
    assert _worst(wrapped, _arm("moment_arm")) <= 2.5e-3
    unwrapped = [r for r in rows if r["muscle"] == "gastroc" and not r["wraps"]]
    assert len(unwrapped) >= 8 and _worst(unwrapped, _length) <= 1e-15
