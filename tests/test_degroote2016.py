"""DeGrooteFregly2016 curves and material against the OpenSim constants and
checks of facts.md section 6."""

import math

import casadi as ca
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.curves import degroote2016 as dgf


def test_opensim_checks():
    assert dgf.active_force_length(1.0) == pytest.approx(1.0, abs=1e-12)
    assert dgf.force_velocity(0.0) == pytest.approx(1.0, abs=1e-12)
    assert dgf.force_velocity(1.0) == pytest.approx(1.794343, abs=5e-7)
    assert dgf.passive_force_length(1.0) == pytest.approx(0.018229, abs=5e-7)
    assert dgf.passive_force_length(0.2) == pytest.approx(0.0, abs=1e-15)
    assert dgf.tendon_force_length(1.049) == pytest.approx(1.0, abs=1e-12)
    assert dgf.tendon_force_length(1.1, 0.1) == pytest.approx(1.0, abs=1e-12)


def test_active_curve_is_the_sum_of_three_gaussians():
    x = 0.7
    expected = sum(b1 * math.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2)
                   for b1, b2, b3, b4 in dgf.ACTIVE_FORCE_LENGTH_TERMS)
    assert dgf.active_force_length(x) == pytest.approx(expected, rel=1e-14)


@settings(max_examples=50, deadline=None)
@given(v=st.floats(-1, 1), lt=st.floats(1.0, 1.08))
def test_inverse_curves(v, lt):
    assert dgf.force_velocity_inverse(dgf.force_velocity(v)) == pytest.approx(v, abs=1e-10)
    ft = dgf.tendon_force_length(lt)
    assert dgf.tendon_force_length_inverse(ft) == pytest.approx(lt, abs=1e-12)


def test_force_velocity_is_asinh():
    d1, d2, d3, d4 = dgf.FORCE_VELOCITY_D
    for v in (-1, -0.3, 0.4, 1):
        assert dgf.force_velocity(v) == pytest.approx(d1 * math.asinh(d2 * v + d3) + d4,
                                                      rel=1e-13)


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
