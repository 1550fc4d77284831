"""The OpenSim reference for the project's arm (tests/data/opensim_arm.json
and tests/data/osim/arm.osim, written by tools/opensim_arm.py): the file OpenSim
built is the packaged description, the poses cover what the description is
meant to exercise, and OpenSim's numbers are consistent with each other.
"""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from symmuscle.opensim_io import read_osim_muscles

DATA = Path(__file__).resolve().parent / "data"
REFERENCE = json.loads((DATA / "opensim_arm.json").read_text())
PACKAGED = json.loads((Path(__file__).resolve().parents[1] / "symmuscle" / "data"
                       / "arm.json").read_text())
POSES = REFERENCE["poses"]
COORDINATES = REFERENCE["coordinates"]


def test_reference_was_built_from_the_packaged_description():
    assert REFERENCE["model"] == PACKAGED
    assert COORDINATES == [c["name"] for j in PACKAGED["joints"] for c in j["coordinates"]]


def test_the_osim_file_holds_the_described_muscles():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        muscles = {m.name: m for m in read_osim_muscles(DATA / "osim" / "arm.osim")}
    assert list(muscles) == [m["name"] for m in PACKAGED["muscles"]]
    for described in PACKAGED["muscles"]:
        read = muscles[described["name"]]
        assert read.opensim_class == "DeGrooteFregly2016Muscle"
        for name in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                     "pennation_angle_at_optimal"):
            assert read.opensim_properties[name] == described[name]
        assert read.opensim_properties["ignore_tendon_compliance"] is True
        assert read.opensim_properties["ignore_activation_dynamics"] is True
        flagged = {cls for cls, _ in read.unsupported_path}
        expected = {{"conditional": "ConditionalPathPoint", "moving": "MovingPathPoint"}[p["type"]]
                    for p in described["path"] if p["type"] != "point"}
        if described["wraps"]:
            expected.add("PathWrap")
        assert flagged == expected, described["name"]


def test_poses_cover_both_ranges_the_via_point_and_wrapping():
    assert len(POSES) >= 25
    for joint in PACKAGED["joints"]:
        (c,) = joint["coordinates"]
        values = [p["q"][c["name"]] for p in POSES]
        assert min(values) == pytest.approx(c["range"][0]) and \
            max(values) == pytest.approx(c["range"][1])
    bra_via = [any(pt["class"] == "ConditionalPathPoint"
                   for pt in p["muscles"]["BRA"]["current_path"]) for p in POSES]
    assert any(bra_via) and not all(bra_via)
    low, high = PACKAGED["muscles"][2]["path"][1]["range"]
    for pose, active in zip(POSES, bra_via):
        assert active == (low - 1e-5 <= pose["q"]["r_elbow_flex"] <= high + 1e-5)
    for name in ("TRIlong", "TRIlat"):
        wraps = [p["muscles"][name]["wrap_active"]["TRI_wrap"] for p in POSES]
        assert any(wraps) and not all(wraps)


def muscles_and_poses(include_wrapped):
    for pose in POSES:
        for name, record in pose["muscles"].items():
            if include_wrapped or not any(record["wrap_active"].values()):
                yield pose, name, record


def test_moment_arms_are_minus_dl_dq_where_opensim_says_they_should_be():
    """Without wrapping and without a moving point on a same-body segment
    (TRIlat's first segment), computeMomentArm is -dL/dq of OpenSim's length."""
    checked = 0
    for pose, name, record in muscles_and_poses(include_wrapped=False):
        if name == "TRIlat":
            continue
        for c in COORDINATES:
            assert record["moment_arm"][c] == pytest.approx(record["minus_dl_dq"][c],
                                                            abs=2e-9), (name, pose["q"])
            checked += 1
    assert checked > 300


def test_lengthening_speed_is_the_rate_of_opensims_length_without_wrapping():
    """Except for TRIlat at elbow 0, where its MovingPathPoint is clamped to the
    coordinate range: the central difference straddles the clamp there."""
    at_clamp = []
    for pose, name, record in muscles_and_poses(include_wrapped=False):
        rate = -sum(record["minus_dl_dq"][c] * pose["qdot"][c] for c in COORDINATES)
        if name == "TRIlat" and pose["q"]["r_elbow_flex"] == 0.0:
            at_clamp.append(abs(record["lengthening_speed"] - rate))
            continue
        assert record["lengthening_speed"] == pytest.approx(rate, abs=2e-8), (name, pose["q"])
    assert len(at_clamp) == 5 and max(at_clamp) > 1e-4


def test_body_rotations_are_rotations_about_z():
    for pose in POSES:
        for body, transform in pose["bodies"].items():
            R = np.array(transform["rotation"])
            assert np.allclose(R @ R.T, np.eye(3), atol=1e-14)
            assert np.allclose(R[2], [0, 0, 1], atol=1e-15)
            angle = sum(pose["q"][c] for c in COORDINATES[:1 + (body == "forearm")])
            assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(
                np.arctan2(np.sin(angle), np.cos(angle)), abs=1e-13)


@pytest.mark.parametrize("name", ["excited", "passive"])
def test_forward_simulations_are_sampled_finite_and_inside_the_ranges(name):
    run = REFERENCE["simulations"][name]
    assert np.allclose(run["t"], np.arange(101) * 0.01, atol=1e-12)
    assert run["accuracy"] <= 1e-8 and run["q_error_estimate"] < 1e-7
    for joint in PACKAGED["joints"]:
        (c,) = joint["coordinates"]
        q = np.array(run["q"][c["name"]])
        assert q[0] == c["default_value"] and run["qdot"][c["name"]][0] == c["default_speed"]
        assert np.all(np.isfinite(q)) and c["range"][0] <= q.min() and q.max() <= c["range"][1]
    for forces in run["muscle_force"].values():
        assert np.all(np.isfinite(forces)) and min(forces) >= 0.0
