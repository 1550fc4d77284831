"""Compliant-tendon stepping of the equilibrium muscles: the ArtiSynth state
protocol, derivatives (AD against finite differences of the solved force), the
symbolic laws on every kind of input, and the CasADi step's derivatives."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import symmuscle as sm

H = 0.01


def material(cls=sm.Millard2012AxialMuscle, phi=0.3, damping=0.0, ignore_fv=False):
    m = cls(10.0, 0.5, 0.5, phi)
    m.fibre_damping, m.ignore_force_velocity = damping, ignore_fv
    return m


def stepped(m, l, ldot, a, h=H):
    """``m`` after a first evaluation at l - ldot h and one step of size h to l."""
    m.compute_f(l - ldot * h, 0.0, 0.0, a)
    m.advance_state(0.0, h)
    force = m.compute_f(l, ldot, 0.0, a)
    return m, force


# --- state --------------------------------------------------------------------------

def test_state_protocol():
    m = material()
    assert m.has_state() and m.requires_advance()
    assert m.get_step_size() == -1.0
    assert m.get_muscle_length() == pytest.approx(0.5 * math.cos(0.3))  # ArtiSynth: lo cos(phi)
    assert material(sm.Thelen2003AxialMuscle).get_muscle_length() == 0.0
    m.set_muscle_length(0.3)
    assert m.get_muscle_length() == m.get_muscle_length_prev() == 0.3
    f0 = m.compute_f(0.8, 0.0, 0.0, 1.0)
    lm0 = m.get_muscle_length()
    assert m.get_length() == 0.8 and m.get_tendon_length() == pytest.approx(0.8 - lm0)
    assert m.compute_f(0.8, 0.0, 0.0, 1.0) == f0       # repeated calls: same solve
    m.advance_state(0.0, 0.02)
    assert m.get_step_size() == 0.02 and m.get_muscle_length_prev() == lm0
    f1 = m.compute_f(0.82, 1.0, 0.0, 1.0)
    vm = m.get_muscle_velocity()
    assert vm == pytest.approx((m.get_muscle_length() - lm0) / 0.02, rel=1e-12)
    assert m.get_normalized_fibre_velocity() == pytest.approx(
        vm * math.cos(m.get_pennation_angle()) / 5.0, rel=1e-12)
    assert f1 == pytest.approx(m.tendon_force(0.82, m.get_muscle_length()), rel=1e-14)
    # the equilibrium holds at the solved state
    g = m.equilibrium_residual(0.82, m.get_muscle_length(), vm, 1.0)
    assert abs(g) < 1e-6


def test_first_call_seeds_lm_prev_from_the_equilibrium_at_l_plus_ldot():
    m = material()
    m.set_muscle_length(0.1)  # overridden by the first evaluation, as in ArtiSynth
    m.compute_f(0.8, 0.0, 0.0, 1.0)
    static = material().compute_lm_with_constant_vm(0.8, 0.0, 1.0)
    assert m.get_muscle_length_prev() == static
    assert m.get_muscle_length() == pytest.approx(static, abs=1e-8)
    m2 = material()
    m2.compute_f(0.8, 0.05, 0.0, 1.0)  # h = -1: seeded at l + ldot = 0.85
    assert m2.get_muscle_length_prev() == pytest.approx(
        material().compute_lm_with_constant_vm(0.85, 0.0, 1.0), abs=0.02)


def test_state_round_trip_and_copy():
    m, _ = stepped(material(), 0.9, 0.5, 0.7)
    saved = m.get_state()
    duplicate = m.copy()
    assert duplicate.get_state() == {**saved, "length_valid": False}
    f_next = []
    for mat in (m, duplicate):
        mat.advance_state(H, 2 * H)
        f_next.append(mat.compute_f(0.905, 0.5, 0.0, 0.7))
    assert f_next[0] == f_next[1]
    m.set_state(saved)
    assert m.get_state() == saved
    duplicate.fibre_damping = 0.1  # the copy is independent
    assert m.fibre_damping == 0.0


def test_rigid_tendon_has_no_state_and_stays_symbolic():
    m = material()
    m.rigid_tendon = True
    assert not m.has_state()
    m.advance_state(0.0, 0.01)
    assert m.get_step_size() == -1.0
    assert m.compute_f(0.9, 0.0, 0.0, 1.0) > 0 and m.get_muscle_length() == pytest.approx(0.4)
    x = ca.SX.sym("l")
    assert isinstance(m.compute_f(x, 0.0, 0.0, 1.0), ca.SX)


def test_symbolic_input_to_a_compliant_solve_points_to_the_symbolic_tools():
    m = material()
    for args in ((ca.SX.sym("l"), 0.0, 0.0, 1.0), (0.8, ca.MX.sym("v"), 0.0, 1.0),
                 (0.8, 0.0, 0.0, ca.SX.sym("a"))):
        with pytest.raises(TypeError, match="equilibrium_residual.*step_function"):
            m.compute_f(*args)
    with pytest.raises(TypeError, match="step_function"):
        m.compute_dfdl(ca.SX.sym("l"), 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="step_function"):
        m.function()


def test_passive_force_at_the_solved_state():
    for damping in (0.0, 0.1):
        m, _ = stepped(material(damping=damping), 1.4, 0.8, 1.0)
        lm, vm = m.get_muscle_length(), m.get_muscle_velocity()
        expected = m.passive_muscle_force(1.4, lm, vm)
        assert m.compute_passive_f(1.4, 0.8, 0.0, 1.0) == pytest.approx(expected, rel=1e-14)
        assert expected > 0
        ln = m.normalized_fibre_length(1.4, lm)
        vn = m.normalized_fibre_velocity(1.4, lm, vm)
        fp = sm.curves.millard2012.passive_force_length(ln)
        assert expected == pytest.approx(10 * m.cos_pennation(lm) * (fp + damping * vn),
                                         rel=1e-12)


def test_lm_dot_from_ldot_mode():
    m = material()
    m.compute_lm_dot_from_ldot = True
    static = m.compute_lm_with_constant_vm(0.9, 0.0, 1.0)
    m.compute_f(0.9, 0.0, 0.0, 1.0)
    assert m.get_muscle_length() == static
    m.advance_state(0.0, H)
    m.compute_f(0.91, 1.0, 0.0, 1.0)
    vm = m.get_muscle_velocity()
    assert 0 < vm < 1.0  # part of the stretch goes into the tendon
    assert abs(m.equilibrium_residual(0.91, m.get_muscle_length(), vm, 1.0)) < 1e-6


# --- the symbolic laws on every kind of input ------------------------------------------

LAWS = ["equilibrium_residual", "muscle_force", "tendon_force", "pennation_angle",
        "normalized_fibre_velocity", "normalized_fibre_length", "passive_muscle_force"]


@pytest.mark.parametrize("cls", [sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle])
@pytest.mark.parametrize("name", LAWS)
def test_laws_agree_on_floats_arrays_and_symbols(cls, name):
    m = material(cls, damping=0.1)
    law = getattr(m, name)
    l = np.array([0.7, 0.9, 1.1])
    lm = np.array([0.2, 0.35, 0.55])
    vm, a = 0.4, 0.6
    values = law(l, lm, vm, a)
    assert isinstance(values, np.ndarray) and values.shape == (3,)
    assert [law(float(x), float(y), vm, a) for x, y in zip(l, lm)] == values.tolist()
    for kind in (ca.SX, ca.MX):
        s = [kind.sym(n) for n in ("l", "lm", "vm", "a")]
        f = ca.Function("f", s, [law(*s)])
        assert [float(f(x, y, vm, a)) for x, y in zip(l, lm)] == pytest.approx(
            values.tolist(), rel=1e-14, abs=1e-15)


def test_laws_by_hand():
    phi = math.radians(20)
    m = material(phi=phi)
    lm = 0.5 * math.cos(phi)  # optimal fibre length
    assert m.fibre_length(lm) == pytest.approx(0.5, rel=1e-14)
    assert m.pennation_angle(1.0, lm) == pytest.approx(phi, rel=1e-12)
    assert m.normalized_fibre_force(lm, 0.0, 1.0) == pytest.approx(1.0, rel=1e-14)
    assert m.muscle_force(1.0, lm, 0.0, 1.0) == pytest.approx(10 * math.cos(phi), rel=1e-14)
    ltn = 1.02
    tendon = m.tendon_force(lm + 0.5 * ltn, lm)
    assert tendon == pytest.approx(10 * 0.261688368769098, rel=1e-12)
    assert m.equilibrium_residual(lm + 0.5 * ltn, lm, 0.0, 1.0) == pytest.approx(
        math.cos(phi) - 0.261688368769098, rel=1e-12)


def test_laws_with_symbolic_properties():
    fo, lo = ca.SX.sym("fo"), ca.SX.sym("lo")
    m = sm.Millard2012AxialMuscle(10.0, 0.5, 0.5, 0.3)
    m.max_iso_force, m.opt_fibre_length = fo, lo
    expr = m.muscle_force(0.9, 0.4, 0.1, 1.0)
    value = float(ca.Function("f", [fo, lo], [expr])(10.0, 0.5))
    assert value == pytest.approx(material().muscle_force(0.9, 0.4, 0.1, 1.0), rel=1e-14)
    with pytest.raises(ValueError, match="numeric properties"):
        m.step_function()


# --- derivatives: AD against finite differences of the solved force ------------------

CASES = [
    (sm.Millard2012AxialMuscle, 0.3, 0.0, False),
    (sm.Millard2012AxialMuscle, math.radians(20), 0.1, False),
    (sm.Millard2012AxialMuscle, 0.0, 0.0, True),
    (sm.Thelen2003AxialMuscle, 0.3, 0.0, False),
    (sm.Thelen2003AxialMuscle, 0.5, 0.05, False),
]


def smooth(f, x, h):
    return abs(f(x + 2 * h) - 2 * f(x + h) + f(x)) < 1e-6 and \
        abs(f(x - 2 * h) - 2 * f(x - h) + f(x)) < 1e-6


@pytest.mark.parametrize("index", range(len(CASES)))
@settings(max_examples=25, deadline=None)
@given(l=st.floats(0.6, 1.6), ldot=st.floats(-2.0, 2.0), a=st.floats(0.0, 1.0))
def test_compliant_derivatives_match_central_differences(index, l, ldot, a):
    """compute_dfdl = Fo Dm Dt/(Dm + Dt) and compute_dfdldot = Fo Dv Dt/(Dm + Dt)
    are the derivatives of the solved tendon force at fixed muscle velocity (l)
    and at fixed length (vm); the differences use the CasADi solve (converged to
    machine precision), Dm, Dv and Dt come from AD."""
    cls, phi, damping, ignore_fv = CASES[index]
    m, force = stepped(material(cls, phi, damping, ignore_fv), l, ldot, a)
    lm, vm = m.get_muscle_length(), m.get_muscle_velocity()
    assume(0.0 < lm < l - 0.5)  # an interior root, not a fallback
    solve = m.static_solve_function()
    f_of_l = lambda x: float(solve(x, vm, a)[1])  # noqa: E731
    f_of_vm = lambda v: float(solve(l, v, a)[1])  # noqa: E731
    dl, dv = 1e-6, 1e-5
    assume(smooth(f_of_l, l, dl) and smooth(f_of_vm, vm, dv))
    assume(abs(vm) > 1e-3)  # fV is C1 but not C2 at zero velocity
    # the Brent solve is within 1e-8 (T + lo) of the root: F within Fo fT'/T of that
    assert f_of_l(l) == pytest.approx(force, abs=10 * 60 * 1e-8)
    scale = 1 + abs(force)
    dfdl = (f_of_l(l + dl) - f_of_l(l - dl)) / (2 * dl)
    dfdv = (f_of_vm(vm + dv) - f_of_vm(vm - dv)) / (2 * dv)
    assert m.compute_dfdl(l, ldot, 0.0, a) == pytest.approx(dfdl, rel=1e-5, abs=1e-5 * scale)
    assert m.compute_dfdldot(l, ldot, 0.0, a) == pytest.approx(dfdv, rel=1e-5,
                                                               abs=1e-5 * scale)


def test_derivatives_recompute_after_advance():
    m, _ = stepped(material(), 1.0, 1.0, 1.0)
    first = m.compute_dfdl(1.0, 1.0, 0.0, 1.0)
    m.advance_state(H, 2 * H)
    second = m.compute_dfdl(1.01, 1.0, 0.0, 1.0)  # not yet solved in this step: solves
    assert m.get_length() == 1.01 and second != first


@pytest.mark.parametrize("index", range(len(CASES)))
def test_step_function_ad_is_the_implicit_derivative(index):
    """d F/d l of the CasADi step (AD through the Newton iterations) equals the
    implicit derivative Fo Dt (Dm + Dv/h)/(Dm + Dv/h + Dt) and central differences."""
    cls, phi, damping, ignore_fv = CASES[index]
    m = material(cls, phi, damping, ignore_fv)
    step = m.step_function()
    l, lm_prev, a = ca.MX.sym("l"), ca.MX.sym("lm_prev"), ca.MX.sym("a")
    lm, force, _ = step(l, lm_prev, H, a)
    jac = ca.Function("j", [l, lm_prev, a], [lm, force, ca.jacobian(force, l)])
    s = [ca.SX.sym(n) for n in ("l", "lm", "vm", "a")]
    g = m.equilibrium_residual(*s)
    parts = ca.Function("p", s, [ca.jacobian(g, s[1]), ca.jacobian(g, s[2]),
                                 -ca.jacobian(g, s[0])])
    checked = 0
    for x, prev, act in [(0.9, 0.35, 1.0), (1.1, 0.55, 0.5), (1.3, 0.8, 0.2), (0.8, 0.3, 0.0)]:
        lm_v, f_v, j_v = (float(v) for v in jac(x, prev, act))
        if not 0 < lm_v < x - 0.5:
            continue
        vm = (lm_v - prev) / H
        g_lm, dv, dt = (float(v) for v in parts(x, lm_v, vm, act))  # g_lm = Dm + Dt
        dm = g_lm - dt
        implicit = 10 * dt * (dm + dv / H) / (dm + dv / H + dt)
        fd = (float(step(x + 1e-6, prev, H, act)[1])
              - float(step(x - 1e-6, prev, H, act)[1])) / 2e-6
        assert j_v == pytest.approx(implicit, rel=1e-9)
        assert j_v == pytest.approx(fd, rel=1e-5)
        checked += 1
    assert checked >= 3
