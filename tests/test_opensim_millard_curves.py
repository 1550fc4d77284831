"""OpenSim's Millard2012 Bezier curves against the values OpenSim 4.6 prints
(spec/opensim-millard.md section 5), against dense OpenSim samples of default
and customised curves (tests/data/opensim_millard2012_bezier_curves.json,
written by tools/opensim_reference.py), and against an independent
bisection root of x(u) = x."""

import json
import math
import os

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from symmuscle.curves import opensim_millard2012 as om

DATA = os.path.join(os.path.dirname(__file__), "data", "opensim_millard2012_bezier_curves.json")

# (curve, [(x, y, dy/dx)]) as printed by OpenSim 4.6 (12 significant digits).
TABLES = {
    "afl_default": (om.active_force_length_curve(), [
        (0.3, 0.1, 0), (0.45, 0.100004180408, 0.0022055537462),
        (0.5, 0.117653354928, 1.72721780506), (0.6, 0.451101878326, 3.54116927179),
        (0.73, 0.806305246347, 1.05186788827), (0.9, 0.956759832543, 0.850816261977),
        (1, 1, 0), (1.2, 0.823680970871, -1.38745876161),
        (1.6, 0.263661676264, -1.38601988634), (2, 0.1, 0)]),
    "afl_rajagopal": (om.active_force_length_curve(0.25, 0.77, 1.9, 0.75, 0.0), [
        (0.2, 0, 0), (0.3, 0.0138141407358, 1.08425188545),
        (0.4, 0.204130974794, 2.06635668455), (0.6, 0.619028109238, 2.05310386558),
        (0.77, 0.864251229238, 0.782610586581), (0.9, 0.962436924069, 0.744139441851),
        (1, 1, 0), (1.3, 0.718600513879, -1.24682804663),
        (1.7, 0.218883310162, -1.24754099479), (2, 0, 0)]),
    "fpe_default": (om.fiber_force_length_curve(), [
        (0.9, 0, 0), (1, 0, 0), (1.02, 0.000877438740108, 0.120910126636),
        (1.05, 0.00650549281026, 0.201119746095), (1.1, 0.0170448350974, 0.227348359266),
        (1.2, 0.0496920302056, 0.486058703875), (1.4, 0.262889776607, 1.65811676771),
        (1.6, 0.717069527083, 2.76208994408), (1.7, 1, 2.85714285714),
        (1.8, 1.28571428571, 2.85714285714)]),
    "fpe_soleus_2023": (om.fiber_force_length_curve(
        0.040164445253196415, 0.76595209754141225, 0.2, 2.7556269298527343, 0.75), [
        (0.95, 0, 0), (1.05, 8.18816960714e-05, 0.0296799735553),
        (1.07, 0.00235662303396, 0.190068212074), (1.1, 0.00835752229481, 0.2025377647),
        (1.2, 0.0324510877079, 0.315632278714), (1.3, 0.0821125416668, 0.733599527626),
        (1.5, 0.341357577194, 1.85387252164), (1.7, 0.818882066879, 2.72483889285),
        (1.8, 1.09382331692, 2.75562692985), (1.9, 1.36938600991, 2.75562692985)]),
    "tfl_default": (om.tendon_force_length_curve(), [
        (0.99, 0, 0), (1.001, 0.00126521621322, 3.61259712264),
        (1.005, 0.0376044936314, 11.2516136549), (1.01, 0.099678270122, 13.8360369282),
        (1.015, 0.174765521932, 15.5172251163), (1.02, 0.260935982615, 19.5840083184),
        (1.025, 0.365761517796, 21.924208079), (1.03, 0.479398712348, 23.7416024974),
        (1.035, 0.607471506785, 27.561016834), (1.05, 1.02806122449, 28.0612244898)]),
    "fv_default": (om.force_velocity_curve(), [
        (-1.2, 0, 0), (-0.95, 0.0028515625, 0.125), (-0.9, 0.0125, 0.25),
        (-0.6, 0.104088418103, 0.445809057158), (-0.3, 0.330239702256, 1.07973830119),
        (0, 1, 5), (0.3, 1.29470739062, 0.214246370844),
        (0.6, 1.34702647403, 0.155605077495), (0.9, 1.3925, 0.15), (1.2, 1.4, 0)]),
    "fv_inverse_default": (om.force_velocity_inverse_curve(), [
        (-0.1, -2, 10), (0, -1, 10), (0.05, -0.773428185794, 3.6736285308),
        (0.3, -0.332491448725, 0.999705665715), (0.7, -0.071694906394, 0.337470923277),
        (1, 0, 0.2), (1.2, 0.0735134318555, 1.0065368726),
        (1.35, 0.651597024421, 6.52304544101), (1.4, 1, 10), (1.5, 2, 10)]),
    "fv_inverse_muscle": (om.force_velocity_inverse_curve(
        0.125, 0.25, 5, 0.075, 0.15, 1.4, 0.6, 0.9), [
        (-0.1, -1.8, 8), (0, -1, 8), (0.05, -0.778028253926, 3.69966027926),
        (0.3, -0.333404908647, 1.00327296602), (0.7, -0.0717665403004, 0.338315815439),
        (1, 0, 0.2), (1.2, 0.0727384571168, 0.98577847228),
        (1.35, 0.643461276194, 6.50985422249), (1.4, 1, 13.3333333333),
        (1.5, 2.33333333333, 13.3333333333)]),
}


