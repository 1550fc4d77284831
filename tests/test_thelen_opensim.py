"""Thelen2003AxialMuscle(curves="opensim") against OpenSim 4.6's
Thelen2003Muscle: the force-velocity multiplier at the fibre velocity OpenSim
solves for (tests/data/opensim_thelen2003_force_velocity.json, written by
tools/opensim_reference.py), the static equilibria of opensim_equilibrium.json,
and the OpenSim defaults and limits of the option."""

import json
import math
import os

import numpy as np
import pytest

import symmuscle as sm
from symmuscle.curves import thelen2003
from symmuscle.verification import load_reference

DATA = os.path.join(os.path.dirname(__file__), "data")


def cases(name):
    with open(os.path.join(DATA, name)) as f:
        return json.load(f)["cases"]


@pytest.mark.parametrize("case", cases("opensim_thelen2003_force_velocity.json"),
                         ids=lambda c: f"Af={c['parameters']['Af']}")
def test_force_velocity_equals_opensims(case):
    p = case["parameters"]
    m = sm.Thelen2003AxialMuscle(curves="opensim")
    m.set_properties(af=p["Af"], flen=p["Flen"],
                     fv_linear_extrap_threshold=p["fv_linear_extrap_threshold"])
    branches = {"lengthening": 0, "extrapolated": 0, "below -alpha": 0}
    for r in case["records"]:
        vn, a = r["normalized_fiber_velocity"], r["activation"]
        fv = r["force_velocity_multiplier"]
        assert m.force_velocity(vn, a) == pytest.approx(fv, rel=1e-9, abs=1e-12), r
        branches["lengthening"] += vn > 1e-3
        branches["extrapolated"] += fv > p["Flen"] * p["fv_linear_extrap_threshold"]
        branches["below -alpha"] += fv < 0
    assert min(branches.values()) >= 3, branches   # where OpenSim's curve differs


def test_artisynth_force_velocity_differs_when_lengthening():
    case = cases("opensim_thelen2003_force_velocity.json")[0]
    p = case["parameters"]
    artisynth = sm.Thelen2003AxialMuscle()
    artisynth.set_properties(af=p["Af"], flen=p["Flen"],
                             fv_linear_extrap_threshold=p["fv_linear_extrap_threshold"])
    worst = max(abs(artisynth.force_velocity(r["normalized_fiber_velocity"], r["activation"])
                    - r["force_velocity_multiplier"]) for r in case["records"])
    assert worst > 0.01


def test_lengthening_factor_is_opensims_beta():
    # beta = alpha (flen - 1)/(2 + 2/af): fV = (beta + v flen)/(beta + v) below the threshold.
    a, af, flen, v = 0.6, 0.25, 1.4, 0.02
    alpha = 0.25 + 0.75 * a
    beta = alpha * (flen - 1) / (2 + 2 / af)
    expected = (beta + v * flen) / (beta + v)
    assert thelen2003.opensim_force_velocity(v, a, af, flen, 0.95) == pytest.approx(
        expected, rel=1e-14)
    m = sm.Thelen2003AxialMuscle(curves="opensim")
    assert m.force_velocity(v, a) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("case", [c for c in load_reference("opensim_equilibrium.json")["cases"]
                                  if c["muscle"] == "Thelen2003Muscle"],
                         ids=lambda c: str(c["parameters"]["max_isometric_force"]))
def test_static_equilibria_equal_opensims(case):
    p, settings = case["parameters"], case["opensim_settings"]
    m = sm.Thelen2003AxialMuscle(p["max_isometric_force"], p["optimal_fiber_length"],
                                 p["tendon_slack_length"], p["pennation_angle_at_optimal"],
                                 curves="opensim")
    m.set_properties(minimum_activation=settings["minimum_activation"],
                     fv_linear_extrap_threshold=settings["fv_linear_extrap_threshold"])
    assert m.minimum_fibre_length() == pytest.approx(settings["minimum_fiber_length"],
                                                     rel=1e-14, abs=1e-15)
    fo = p["max_isometric_force"]
    for r in case["records"]:
        if not r["converged"]:
            continue
        lm = m.compute_lm_with_constant_vm(r["l"], 0.0, r["activation"])
        assert abs(m.tendon_force(r["l"], lm) - r["tendon_force"]) <= 1e-9 * fo, r


