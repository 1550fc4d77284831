"""DeGrooteFregly2016 curves and material against the OpenSim constants and
checks of facts.md section 6, the oracle of tests/reference.py, and the curves
OpenSim 4.6 itself evaluates (symmuscle/data/opensim_degroote2016_curves.json,
written by tools/opensim_reference.py)."""

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.activation import activation_rate
from symmuscle.curves import degroote2016 as dgf

import reference as ref

OPENSIM = json.loads((Path(__file__).resolve().parent.parent / "symmuscle" / "data"
                      / "opensim_degroote2016_curves.json").read_text())
CURVES = {"active_force_length": (dgf.active_force_length, ref.degroote_active),
          "passive_fiber_force_length": (dgf.passive_force_length, ref.degroote_passive),
          "force_velocity": (dgf.force_velocity, ref.degroote_force_velocity),
          "tendon_force_length": (dgf.tendon_force_length, ref.degroote_tendon)}


def test_opensim_checks():
    assert dgf.active_force_length(1.0) == pytest.approx(1.0, abs=1e-12)
    assert dgf.force_velocity(0.0) == pytest.approx(1.0, abs=1e-12)
    assert dgf.force_velocity(1.0) == pytest.approx(1.794343, abs=5e-7)
    assert dgf.passive_force_length(1.0) == pytest.approx(0.018229, abs=5e-7)
    assert dgf.passive_force_length(0.2) == pytest.approx(0.0, abs=1e-15)
    assert dgf.tendon_force_length(1.049) == pytest.approx(1.0, abs=1e-12)
    assert dgf.tendon_force_length(1.1, 0.1) == pytest.approx(1.0, abs=1e-12)


def test_constants_are_opensims():
    assert dgf.ACTIVE_FORCE_LENGTH_TERMS == ref.DEGROOTE_ACTIVE_TERMS
    assert dgf.FORCE_VELOCITY_D == ref.DEGROOTE_FV_D
    assert dgf.PASSIVE_SHAPE == ref.DEGROOTE_KPE and dgf.MIN_NORM_FIBRE_LENGTH == 0.2
    assert dgf.TENDON_C == ref.DEGROOTE_TENDON_C


