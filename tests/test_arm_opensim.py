"""The arm (symmuscle/data/arm.json) against OpenSim 4.6 (tests/data/opensim_arm.json,
written by tools/opensim_arm.py).

Where the arm's geometry is consistent and differentiable and OpenSim's is not,
the tests pin the measured difference and its cause:

* wrapping: OpenSim's cylinder tangent points are approximate (axial slide), ours
  are the geodesic; lengths differ by up to 1.7e-5 m when a triceps wraps;
* TRIlat's origin and its MovingPathPoint are both on the humerus; OpenSim applies
  no force along that segment (computeMomentArm and the applied forces skip it),
  so its elbow moment arm is -dL/dq + d(segment)/dq and its dynamics do not conserve
  the path's power.  Ours is -dL/dq everywhere.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from paths_support import coordinate_state
from symmuscle.model.description import build_model
from symmuscle.simulation import simulate

REFERENCE = json.loads((Path(__file__).parent / "data" / "opensim_arm.json").read_text())
COORDINATES = REFERENCE["coordinates"]
MUSCLES = [m["name"] for m in REFERENCE["model"]["muscles"]]
CENTERS = {b["name"]: np.array(b["mass_center"]) for b in REFERENCE["model"]["bodies"]}
TRILAT = next(m for m in REFERENCE["model"]["muscles"] if m["name"] == "TRIlat")


@pytest.fixture(scope="module")
def arm():
    model = build_model("arm")
    return model, model.dae()


def _wraps(pose, muscle):
    return any(pose["muscles"][muscle]["wrap_active"].values())


def test_body_poses_match_opensim(arm):
    _, dae = arm
    worst = 0.0
    for pose in REFERENCE["poses"]:
        out = dae.evaluate_outputs(coordinate_state(dae, pose["q"], pose["qdot"]))
        for body, expected in pose["bodies"].items():
            R = out[f"{body}.rotation"].reshape(3, 3)
            origin = out[f"{body}.position"] - R @ CENTERS[body]
            worst = max(worst, np.max(np.abs(origin - expected["position"])),
                        np.max(np.abs(R - np.array(expected["rotation"]))))
    assert worst <= 1e-15


def test_path_lengths_and_moment_arms_match_opensim(arm):
    _, dae = arm
    straight, wrapped = {"length": 0, "arm": 0}, {"length": 0, "arm": 0}
    for pose in REFERENCE["poses"]:
        out = dae.evaluate_outputs(coordinate_state(dae, pose["q"], pose["qdot"]))
        for muscle in MUSCLES:
            expected = pose["muscles"][muscle]
            worst = wrapped if _wraps(pose, muscle) else straight
            worst["length"] = max(worst["length"],
                                  abs(out[f"{muscle}.length"] - expected["length"]))
            for c in COORDINATES:
                ours = out.get(f"{muscle}.moment_arm.{c}", 0.0)
                # OpenSim's own -dL/dq (central differences, step 1e-6)
                worst["arm"] = max(worst["arm"], abs(ours - expected["minus_dl_dq"][c]))
    assert straight["length"] <= 1e-15
    assert straight["arm"] <= 5e-10           # finite-difference noise of the reference
    # wrapping: geodesic tangent points against OpenSim's approximate ones (measured
    # 1.7e-5 m and 2.5e-5 m)
    assert 1e-7 < wrapped["length"] <= 2e-5
    assert wrapped["arm"] <= 3e-5


def test_lengthening_speeds_match_opensim_where_its_speed_is_dl_dt(arm):
    _, dae = arm
    worst = 0.0
    for pose in REFERENCE["poses"]:
        out = dae.evaluate_outputs(coordinate_state(dae, pose["q"], pose["qdot"]))
        for muscle in MUSCLES:
            # OpenSim's speed is not dL/dt over a wrap, nor for a MovingPathPoint at
            # the end of its coordinate's range (it uses f'(q) there, we the clamp's
            # one-sided derivative)
            if _wraps(pose, muscle) or (muscle == "TRIlat" and pose["q"]["r_elbow_flex"] <= 0):
                continue
            worst = max(worst, abs(out[f"{muscle}.lengthening_speed"]
                                   - pose["muscles"][muscle]["lengthening_speed"]))
    assert worst <= 1e-15


def _trilat_same_body_arm(elbow):
    """d|f(q) - origin|/dq of TRIlat's humerus-only segment (the part OpenSim skips)."""
    origin = np.array(TRILAT["path"][0]["location"])
    moving = TRILAT["path"][1]
    slope, intercept = moving["x"]["coefficients"]
    lo, hi = REFERENCE["model"]["joints"][1]["coordinates"][0]["range"]
    q = np.clip(elbow, lo, hi)
    point = np.stack([slope * q + intercept, np.full_like(q, moving["y"]["value"]),
                      np.full_like(q, moving["z"]["value"])], axis=1)
    d = point - origin
    return d[:, 0] * slope / np.linalg.norm(d, axis=1)


