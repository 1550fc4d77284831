"""Every non-equilibrium material (and the rigid-tendon equilibrium muscles)
against the facts.md formulas, on every branch and at the branch boundaries;
AD derivatives against central differences; symbolic against numeric."""

import math
import warnings

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.curves import millard2012, thelen2003

import reference as ref

# --- defaults and constructors -------------------------------------------------

DEFAULTS = [
    (sm.LinearAxialMaterial, dict(stiffness=0, damping=0)),
    (sm.SimpleAxialMuscle, dict(stiffness=0, damping=0, max_force=1, blend_interval=0,
                                unilateral=False)),
    (sm.ConstantAxialMuscle, dict(max_force=1, passive_fraction=0, damping=0, force_scaling=1)),
    (sm.LinearAxialMuscle, dict(max_force=1, opt_length=0, max_length=1, passive_fraction=0,
                                damping=0, force_scaling=1)),
    (sm.PeckAxialMuscle, dict(max_force=1, opt_length=0, max_length=1, tendon_ratio=0,
                              passive_fraction=0, damping=0, force_scaling=1)),
    (sm.BlemkerAxialMuscle, dict(max_length=1.4, opt_length=1, max_force=3e5,
                                 exp_stress_coeff=0.05, uncrimping_factor=6.6, damping=0)),
    (sm.Millard2012AxialTendon, dict(max_iso_force=1000, tendon_slack_length=0.2)),
    (sm.Thelen2003AxialTendon, dict(max_iso_force=1000, tendon_slack_length=0.2,
                                    fmax_tendon_strain=0.04)),
    (sm.Blankevoort1991AxialLigament, dict(linear_stiffness=100, transition_strain=0.06,
                                           damping=0.003, slack_length=0)),
    (sm.Millard2012AxialMuscle, dict(max_iso_force=1000, opt_fibre_length=0.1,
                                     tendon_slack_length=0.2, opt_pennation_angle=0,
                                     max_contraction_velocity=10, fibre_damping=0,
                                     rigid_tendon=False, ignore_force_velocity=False)),
    (sm.Thelen2003AxialMuscle, dict(fmax_tendon_strain=0.04, fmax_muscle_strain=0.6,
                                    k_shape_active=0.45, k_shape_passive=5, af=0.25, flen=1.4,
                                    fv_linear_extrap_threshold=0.99)),
]


@pytest.mark.parametrize("cls, expected", DEFAULTS)
def test_artisynth_defaults(cls, expected):
    props = cls().properties()
    for name, value in expected.items():
        assert props[name] == value, name


def test_constructor_argument_order():
    assert sm.LinearAxialMaterial(20, 10).properties() == dict(stiffness=20, damping=10)
    m = sm.SimpleAxialMuscle(20, 10, 5)
    assert (m.stiffness, m.damping, m.max_force) == (20, 10, 5)
    m = sm.ConstantAxialMuscle(3, 0.2, 0.1)
    assert (m.max_force, m.passive_fraction, m.damping) == (3, 0.2, 0.1)
    m = sm.LinearAxialMuscle(3, 1, 2, 0.5, 0.1)
    assert (m.max_force, m.opt_length, m.max_length, m.passive_fraction, m.damping) == \
        (3, 1, 2, 0.5, 0.1)
    m = sm.PeckAxialMuscle.create(3, 1, 2, 0.25, 0.5, 0.1)
    assert (m.max_force, m.opt_length, m.max_length, m.tendon_ratio, m.passive_fraction,
            m.damping) == (3, 1, 2, 0.25, 0.5, 0.1)
    m = sm.BlemkerAxialMuscle(2, 1.5, 10, 0.1, 5)
    assert (m.max_length, m.opt_length, m.max_force, m.exp_stress_coeff,
            m.uncrimping_factor) == (2, 1.5, 10, 0.1, 5)
    m = sm.Blankevoort1991AxialLigament(50, 0.3, 0.01)
    assert (m.linear_stiffness, m.slack_length, m.damping) == (50, 0.3, 0.01)
    m = sm.Millard2012AxialMuscle(10, 0.5, 0.4, 0.3)
    assert (m.max_iso_force, m.opt_fibre_length, m.tendon_slack_length,
            m.opt_pennation_angle) == (10, 0.5, 0.4, 0.3)
    m = sm.Thelen2003AxialTendon(10, 0.5)
    assert (m.max_iso_force, m.tendon_slack_length) == (10, 0.5)