def ad_slope(curve, x):
    """dy/dx by CasADi AD of the curve expression."""
    s = ca.SX.sym("x")
    return float(ca.Function("d", [s], [ca.jacobian(curve(s), s)])(x))


def printed(value, digits=12):
    """Tolerance of a value printed with ``digits`` significant digits."""
    return 6 * 10.0 ** (-digits) * max(abs(value), 1e-3)


@pytest.mark.parametrize("name", TABLES)
def test_values_and_slopes_printed_by_opensim(name):
    curve, rows = TABLES[name]
    for x, y, dydx in rows:
        assert curve(x) == pytest.approx(y, abs=printed(y)), (name, x)
        assert curve.slope(x) == pytest.approx(dydx, abs=printed(dydx)), (name, x)
        assert ad_slope(curve, x) == pytest.approx(dydx, abs=printed(dydx)), (name, x)


KNOTS = [
    (om.active_force_length_curve(), [(0.4441, 0.1), (0.58705, 0.405224), (0.84, 0.905224),
                                      (1, 1), (1.43115, 0.5), (1.8123, 0.1)]),
    (om.active_force_length_curve(0.25, 0.77, 1.9, 0.75, 0.0),
     [(0.25, 0), (0.51, 0.4325), (0.86, 0.9325), (1, 1), (1.475, 0.5), (1.9, 0)]),
    (om.fiber_force_length_curve(), [(1, 0), (1.035, 0.0035), (1.7, 1)]),
    (om.tendon_force_length_curve(), [(1, 0), (1.014477273, 0.1666666667),
                                      (1.037121212, 0.6666666667)]),
]


@pytest.mark.parametrize("curve, knots", KNOTS)
def test_knots_of_the_documented_curves(curve, knots):
    assert np.allclose(curve.knots, knots, rtol=0, atol=1e-9)


def test_tendon_reaches_one_at_one_plus_strain():
    assert om.tendon_force_length_curve()(1.049) == pytest.approx(1.0, abs=1e-13)
    curve = om.tendon_force_length_curve(0.033, 60.0, 0.5, 0.3)
    assert curve(1.033) == pytest.approx(1.0, abs=1e-13)


# --- dense OpenSim samples -------------------------------------------------------

def _curve_factories():
    return {"ActiveForceLengthCurve": om.active_force_length_curve,
            "FiberForceLengthCurve": om.fiber_force_length_curve,
            "TendonForceLengthCurve": om.tendon_force_length_curve,
            "ForceVelocityCurve": om.force_velocity_curve,
            "ForceVelocityInverseCurve": om.force_velocity_inverse_curve}


def _dense_sets():
    with open(DATA) as f:
        return json.load(f)["curves"]


