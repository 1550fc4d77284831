"""Curve primitives against facts.md: knot tables, sample values, extrapolation,
AD slopes, and the Thelen2003 closed forms."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symmuscle.curves import CubicHermiteSpline1d, blemker, millard2012, thelen2003

import reference as ref

MILLARD_SAMPLES = [
    (millard2012.active_force_length, 0.5, 0.0689601379514061),
    (millard2012.active_force_length, 1.2, 0.847987136564970),
    (millard2012.passive_force_length, 1.4, 0.263122670598616),
    (millard2012.force_velocity, -0.5, 0.147652270106045),
    (millard2012.force_velocity, 0.5, 1.32347537970470),
    (millard2012.tendon_force_length, 1.02, 0.261688368769098),
]

# The knot tables of facts.md, written out in tests/reference.py.
MILLARD_CURVES = [
    (millard2012.active_force_length_curve, ref.MILLARD_ACTIVE_FORCE_LENGTH_KNOTS),
    (millard2012.passive_force_length_curve, ref.MILLARD_PASSIVE_FORCE_LENGTH_KNOTS),
    (millard2012.force_velocity_curve, ref.MILLARD_FORCE_VELOCITY_KNOTS),
    (millard2012.tendon_force_length_curve, ref.MILLARD_TENDON_FORCE_LENGTH_KNOTS),
]
MILLARD_LAWS = [
    (millard2012.active_force_length, ref.millard_active, (0.3, 2.0)),
    (millard2012.passive_force_length, ref.millard_passive, (0.9, 1.9)),
    (millard2012.force_velocity, ref.millard_force_velocity, (-1.2, 1.2)),
    (millard2012.tendon_force_length, ref.millard_tendon, (0.95, 1.07)),
]


@pytest.mark.parametrize("spline, knots", MILLARD_CURVES)
def test_knot_tables_are_those_of_facts_md(spline, knots):
    assert tuple(spline.knots) == knots          # exactly, every digit


@pytest.mark.parametrize("curve, oracle, interval", MILLARD_LAWS)
def test_millard_laws_match_the_oracle_on_a_fine_grid(curve, oracle, interval):
    x = np.linspace(*interval, 2001)
    np.testing.assert_allclose(curve(x), [oracle(v) for v in x], rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("curve, x, expected", MILLARD_SAMPLES)
def test_millard_sample_values(curve, x, expected):
    assert curve(x) == pytest.approx(expected, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("spline, knots", MILLARD_CURVES)
def test_spline_passes_through_knots_with_their_slopes(spline, knots):
    for x, y, dy in knots:
        assert spline(x) == pytest.approx(y, abs=1e-14)
        assert spline.slope(x) == pytest.approx(dy, rel=1e-12, abs=1e-12)
        # approaching the knot from the left gives the same value (C1 continuity)
        assert spline(x - 1e-9) == pytest.approx(y, abs=1e-7)


@pytest.mark.parametrize("spline, knots", MILLARD_CURVES)
def test_linear_extrapolation_outside_knots(spline, knots):
    (x0, y0, d0), (xn, yn, dn) = knots[0], knots[-1]
    for dx in (0.01, 0.5, 3.0):
        assert spline(x0 - dx) == pytest.approx(y0 - d0 * dx, abs=1e-14)
        assert spline(xn + dx) == pytest.approx(yn + dn * dx, abs=1e-12)


def test_millard_curve_outside_values():
    assert millard2012.active_force_length(0.3) == 0.0
    assert millard2012.active_force_length(2.0) == 0.0
    assert millard2012.passive_force_length(0.8) == 0.0
    assert millard2012.passive_force_length(2.0) == pytest.approx(1 + 2.857142857142857 * 0.3)
    assert millard2012.force_velocity(-1.5) == 0.0
    assert millard2012.force_velocity(2.0) == pytest.approx(1.4 + 0.01)
    assert millard2012.tendon_force_length(0.95) == 0.0
    assert millard2012.tendon_force_length(1.06) == pytest.approx(1 + 28.06122448979592 * 0.011)


@pytest.mark.parametrize("spline, knots", MILLARD_CURVES)
@settings(max_examples=60, deadline=None)
@given(u=st.floats(-0.5, 1.5))
def test_spline_matches_plain_python_oracle(spline, knots, u):
    x = knots[0][0] + u * (knots[-1][0] - knots[0][0])
    assert spline(x) == pytest.approx(ref.hermite(knots, x), rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("spline, knots", MILLARD_CURVES)
@settings(max_examples=40, deadline=None)
@given(u=st.floats(-0.4, 1.4))
def test_spline_ad_slope_equals_formula_slope(spline, knots, u):
    x = knots[0][0] + u * (knots[-1][0] - knots[0][0])
    xs = ca.SX.sym("x")
    ad = ca.Function("d", [xs], [ca.jacobian(spline(xs), xs)])
    assert float(ad(x)) == pytest.approx(spline.slope(x), rel=1e-11, abs=1e-12)


def test_spline_rejects_bad_knots():
    with pytest.raises(ValueError, match="strictly increasing"):
        CubicHermiteSpline1d([(1, 0, 0), (0.5, 1, 0)])
    with pytest.raises(ValueError, match="at least one knot"):
        CubicHermiteSpline1d([])


def test_curves_accept_every_input_kind():
    xs = np.array([[0.5, 1.0], [1.2, 1.5]])
    values = millard2012.active_force_length(xs)
    assert isinstance(values, np.ndarray) and values.shape == (2, 2)
    assert values[1, 0] == pytest.approx(0.847987136564970, rel=1e-12)
    assert isinstance(millard2012.active_force_length(0.5), float)
    dm = millard2012.active_force_length(ca.DM([0.5, 1.2]))
    assert isinstance(dm, ca.DM) and float(dm[1]) == pytest.approx(0.847987136564970)
    for kind in (ca.SX, ca.MX):
        x = kind.sym("x")
        expr = millard2012.active_force_length(x)
        assert isinstance(expr, kind)
        f = ca.Function("f", [x], [expr])
        assert float(f(1.2)) == millard2012.active_force_length(1.2)  # exactly


# --- Thelen2003 ---------------------------------------------------------------

def test_thelen_tendon_constants():
    assert thelen2003.tendon_toe_strain(0.04) == pytest.approx(0.02434462151503519, rel=1e-15)
    assert thelen2003.tendon_linear_stiffness(0.04) == pytest.approx(42.796793488158585,
                                                                      rel=1e-14)


@settings(max_examples=80, deadline=None)
@given(x=st.floats(0.2, 2.2), e0=st.floats(0.02, 0.1))
def test_thelen_length_curves_match_oracle(x, e0):
    assert thelen2003.active_force_length(x) == pytest.approx(ref.thelen_active(x), rel=1e-13)
    assert thelen2003.passive_force_length(x) == pytest.approx(ref.thelen_passive(x), rel=1e-13,
                                                               abs=1e-300)
    ltn = 1 + (x - 1) * 0.1
    assert thelen2003.tendon_force_length(ltn, e0) == pytest.approx(
        ref.thelen_tendon(ltn, e0), rel=1e-12, abs=1e-300)


def test_thelen_tendon_branches():
    e_toe = thelen2003.tendon_toe_strain(0.04)
    assert thelen2003.tendon_force_length(1.0) == 0.0
    assert thelen2003.tendon_force_length(0.9) == 0.0
    assert thelen2003.tendon_force_length(1 + e_toe) == pytest.approx(0.33, rel=1e-14)
    # at the nominal strain e0T the tendon carries the maximum isometric force
    assert thelen2003.tendon_force_length(1.04) == pytest.approx(1.0, rel=1e-14)


@settings(max_examples=100, deadline=None)
@given(vn=st.floats(-1.2, 3.0), a=st.floats(0, 1))
def test_thelen_force_velocity_matches_oracle(vn, a):
    assert thelen2003.force_velocity(vn, a) == pytest.approx(
        ref.thelen_force_velocity(vn, a), rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("a", [0.0, 0.3, 1.0])
def test_thelen_force_velocity_is_continuous_at_its_break_points(a):
    alpha = 0.25 + 0.75 * a
    beta = alpha * 0.4 / 5.0
    v_high = beta * (1.386 - 1) / (1.4 - 1.386)
    fv = lambda v: thelen2003.force_velocity(v, a)
    for v in (-alpha, 0.0, v_high):
        assert fv(v - 1e-10) == pytest.approx(fv(v + 1e-10), abs=1e-8)
    assert fv(0.0) == 1.0
    assert fv(v_high) == pytest.approx(1.4 * 0.99, rel=1e-13)
    assert fv(-alpha - 0.1) == 0.0


# --- Blemker ------------------------------------------------------------------

@pytest.mark.parametrize("lam, expected", [
    (0.3, 0.0), (0.4, 0.0), (0.5, 0.09), (0.6, 0.36), (1.0, 1.0), (1.2, 0.84),
    (1.4, 0.36), (1.5, 0.09), (1.6, 0.0), (1.7, 0.0),
])
def test_blemker_active_curve(lam, expected):
    assert blemker.active_force_length(lam) == pytest.approx(expected, abs=1e-12)


def test_blemker_passive_curve_is_c1_at_max_length():
    p = lambda x: blemker.passive_force_length(x, 1.0, 1.4, 0.05, 6.6)
    assert p(1.0) == 0.0
    assert p(1.2) == pytest.approx(0.05 * (math.exp(6.6 * 0.2) - 1), rel=1e-14)
    h = 1e-7
    assert p(1.4 + h) - p(1.4) == pytest.approx(p(1.4) - p(1.4 - h), rel=1e-5)
    slope = 0.05 * 6.6 * math.exp(6.6 * 0.4)
    assert p(2.0) - p(1.5) == pytest.approx(0.5 * slope, rel=1e-12)