def test_factories():
    m = sm.LinearAxialMuscle.create(2.0, 0.4)
    assert (m.max_force, m.opt_length, m.max_length, m.passive_fraction) == (2, 0.4,
                                                                            0.6000000000000001, 1)
    assert sm.ConstantAxialMuscle.create(4).max_force == 4
    assert sm.PeckAxialMuscle.create().force_scaling == 1


# --- each law on every branch ----------------------------------------------------

def check(material, oracle, points):
    for l, ldot, l0, a in points:
        got = material.compute_f(l, ldot, l0, a)
        assert got == pytest.approx(oracle(l, ldot, l0, a), rel=1e-13, abs=1e-13), (l, ldot, a)


def test_linear_axial_material():
    m = sm.LinearAxialMaterial(20, 10)
    check(m, lambda l, v, l0, a: ref.linear_axial_material(l, v, l0, 20, 10),
          [(0.5, 0, 0, 0), (0.5, 0.2, 0.1, 0), (0.05, -1, 0.1, 1)])
    assert m.compute_f(0.5) == 10.0  # the RigidBodySpring initial tension


@pytest.mark.parametrize("tau, unilateral", [(0, False), (0.1, False), (0.1, True), (0, True)])
def test_simple_axial_muscle(tau, unilateral):
    m = sm.SimpleAxialMuscle(20, 10, 10)
    m.blend_interval, m.unilateral = tau, unilateral
    points = [(l, v, 1.0, a) for l in (0.7, 0.9, 0.95, 1.0, 1.05, 1.1, 1.3)
              for v in (-0.5, 0.3) for a in (0, 0.6)]
    check(m, lambda l, v, l0, a: ref.simple_axial_muscle(l, v, l0, a, 20, 10, 10, tau, unilateral),
          points)
    assert sm.SimpleAxialMuscle(20, 10, 10).compute_f(0.5, 0, 0, 1) == 20.0


def test_simple_axial_muscle_blend_is_c1():
    m = sm.SimpleAxialMuscle(20, 0, 0)
    m.blend_interval = 0.1
    for dl in (-0.1, 0.0, 0.1):
        left, right = m.compute_f(1 + dl - 1e-9, 0, 1), m.compute_f(1 + dl + 1e-9, 0, 1)
        assert left == pytest.approx(right, abs=1e-7)
        assert m.compute_dfdl(1 + dl - 1e-9, 0, 1) == pytest.approx(
            m.compute_dfdl(1 + dl + 1e-9, 0, 1), abs=1e-6)
    assert m.compute_dfdl(1.5, 0, 1) == 20.0


def test_constant_axial_muscle():
    m = sm.ConstantAxialMuscle(3, 0.2, 0.5)
    check(m, lambda l, v, l0, a: ref.constant_axial_muscle(v, a, 3, 0.2, 0.5),
          [(0.1, 0, 0, 0), (2, 1, 0, 0.5), (5, -2, 0, 1)])


def test_linear_axial_muscle_branches():
    m = sm.LinearAxialMuscle(3, 1.0, 2.0, 0.5, 0.1)
    points = [(l, 0.2, 0, a) for l in (0.5, 1.0, 1.25, 1.5, 2.0, 2.5) for a in (0, 0.7)]
    check(m, lambda l, v, l0, a: ref.linear_axial_muscle(l, v, a, 3, 1, 2, 0.5, 0.1), points)
    assert m.compute_f(2.0, 0, 0, 1) == pytest.approx(3 * 1.5)


def test_peck_axial_muscle_branches():
    m = sm.PeckAxialMuscle.create(1, 1, 2, 0, 1)   # Figure 4.5 parameters
    points = [(l, 0, 0, a) for l in (0.3, 0.5, 0.75, 1.0, 1.25, 1.5, 1.8, 2.0, 2.5) for a in (0, 1)]
    check(m, lambda l, v, l0, a: ref.peck_axial_muscle(l, v, a, 1, 1, 2, 0, 1, 0), points)
    assert m.compute_f(1.0, 0, 0, 1) == pytest.approx(1.0)    # peak of the cosine, no passive
    assert m.compute_f(2.5, 0, 0, 1) == pytest.approx(1.0)    # saturated passive only
    t = sm.PeckAxialMuscle.create(2, 1, 1.5, 0.4, 0.3, 0.2)
    points = [(l, 0.5, 0, 0.8) for l in (0.65, 0.7, 1.0, 1.3, 1.35, 1.6)]
    check(t, lambda l, v, l0, a: ref.peck_axial_muscle(l, v, a, 2, 1, 1.5, 0.4, 0.3, 0.2), points)