def test_opensim_option_sets_opensims_defaults():
    m = sm.Thelen2003AxialMuscle(curves="opensim")
    assert m.opensim_curves
    assert (m.minimum_activation, m.fv_linear_extrap_threshold) == (0.01, 0.95)
    assert m.maximum_pennation_angle == pytest.approx(math.acos(0.1), rel=1e-15)
    assert m.active_force_length(1.2) == sm.Thelen2003AxialMuscle().active_force_length(1.2)
    # activation floor: a = 0 acts as 0.01 at lf = lo
    assert m.normalized_fibre_force(0.1, 0.0, 0.0) == pytest.approx(0.01, rel=1e-12)
    default = sm.Thelen2003AxialMuscle()
    assert not default.opensim_curves and default.minimum_activation == 0
    assert default.normalized_fibre_force(0.1, 0.0, 0.0) == 0.0
    with pytest.raises(ValueError, match="curves must be 'artisynth' or 'opensim'"):
        sm.Thelen2003AxialMuscle(curves="thelen")


def test_minimum_fibre_length_from_the_pennation_limit():
    m = sm.Thelen2003AxialMuscle(100, 0.1, 0.2, 0.5, curves="opensim")
    lmin = 0.1 * math.sin(0.5) / 0.99498743710662   # sin(acos(0.1))
    assert m.minimum_fibre_length() == pytest.approx(lmin, rel=1e-12)
    # a short path that would need a fibre shorter than lmin: the tendon goes slack
    l = 0.2 + 0.5 * math.sqrt(lmin ** 2 - (0.1 * math.sin(0.5)) ** 2)
    lm = m.compute_lm_with_constant_vm(l, 0.0, 1.0)
    assert lm == pytest.approx(math.sqrt(lmin ** 2 - (0.1 * math.sin(0.5)) ** 2), rel=1e-12)
    assert m.tendon_force(l, lm) == 0.0
    solve = m.static_solve_function()
    assert float(solve(l, 0.0, 1.0)[0]) == pytest.approx(lm, rel=1e-9)
    lengths = np.linspace(0.25, 0.4, 7)
    for l in lengths:
        numeric = m.tendon_force(l, m.compute_lm_with_constant_vm(l, 0.0, 0.7))
        assert float(solve(l, 0.0, 0.7)[1]) == pytest.approx(numeric, rel=1e-8, abs=1e-9)


@pytest.mark.parametrize("case", cases("opensim_activation_rates.json"),
                         ids=lambda c: c["muscle"])
def test_activation_rate_equals_opensims(case):
    from symmuscle.activation import opensim_activation_rate
    s = case["settings"]
    for r in case["records"]:
        rate = float(opensim_activation_rate(r["control"], r["activation"],
                                             s["activation_time_constant"],
                                             s["deactivation_time_constant"],
                                             s["minimum_activation"]))
        assert rate == pytest.approx(r["rate"], rel=1e-13, abs=1e-13), r


def test_imported_muscles_carry_opensims_activation_dynamics(tmp_path):
    from symmuscle.activation import opensim_activation_rate
    from symmuscle.opensim_io import muscle_from_osim, read_osim_muscles
    xml = ('<OpenSimDocument Version="40000"><Model name="m"><ForceSet><objects>'
           '<Thelen2003Muscle name="t"><activation_time_constant>0.02'
           '</activation_time_constant><minimum_activation>0.03</minimum_activation>'
           '</Thelen2003Muscle>'
           '<Thelen2003Muscle name="off"><ignore_activation_dynamics>true'
           '</ignore_activation_dynamics></Thelen2003Muscle>'
           '</objects></ForceSet></Model></OpenSimDocument>')
    path = tmp_path / "t.osim"
    path.write_text(xml)
    on, off = read_osim_muscles(path)
    assert on.material.opensim_curves and on.material.minimum_activation == 0.03
    muscle = muscle_from_osim(on)
    assert muscle.activation_dynamics and muscle.opensim_activation
    assert (muscle.activation_time_constant, muscle.deactivation_time_constant,
            muscle.minimum_activation) == (0.02, 0.05, 0.03)
    rows = muscle.activation_rows(0.4, {"activation": 0.1}, {"activation": 0.0})
    expected = opensim_activation_rate(0.4, 0.1, 0.02, 0.05, 0.03)
    assert float(-rows[0]) == pytest.approx(float(expected), rel=1e-14)
    assert not muscle_from_osim(off).activation_dynamics
