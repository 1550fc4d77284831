"""The arm's muscle paths (symmuscle/data/arm.json) against OpenSim 4.6
(tests/data/opensim_arm.json, written by the project's tools/opensim_arm.py).

The kinematics of the two hinges (shoulder about ground z, elbow about humerus z at
the joint location) are built here by hand, so only the paths are under test:
via points, BRA's conditional point, TRIlat's moving point and the TRI_wrap cylinder
(quadrant -x) that both triceps heads wrap over.
"""

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from paths_support import HingeChain
from symmuscle.model import (ConditionalPathPoint, Constant, LinearFunction, MovingPathPoint,
                             MultiPointMuscle, PathPoint, RigidCylinder, moment_arms)

ROOT = Path(__file__).parent.parent
ARM = json.loads((ROOT / "symmuscle" / "data" / "arm.json").read_text())
REFERENCE = json.loads((ROOT / "tests" / "data" / "opensim_arm.json").read_text())


def path_function(spec):
    if spec["type"] == "constant":
        return Constant(spec["value"])
    return LinearFunction(*spec["coefficients"])


def arm_paths():
    """(kinematics, {muscle: path}) of the arm description."""
    chain = HingeChain()
    frames, coordinates = {"ground": None}, {}
    for joint in ARM["joints"]:
        assert joint["type"] == "hinge" and not any(joint["orientation_in_parent"])
        (c,) = joint["coordinates"]
        frame, coordinate = chain.add_hinge(joint["child"], frames[joint["parent"]],
                                            joint["location_in_parent"], range=c["range"])
        coordinate.name = c["name"]
        frames[joint["child"]], coordinates[c["name"]] = frame, coordinate
    surfaces = {s["name"]: RigidCylinder(s["name"], s["radius"], s["length"],
                                         frames[s["body"]], s["translation"],
                                         s["xyz_body_rotation"], s["quadrant"])
                for s in ARM["wrap_surfaces"]}
    paths = {}
    for muscle in ARM["muscles"]:
        points = []
        for p in muscle["path"]:
            frame = frames[p["body"]]
            if p["type"] == "point":
                points.append(PathPoint(frame, p["location"]))
            elif p["type"] == "conditional":
                points.append(ConditionalPathPoint(frame, p["location"],
                                                   coordinates[p["coordinate"]], p["range"]))
            else:
                points.append(MovingPathPoint(frame, coordinates[p["coordinate"]],
                                              *(path_function(p[a]) for a in "xyz")))
        wraps = [(surfaces[w["surface"]], w["range"]) for w in muscle["wraps"]]
        paths[muscle["name"]] = MultiPointMuscle(muscle["name"], points=points, wraps=wraps)
    return chain, paths


@pytest.fixture(scope="module")
def evaluated():
    """Our lengths and moment arms at OpenSim's poses, with OpenSim's values."""
    chain, paths = arm_paths()
    names = [c.name for c in chain.coordinates]
    assert names == REFERENCE["coordinates"]
    rows = []
    for name, path in paths.items():
        l = path.path_length(chain)
        f = ca.Function(name, [chain.q], [l, moment_arms(l, chain.q)])
        for pose in REFERENCE["poses"]:
            length, arms = f([pose["q"][c] for c in names])
            expected = pose["muscles"][name]
            rows.append(dict(muscle=name, q=pose["q"], length=float(length),
                             arms=np.array(arms).ravel(), expected=expected,
                             opensim_arms=np.array([expected["minus_dl_dq"][c] for c in names]),
                             wraps=any(expected["wrap_active"].values())))
    return rows


def test_lengths_without_wrapping_match_opensim_exactly(evaluated):
    straight = [r for r in evaluated if not r["wraps"]]
    assert len(straight) > 250
    worst = max(abs(r["length"] - r["expected"]["length"]) for r in straight)
    assert worst <= 1e-15
    # moment arms -dl/dq by AD against OpenSim's own central differences (step 1e-6)
    assert max(np.max(np.abs(r["arms"] - r["opensim_arms"])) for r in straight) <= 5e-10


def test_conditional_point_matches_opensims_current_path(evaluated):
    for r in evaluated:
        if r["muscle"] != "BRA":
            continue
        in_path = any(p["class"] == "ConditionalPathPoint"
                      for p in r["expected"]["current_path"])
        assert in_path == (-1.0 - 1e-5 <= r["q"]["r_elbow_flex"] <= 0.3 + 1e-5)


def test_triceps_wraps_where_opensim_does_and_is_the_shorter_geodesic(evaluated):
    """Where a triceps wraps over TRI_wrap both wrap, ours (the helix geodesic) is never
    longer than OpenSim's path (axial-slide tangent points) and within 20 micrometres."""
    triceps = [r for r in evaluated if r["muscle"] in ("TRIlong", "TRIlat")]
    wrapped = [r for r in triceps if r["wraps"]]
    assert len(wrapped) >= 10
    chain, paths = arm_paths()
    for r in triceps:
        straight = MultiPointMuscle("s", points=paths[r["muscle"]].points)
        unwrapped = float(ca.Function("l", [chain.q], [straight.path_length(chain)])(
            [r["q"][c] for c in REFERENCE["coordinates"]]))
        assert (r["length"] > unwrapped + 1e-9) == r["wraps"]
    differences = [r["expected"]["length"] - r["length"] for r in wrapped]
    assert min(differences) >= 0
    assert max(differences) <= 2e-5
    assert max(np.max(np.abs(r["arms"] - r["opensim_arms"])) for r in wrapped) <= 3e-5


def test_arm_paths_generate_c_code_that_matches(tmp_path):
    """All five lengths and their moment arms as one generated C function (with the
    conditional point, the clamp and the wrap switches as branch-free code)."""
    from symmuscle import codegen
    chain, paths = arm_paths()
    lengths = ca.vertcat(*(path.path_length(chain) for path in paths.values()))
    f = ca.Function("arm_paths", [chain.q], [lengths, moment_arms(lengths, chain.q)],
                    ["q"], ["lengths", "moment_arms"])
    code = codegen.generate(f, str(tmp_path), "arm_paths").build()
    compiled = code.load()["arm_paths"]
    for pose in REFERENCE["poses"][::3]:
        q = [pose["q"][c] for c in REFERENCE["coordinates"]]
        for ours, expected in zip(compiled(q), f(q)):
            expected = np.array(expected)
            np.testing.assert_allclose(np.asarray(ours).reshape(expected.shape), expected,
                                       rtol=1e-12, atol=1e-14)