def test_blemker_axial_muscle_branches():
    m = sm.BlemkerAxialMuscle(1.4, 1.0, 1.0, 0.05, 6.6)
    m.damping = 0.3
    points = [(l, 0.1, 0, a) for l in (0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.4, 1.5, 1.6, 1.8)
              for a in (0, 1)]
    check(m, lambda l, v, l0, a: ref.blemker_axial_muscle(l, v, a, 1.4, 1, 1, 0.05, 6.6, 0.3),
          points)
    assert m.compute_dfdldot(1.2, 0.1, 0, 1) == 0.3   # not 1000 x damping as in ArtiSynth


def test_blankevoort_ligament_branches():
    m = sm.Blankevoort1991AxialLigament(100, 0.5, 0.003)
    points = [(l, v, 0, 0) for l in (0.4, 0.5, 0.51, 0.53, 0.55, 0.6) for v in (-0.2, 0, 0.2)]
    check(m, lambda l, v, l0, a: ref.blankevoort_ligament(l, v, 100, 0.5, 0.003), points)
    # continuity at the transition strain
    e_t = 0.5 * (1 + 0.06)
    assert m.compute_f(e_t - 1e-12) == pytest.approx(m.compute_f(e_t + 1e-12), abs=1e-8)


@pytest.mark.parametrize("cls, curve", [
    (sm.Millard2012AxialTendon, millard2012.tendon_force_length),
    (sm.Thelen2003AxialTendon, thelen2003.tendon_force_length)])
def test_tendon_materials(cls, curve):
    m = cls(10, 0.5)
    for l in (0.4, 0.5, 0.505, 0.51, 0.52, 0.53, 0.6):
        assert m.compute_f(l, 3.0, 0, 1) == pytest.approx(10 * curve(l / 0.5), rel=1e-14,
                                                          abs=1e-14)
    assert m.compute_f(0.5 * 1.02) == pytest.approx(10 * ref.hermite(
        millard2012.TENDON_FORCE_LENGTH_KNOTS, 1.02) if cls is sm.Millard2012AxialTendon
        else 10 * ref.thelen_tendon(1.02), rel=1e-13)


def millard_curves():
    fv = lambda vn, a: 0.0 if vn < -1 else ref.hermite(millard2012.FORCE_VELOCITY_KNOTS, vn)
    return (lambda x: ref.hermite(millard2012.ACTIVE_FORCE_LENGTH_KNOTS, x),
            lambda x: ref.hermite(millard2012.PASSIVE_FORCE_LENGTH_KNOTS, x), fv)


def thelen_curves():
    return ref.thelen_active, ref.thelen_passive, ref.thelen_force_velocity


@pytest.mark.parametrize("cls, curves", [(sm.Millard2012AxialMuscle, millard_curves()),
                                         (sm.Thelen2003AxialMuscle, thelen_curves())])
@pytest.mark.parametrize("phi, beta, ignore_fv", [(0, 0, False), (math.radians(20), 0.1, False),
                                                  (0.3, 0, True)])
def test_rigid_tendon_equilibrium_muscles(cls, curves, phi, beta, ignore_fv):
    m = cls(10, 0.5, 0.2, phi)
    m.rigid_tendon, m.fibre_damping, m.ignore_force_velocity = True, beta, ignore_fv
    for l in (0.1, 0.2, 0.4, 0.6, 0.7, 0.9, 1.2):
        for ldot in (-6, -1, 0, 1, 4):
            for a in (0, 0.5, 1):
                expected = ref.rigid_tendon_muscle(l, ldot, a, curves, 10, 0.5, 0.2, phi, 10,
                                                   beta, ignore_fv)
                assert m.compute_f(l, ldot, 0, a) == pytest.approx(expected, rel=1e-12,
                                                                   abs=1e-12), (l, ldot, a)


def test_rigid_tendon_muscle_with_negative_muscle_length_gives_zero():
    m = sm.Millard2012AxialMuscle(10, 0.5, 0.5, 0.2)
    m.rigid_tendon = True
    assert m.compute_f(0.4, 0, 0, 1) == 0.0