@pytest.mark.parametrize("name", sorted(CURVES))
@settings(max_examples=60, deadline=None)
@given(u=st.floats(0.0, 1.0))
def test_curves_match_the_oracle(name, u):
    curve, oracle = CURVES[name]
    low, high = {"active_force_length": (0.3, 1.9), "passive_fiber_force_length": (0.3, 1.9),
                 "force_velocity": (-1.1, 1.1), "tendon_force_length": (0.95, 1.1)}[name]
    x = low + u * (high - low)
    assert curve(x) == pytest.approx(oracle(x), rel=1e-13, abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(e=st.floats(0, 1), a=st.floats(0, 1), tau_a=st.floats(0.005, 0.05),
       tau_d=st.floats(0.02, 0.2), b=st.floats(0.1, 50))
def test_activation_rate_matches_the_oracle(e, a, tau_a, tau_d, b):
    assert float(activation_rate(e, a, tau_a, tau_d, b)) == pytest.approx(
        ref.degroote_activation_rate(e, a, tau_a, tau_d, b), rel=1e-13, abs=1e-13)


@pytest.mark.parametrize("name", sorted(CURVES))
def test_curves_equal_opensims_point_by_point(name):
    """Values (and slopes, by AD) at OpenSim's 101 samples of each curve."""
    curve, _ = CURVES[name]
    samples = OPENSIM["curves"][name]
    assert len(samples) == 101
    x = np.array([s["x"] for s in samples])
    np.testing.assert_allclose(curve(x), [s["y"] for s in samples], rtol=1e-13, atol=1e-14)
    if "dydx" in samples[0]:
        xs = ca.SX.sym("x")
        slope = ca.Function("slope", [xs], [ca.jacobian(curve(xs), xs)])
        np.testing.assert_allclose(np.asarray(slope(x[None, :])).ravel(),
                                   [s["dydx"] for s in samples], rtol=1e-12, atol=1e-13)


def test_opensim_curve_file_used_the_default_parameters():
    p = OPENSIM["parameters"]
    assert p["tendon_strain_at_one_norm_force"] == 0.049
    assert p["passive_fiber_strain_at_one_norm_force"] == 0.6
    assert p["active_force_width_scale"] == 1.0


@settings(max_examples=50, deadline=None)
@given(v=st.floats(-1, 1), lt=st.floats(1.0, 1.08))
def test_inverse_curves(v, lt):
    assert dgf.force_velocity_inverse(dgf.force_velocity(v)) == pytest.approx(v, abs=1e-10)
    ft = dgf.tendon_force_length(lt)
    assert dgf.tendon_force_length_inverse(ft) == pytest.approx(lt, abs=1e-12)


def test_force_velocity_is_asinh():
    for v in (-1, -0.3, 0.4, 1):
        assert dgf.force_velocity(v) == pytest.approx(ref.degroote_force_velocity(v), rel=1e-13)


def hanging_muscle():
    m = sm.DeGrooteFregly2016AxialMuscle(30, 0.10, 0.05, 0.10)
    m.tendon_strain_at_one_norm_force = 0.10
    m.fibre_damping = 0.01
    return m


@settings(max_examples=40, deadline=None)
@given(l=st.floats(0.13, 0.17), ldot=st.floats(-0.5, 0.5), ft=st.floats(0.05, 1.2),
       dft=st.floats(-5, 5), a=st.floats(0.01, 1))
def test_implicit_tendon_force_residual_is_the_equilibrium_residual(l, ldot, ft, dft, a):
    m = hanging_muscle()
    lm = m.muscle_length_from_tendon_force(l, ft)
    vm = m.muscle_velocity_from_tendon_force_rate(l, ldot, ft, dft)
    # the tendon force of the recovered length is ft
    assert float(m.tendon_force(l, ca.DM(lm))) == pytest.approx(30 * ft, rel=1e-10)
    # and the tendon stretch rate is consistent with dft: d/dt fT((l - lm)/T) = dft
    ltn = (l - lm) / m.tendon_slack_length
    x = ca.SX.sym("x")
    slope = float(ca.Function("s", [x], [ca.jacobian(m.tendon_force_length(x), x)])(ltn))
    assert slope * (ldot - vm) / m.tendon_slack_length == pytest.approx(dft, rel=1e-9, abs=1e-9)
    r1 = float(m.implicit_tendon_force_residual(l, ldot, ft, dft, a))
    r2 = float(m.equilibrium_residual(l, ca.DM(lm), vm, a))
    assert r1 == pytest.approx(r2, rel=1e-9, abs=1e-12)


def test_activation_dynamics():
    m = hanging_muscle()
    assert float(m.activation_derivative(0.5, 0.5)) == 0.0
    # rising: close to (e - a)/(tau_a (0.5 + 1.5 a)) for a large smoothing jump
    rise = float(m.activation_derivative(1.0, 0.0))
    f = 0.5 * math.tanh(0.1)
    assert rise == pytest.approx((f + 0.5) / (0.015 * 0.5) + (0.5 - f) * 0.5 / 0.060)
    assert float(m.activation_derivative(0.0, 1.0)) < 0
    with pytest.raises(ValueError, match="activation_time_constant"):
        m.activation_time_constant = 0.0


@pytest.mark.parametrize("e, a", [(1.0, 0.0), (0.0, 1.0), (0.7, 0.2), (0.2, 0.6)])
def test_activation_rate_defaults_are_opensims(e, a):
    # OpenSim's defaults (facts.md section 6): tau_a 0.015 s, tau_d 0.060 s, b 0.1
    assert float(activation_rate(e, a)) == pytest.approx(ref.degroote_activation_rate(e, a),
                                                         rel=1e-13)