@pytest.mark.parametrize("index", range(len(_dense_sets())))
def test_dense_samples_of_opensim(index):
    record = _dense_sets()[index]
    curve = _curve_factories()[record["class"]](**record["parameters"])
    x = np.array(record["x"])
    y, dydx = np.array(record["y"]), np.array(record["dydx"])
    assert np.max(np.abs(curve(x) - y)) <= 5e-12          # README: 5.2e-13
    assert np.max(np.abs(curve.slope(x) - dydx)) <= 8e-10 * np.maximum(1, np.abs(dydx)).max()
    s = ca.SX.sym("x")
    slope = ca.Function("d", [s], [ca.jacobian(curve(s), s)])
    ad = np.array(slope.map(x.size)(x.reshape(1, -1))).ravel()
    assert np.max(np.abs(ad - dydx)) <= 8e-10 * np.maximum(1, np.abs(dydx)).max()  # README: 7.6e-11
    x_start, x_end = curve.domain
    assert x.min() < x_start and x.max() > x_end   # samples go beyond the domain


def test_dense_samples_cover_every_curve_class_and_customised_sets():
    classes = [r["class"] for r in _dense_sets()]
    assert set(classes) == set(_curve_factories())
    assert classes.count("FiberForceLengthCurve") >= 5


# --- independent root of x(u) = x ---------------------------------------------------

def build_or_reject(factory, *args):
    """The curve, or reject the example when the parameters are refused (no
    valid corner, or a corner whose x would not increase), as the factories
    document; any other error fails the test."""
    try:
        return factory(*args)
    except ValueError as error:
        assume("no corner" not in str(error) and "is not a graph" not in str(error))
        raise


def close_to_bisection(curve, x):
    """y(x) agrees with the bisection root to roundoff times the slope."""
    tolerance = 4e-15 * max(1.0, abs(curve.slope(x)))
    return abs(curve(x) - bisection_value(curve, x)) <= tolerance


def bisection_value(curve, x):
    """y(x) with u found by 200 bisection steps on the Bernstein form."""
    x_start, x_end = curve.domain
    if x < x_start:
        return curve.segments[0].ys[0] + curve.start_slope * (x - x_start)
    if x > x_end:
        return curve.segments[-1].ys[-1] + curve.end_slope * (x - x_end)
    segment = [s for s in curve.segments if s.xs[0] <= x][-1]

    def bernstein(points, u):
        return sum(math.comb(5, i) * u ** i * (1 - u) ** (5 - i) * p
                   for i, p in enumerate(points))
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bernstein(segment.xs, mid) < x else (lo, mid)
    return bernstein(segment.ys, 0.5 * (lo + hi))


@settings(max_examples=40, deadline=None)
@given(e0=st.floats(-0.2, 0.2), span=st.floats(0.3, 0.9), k_factor=st.floats(1.05, 3.0),
       k_low_factor=st.floats(0.05, 0.95), cv=st.floats(0.0, 1.0), t=st.floats(-0.1, 1.1))
def test_custom_passive_curves_match_bisection(e0, span, k_factor, k_low_factor, cv, t):
    e1 = e0 + span
    curve = build_or_reject(om.fiber_force_length_curve, e0, e1, k_low_factor / span,
                            k_factor / span, cv)
    assert close_to_bisection(curve, 1 + e0 + t * span)


@settings(max_examples=40, deadline=None)
@given(x0=st.floats(0.0, 0.5), x1_frac=st.floats(0.1, 0.9), x3=st.floats(1.2, 2.5),
       s_frac=st.floats(0.0, 0.95), ylo=st.floats(0.0, 0.3), t=st.floats(-0.1, 1.1))
def test_custom_active_curves_match_bisection(x0, x1_frac, x3, s_frac, ylo, t):
    x1 = x0 + x1_frac * (0.95 - x0)
    curve = build_or_reject(om.active_force_length_curve, x0, x1, x3,
                            s_frac * (1 - ylo) / (1 - x1), ylo)
    assert close_to_bisection(curve, x0 + t * (x3 - x0))