def test_rigid_tendon_muscle_at_optimal_length_gives_fo_cos_phi():
    phi = math.radians(20)
    m = sm.Millard2012AxialMuscle(10, 0.5, 0.0, phi)
    m.rigid_tendon = True
    lm = 0.5 * math.cos(phi)
    assert m.compute_f(lm, 0, 0, 1) == pytest.approx(10 * math.cos(phi), rel=1e-14)


# --- AD derivatives against central differences ----------------------------------

def material_cases():
    simple = sm.SimpleAxialMuscle(20, 10, 10)
    simple.blend_interval = 0.1
    blemker = sm.BlemkerAxialMuscle(1.4, 1.0, 5.0, 0.05, 6.6)
    blemker.damping = 0.2
    millard = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
    millard.rigid_tendon, millard.fibre_damping = True, 0.1
    thelen = sm.Thelen2003AxialMuscle(10, 0.5, 0.2, 0.3)
    thelen.rigid_tendon = True
    lig = sm.Blankevoort1991AxialLigament(100, 0.5, 0.003)
    # (material, kinks in l, kinks in ldot)
    return [
        (sm.LinearAxialMaterial(20, 10), [], []),
        (simple, [0.9, 1.0, 1.1], []),
        (sm.ConstantAxialMuscle(3, 0.2, 0.5), [], []),
        (sm.LinearAxialMuscle(3, 1.0, 2.0, 0.5, 0.1), [1.0, 2.0], []),
        (sm.PeckAxialMuscle.create(2, 1, 1.5, 0.4, 0.3, 0.2), [0.7, 1.0, 1.3, 1.5], []),
        (blemker, [0.4, 0.6, 1.0, 1.4, 1.6], []),
        (sm.Millard2012AxialTendon(10, 0.5), [0.5, 0.5 * 1.0144772727272726,
                                               0.5 * 1.037121212121212, 0.5 * 1.049], []),
        (sm.Thelen2003AxialTendon(10, 0.5), [0.5, 0.5 * 1.02434462151503519], []),
        (lig, [0.5, 0.53], [0.0]),
        (millard, None, None),
        (thelen, None, None),
    ]


CASES = material_cases()


@pytest.mark.parametrize("index", range(len(CASES)))
@settings(max_examples=40, deadline=None)
@given(l=st.floats(0.3, 1.9), ldot=st.floats(-2, 2), a=st.floats(0, 1))
def test_ad_derivatives_match_central_differences(index, l, ldot, a):
    material, l_kinks, v_kinks = CASES[index]
    h = 1e-6
    if l_kinks is None:
        # equilibrium muscles: step both ways and require a smooth neighbourhood
        f = lambda x, v: material.compute_f(x, v, 0, a)
        assume(abs(f(l + 2 * h, ldot) - 2 * f(l + h, ldot) + f(l, ldot)) < 1e-6)
        assume(abs(f(l - 2 * h, ldot) - 2 * f(l - h, ldot) + f(l, ldot)) < 1e-6)
        assume(abs(f(l, ldot + 2 * h) - 2 * f(l, ldot + h) + f(l, ldot)) < 1e-6)
        assume(abs(f(l, ldot - 2 * h) - 2 * f(l, ldot - h) + f(l, ldot)) < 1e-6)
        assume(abs(ldot) > 1e-4)  # fV is C1 but not C2 at zero velocity
    else:
        assume(all(abs(l - k) > 1e-4 for k in l_kinks))
        assume(all(abs(ldot - k) > 1e-4 for k in v_kinks))
    f = lambda x, v: material.compute_f(x, v, 1.0, a)
    dfdl = (f(l + h, ldot) - f(l - h, ldot)) / (2 * h)
    dfdv = (f(l, ldot + h) - f(l, ldot - h)) / (2 * h)
    scale = 1 + abs(f(l, ldot))
    assert material.compute_dfdl(l, ldot, 1.0, a) == pytest.approx(dfdl, abs=1e-6 * scale,
                                                                   rel=1e-6)
    assert material.compute_dfdldot(l, ldot, 1.0, a) == pytest.approx(dfdv, abs=1e-6 * scale,
                                                                      rel=1e-6)


# --- kinds of input ---------------------------------------------------------------