@pytest.mark.parametrize("case", ["excited", "passive"])
def test_residual_on_opensims_trajectory_is_opensims_moment_arm_convention(case):
    """Our residual (inverse dynamics minus muscle generalized forces) evaluated on
    OpenSim's simulated trajectory is zero at the shoulder and, at the elbow, equals the
    generalized force OpenSim leaves out for TRIlat's same-body segment, while neither
    triceps wraps: mass matrix, bias forces, gravity, all five muscle forces and their
    moment arms agree."""
    sim = REFERENCE["simulations"][case]
    model = build_model("arm")
    for muscle, excitation in sim["excitations"].items():
        model.axial_spring(muscle).set_excitation(excitation)
    dae = model.dae()
    t = np.array(sim["t"])
    q = np.array([sim["q"][c] for c in COORDINATES]).T
    u = np.array([sim["qdot"][c] for c in COORDINATES]).T
    a = CubicSpline(t, u).derivative()(t)
    n = len(t)
    x, xdot = np.zeros((n, dae.states.size)), np.zeros((n, dae.states.size))
    for k, c in enumerate(COORDINATES):
        x[:, dae.states.slice(c, "value")], x[:, dae.states.slice(c, "speed")] = \
            q[:, k:k + 1], u[:, k:k + 1]
        xdot[:, dae.states.slice(c, "value")], xdot[:, dae.states.slice(c, "speed")] = \
            u[:, k:k + 1], a[:, k:k + 1]
    U, P = np.tile(dae.u0[:, None], n), np.tile(dae.p0[:, None], n)
    arguments = (xdot.T, x.T, np.zeros((0, n)), U, P, t[None, :])
    residual = np.asarray(dae.residual_function().map(n)(*arguments)).T
    tension = np.asarray(dae.output_function(["TRIlat.force"]).map(n)(*arguments)).ravel()
    skipped = tension * _trilat_same_body_arm(q[:, 1])
    shoulder = residual[:, dae.states.slice("r_shoulder_elev", "speed")].ravel()
    elbow = residual[:, dae.states.slice("r_elbow_flex", "speed")].ravel()
    # interior samples (spline end effects), elbow below the wrap onset
    use = (np.arange(n) > 3) & (np.arange(n) < n - 2) & (q[:, 1] < 1.2)
    assert use.sum() >= 6
    scale = np.max(np.abs(skipped[use]))
    assert scale > 3e-3                       # the effect is resolved ...
    # ... to what the accelerations from splined speeds allow (measured 2.3 % and 2.6 %
    # of the effect at the elbow, 0.6 % and 0.8 % at the shoulder)
    assert np.max(np.abs(elbow[use] - skipped[use])) <= 0.04 * scale
    assert np.max(np.abs(shoulder[use])) <= 0.015 * scale


def test_forward_simulation_stays_near_opensims():
    """Direct comparison: the elbow drifts from OpenSim's by the TRIlat convention
    (0.010 rad after 0.1 s, measured) and then by the wrap differences."""
    sim = REFERENCE["simulations"]["excited"]
    model = build_model("arm")
    for muscle, excitation in sim["excitations"].items():
        model.axial_spring(muscle).set_excitation(excitation)
    result = simulate(model, 0.3, h=0.005, integrator="radau_iia")
    t = np.array(sim["t"])
    keep = t <= 0.3
    for c, tolerance in (("r_shoulder_elev", 0.02), ("r_elbow_flex", 0.03)):
        ours = np.interp(t[keep], result.t, result[f"{c}.value"])
        assert np.max(np.abs(ours - np.array(sim["q"][c])[keep])) <= tolerance
    # at t = 0 the muscle forces are identical (same curves, same lengths)
    for muscle in MUSCLES:
        assert result[f"{muscle}.force"][0] == pytest.approx(sim["muscle_force"][muscle][0],
                                                             rel=1e-12)