@settings(max_examples=40, deadline=None)
@given(e0=st.floats(0.01, 0.1), k_factor=st.floats(1.1, 3.0), f_toe=st.floats(0.2, 0.9),
       cv=st.floats(0.0, 1.0), kc=st.floats(0.0, 0.2), kiso=st.floats(1.5, 10),
       fe=st.floats(1.1, 2.0), cc=st.floats(0, 1), t=st.floats(-0.1, 1.1))
def test_custom_tendon_and_force_velocity_match_bisection(e0, k_factor, f_toe, cv, kc, kiso,
                                                          fe, cc, t):
    tendon = build_or_reject(om.tendon_force_length_curve, e0, k_factor / e0, f_toe, cv)
    assert close_to_bisection(tendon, 1 + t * (tendon.domain[1] - 1))
    ke = 0.3 * (fe - 1)
    fv = build_or_reject(om.force_velocity_curve, kc, kc + 0.3, kiso, ke,
                         ke + 0.2 * (fe - 1), fe, cc, 1 - cc)
    assert close_to_bisection(fv, -1.1 + t * 2.2)


# --- continuity, kinds, code generation, errors -----------------------------------------

@pytest.mark.parametrize("name", TABLES)
def test_value_slope_and_curvature_continuous_at_knots(name):
    curve, _ = TABLES[name]
    s = ca.SX.sym("x")
    y = curve(s)
    d2 = ca.Function("d2", [s], [ca.hessian(y, s)[0]])
    for x, _ in curve.knots:
        for h in (1e-7, 1e-5):
            assert curve(x - h) == pytest.approx(curve(x + h), abs=3 * h * 30)
            assert curve.slope(x - h) == pytest.approx(curve.slope(x + h), abs=h * 1e4)
        assert abs(float(d2(x))) < 1e-6


def test_kinds_of_arguments():
    curve = om.tendon_force_length_curve()
    assert isinstance(curve(1.02), float)
    assert curve(np.array([1.0, 1.02])).shape == (2,)
    assert isinstance(curve(ca.SX.sym("x")), ca.SX)
    assert isinstance(curve(ca.MX.sym("x")), ca.MX)
    assert isinstance(curve(ca.DM(1.02)), ca.DM)


def test_code_generation_has_no_free_symbols():
    function = om.active_force_length_curve().function()
    assert not function.has_free()
    source = ca.CodeGenerator("afl.c")
    source.add(function)
    assert "opensim_active_force_length" in source.dump()


@pytest.mark.parametrize("factory, kwargs, name", [
    (om.active_force_length_curve, dict(transition_norm_fiber_length=0.3),
     "transition_norm_fiber_length"),
    (om.active_force_length_curve, dict(shallow_ascending_slope=5.0),
     "shallow_ascending_slope"),
    (om.active_force_length_curve, dict(max_norm_active_fiber_length=1.0),
     "max_norm_active_fiber_length"),
    (om.fiber_force_length_curve, dict(strain_at_one_norm_force=-0.1),
     "strain_at_one_norm_force"),
    (om.fiber_force_length_curve, dict(stiffness_at_low_force=0.2), "all together"),
    (om.fiber_force_length_curve, dict(stiffness_at_low_force=5.0,
                                       stiffness_at_one_norm_force=3.0, curviness=0.5),
     "stiffness_at_low_force"),
    (om.tendon_force_length_curve, dict(strain_at_one_norm_force=0.0),
     "strain_at_one_norm_force"),
    (om.tendon_force_length_curve, dict(stiffness_at_one_norm_force=10.0,
                                        norm_force_at_toe_end=0.5, curviness=0.5),
     "stiffness_at_one_norm_force"),
    (om.force_velocity_curve, dict(max_eccentric_velocity_force_multiplier=1.0),
     "max_eccentric_velocity_force_multiplier"),
    (om.force_velocity_curve, dict(isometric_slope=0.5), "isometric_slope"),
    (om.force_velocity_curve, dict(concentric_curviness=1.5), "concentric_curviness"),
    (om.force_velocity_inverse_curve, dict(concentric_slope_at_vmax=0.0),
     "concentric_slope_at_vmax"),
])
def test_invalid_parameters_name_the_parameter(factory, kwargs, name):
    with pytest.raises(ValueError, match=name):
        factory(**kwargs)