@pytest.mark.parametrize("index", range(len(CASES)))
def test_symbolic_and_numeric_results_agree_exactly(index):
    material = CASES[index][0]
    points = [(l, v, a) for l in np.linspace(0.3, 1.9, 9) for v in (-1.0, 0.5) for a in (0, 0.6)]
    for kind in (ca.SX, ca.MX):
        l, v, a = kind.sym("l"), kind.sym("v"), kind.sym("a")
        exprs = [material.compute_f(l, v, 1.0, a), material.compute_dfdl(l, v, 1.0, a),
                 material.compute_dfdldot(l, v, 1.0, a)]
        assert all(isinstance(e, kind) for e in exprs)
        f = ca.Function("f", [l, v, a], exprs)
        for p in points:
            symbolic = [float(x) for x in f(*p)]
            numeric = [material.compute_f(p[0], p[1], 1.0, p[2]),
                       material.compute_dfdl(p[0], p[1], 1.0, p[2]),
                       material.compute_dfdldot(p[0], p[1], 1.0, p[2])]
            assert symbolic == numeric


def test_numpy_broadcasting_and_kinds():
    m = sm.PeckAxialMuscle.create(1, 1, 2, 0, 1)
    l = np.linspace(0, 3, 7)
    a = np.array([[0.0], [1.0]])
    out = m.compute_f(l, 0.0, 0.0, a)
    assert isinstance(out, np.ndarray) and out.shape == (2, 7)
    assert out[1, 2] == pytest.approx(ref.peck_axial_muscle(1.0, 0, 1, 1, 1, 2, 0, 1, 0))
    assert isinstance(m.compute_f(1.0, 0, 0, 1), float)
    dm = m.compute_f(ca.DM([1.0, 1.25]), 0, 0, 1)
    assert isinstance(dm, ca.DM) and dm.shape == (2, 1)
    x = ca.SX.sym("x", 3)
    expr = m.compute_f(x, 0, 0, 1)
    assert expr.shape == (3, 1)
    values = ca.Function("f", [x], [expr])(ca.DM([0.5, 1.0, 1.5]))
    assert np.allclose(np.asarray(values).ravel(), m.compute_f(np.array([0.5, 1.0, 1.5]), 0, 0, 1))


def test_function_returns_force_and_derivatives():
    m = sm.SimpleAxialMuscle(20, 10, 10)
    f = m.function()
    assert isinstance(f, ca.Function)
    assert f.name_in() == ["l", "ldot", "l0", "excitation"]
    F, dFdl, dFdldot = f(0.5, 0.1, 0.0, 0.5)
    assert (float(F), float(dFdl), float(dFdldot)) == (0.5 * 20 + 1 + 5, 20, 10)
    assert m.function() is f            # cached
    m.stiffness = 30
    assert m.function() is not f        # a property change rebuilds it
    assert float(m.function()(0.5, 0, 0, 0)[0]) == 15.0
    mapped = f.map(1000)
    out = mapped(np.linspace(0, 1, 1000), 0, 0, 1)
    assert np.asarray(out[0]).shape == (1, 1000)


def test_symbolic_properties_for_parameter_estimation():
    k = ca.SX.sym("k")
    m = sm.LinearAxialMaterial(1.0, 0.0)
    m.stiffness = k
    expr = m.compute_f(2.0, 0, 0.5)
    assert float(ca.Function("f", [k], [expr])(3.0)) == 4.5
    assert float(ca.Function("g", [k], [ca.jacobian(expr, k)])(3.0)) == 1.5
    with pytest.raises(ValueError, match="numeric properties"):
        m.function()


# --- validation ------------------------------------------------------------------

@pytest.mark.parametrize("cls, name, value, allowed", [
    (sm.SimpleAxialMuscle, "max_force", -1, "[0.0, inf)"),
    (sm.LinearAxialMaterial, "stiffness", -2, "[0.0, inf)"),
    (sm.PeckAxialMuscle, "tendon_ratio", 1.0, "[0.0, 1.0)"),
    (sm.Millard2012AxialMuscle, "opt_pennation_angle", math.pi / 2, "[0.0, pi/2)"),
    (sm.Millard2012AxialMuscle, "opt_pennation_angle", -0.1, "[0.0, pi/2)"),
    (sm.Millard2012AxialMuscle, "opt_fibre_length", 0.0, "(0.0, inf)"),
    (sm.Thelen2003AxialMuscle, "flen", 1.0, "(1.0, inf)"),
    (sm.Millard2012AxialTendon, "tendon_slack_length", 0.0, "(0.0, inf)"),
    (sm.Blankevoort1991AxialLigament, "transition_strain", 0.0, "(0.0, inf)"),
    (sm.BlemkerAxialMuscle, "opt_length", -1.0, "(0.0, inf)"),
    (sm.ConstantAxialMuscle, "max_force", float("nan"), "[0.0, inf)"),
])
def test_invalid_property_raises_and_keeps_old_value(cls, name, value, allowed):
    m = cls()
    before = getattr(m, name)
    with pytest.raises(ValueError) as info:
        setattr(m, name, value)
    assert name in str(info.value) and allowed in str(info.value)
    assert getattr(m, name) == before


def test_relations_between_properties_are_checked_when_evaluated():
    m = sm.LinearAxialMuscle(1, 2.0, 1.0)
    with pytest.raises(ValueError, match="max_length must be greater than opt_length"):
        m.compute_f(1.0)
    with pytest.raises(ValueError, match="max_length must be greater than opt_length"):
        sm.BlemkerAxialMuscle(1.0, 1.0).compute_f(1.0)
    with pytest.raises(ValueError, match="opt_length must be in"):
        sm.PeckAxialMuscle().compute_f(1.0)
    with pytest.raises(ValueError, match="slack_length must be in"):
        sm.Blankevoort1991AxialLigament().compute_f(1.0)
    t = sm.Thelen2003AxialMuscle()
    t.rigid_tendon, t.fv_linear_extrap_threshold = True, 0.5
    with pytest.raises(ValueError, match="fv_linear_extrap_threshold"):
        t.compute_f(0.3)


def test_set_properties_is_all_or_nothing():
    m = sm.SimpleAxialMuscle(1, 2, 3)
    with pytest.raises(ValueError, match="damping"):
        m.set_properties(stiffness=5, damping=-1)
    assert (m.stiffness, m.damping) == (1, 2)
    with pytest.raises(ValueError, match="no property 'stifness'"):
        m.set_properties(stifness=5)


def test_force_scaling_is_one_and_deprecated():
    for cls in (sm.ConstantAxialMuscle, sm.LinearAxialMuscle, sm.PeckAxialMuscle):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            m = cls()
            assert m.force_scaling == 1.0
        with pytest.warns(DeprecationWarning, match="force_scaling is deprecated"):
            m.force_scaling = 1000
    m = sm.ConstantAxialMuscle(1, 0.5)
    with pytest.warns(DeprecationWarning):
        m.force_scaling = 1000
    assert m.compute_f(1.0, 0, 0, 0.5) == 1000.0


# --- components ----------------------------------------------------------------

def test_axial_spring_and_muscle_defaults():
    spring = sm.AxialSpring("s")
    assert spring.get_material() == sm.LinearAxialMaterial(1, 0)
    assert spring.rest_length == 0.0
    assert spring.compute_f(2.0, 1.0) == 2.0
    muscle = sm.Muscle("m")
    assert muscle.get_material() == sm.SimpleAxialMuscle(1, 0, 1)
    assert muscle.compute_f(2.0) == 2.0


def test_muscle_excitation_is_clamped_and_reaches_the_material():
    muscle = sm.Muscle("m", rest_length=0.5)
    muscle.set_material(sm.SimpleAxialMuscle(20, 10, 10))
    for value, expected in ((-0.5, 0.0), (0.3, 0.3), (1.7, 1.0)):
        muscle.set_excitation(value)
        assert muscle.get_excitation() == expected
        assert muscle.compute_f(1.0, 0.0) == pytest.approx(20 * 0.5 + 10 * expected)
    # a spring ignores excitation even with a muscle material
    spring = sm.AxialSpring(material=sm.SimpleAxialMuscle(20, 10, 10))
    assert spring.compute_f(0.5) == 10.0


def test_set_material_stores_a_copy():
    material = sm.SimpleAxialMuscle(20, 10, 10)
    muscle = sm.Muscle("m")
    muscle.set_material(material)
    material.stiffness = 99
    assert muscle.get_material().stiffness == 20
    assert muscle.get_material() is not material


def test_force_norm_divides_by_force_scaling():
    muscle = sm.Muscle("m")
    m = sm.ConstantAxialMuscle(2.0)
    with pytest.warns(DeprecationWarning):
        m.force_scaling = 1000
    muscle.set_material(m)
    muscle.set_excitation(0.5)
    assert muscle.compute_f(1.0) == 1000.0
    assert muscle.get_force_norm(1.0) == 1.0
