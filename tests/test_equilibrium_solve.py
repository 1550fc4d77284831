"""The muscle-length solve of the compliant equilibrium muscles: Brent's method,
ArtiSynth's bracket and fallbacks, properties over random materials (hypothesis),
invalid inputs, and the CasADi static solve."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.materials.equilibrium_solve import GTOL, RootSolveError, brent_root

CLASSES = [sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle]


# --- Brent's method ------------------------------------------------------------------

@pytest.mark.parametrize("fn, a, b, root", [
    (lambda x: x ** 3 - 2, 0.0, 2.0, 2 ** (1 / 3)),
    (lambda x: math.cos(x) - x, 0.0, 1.0, 0.7390851332151607),
    (lambda x: math.exp(x) - 10, -3.0, 5.0, math.log(10)),
    (lambda x: (x - 0.3) * abs(x - 0.3) ** 2 * 1e3, 0.0, 1.0, 0.3),  # flat triple root
    (lambda x: -1.0 if x < 0.123 else 1.0, 0.0, 1.0, 0.123),          # a jump
])
def test_brent_finds_roots_to_the_length_tolerance(fn, a, b, root):
    xtol = 1e-10
    x = brent_root(fn, a, fn(a), b, fn(b), xtol, 0.0)
    assert abs(x - root) <= 1.01 * xtol


def test_brent_returns_an_end_point_within_ftol_and_stops_on_ftol():
    fn = lambda x: x - 0.5  # noqa: E731
    assert brent_root(fn, 0.5 - 1e-12, -1e-12, 2.0, 1.5, 1e-9, 1e-11) == 0.5 - 1e-12
    assert brent_root(fn, -1.0, -1.5, 0.5 + 1e-12, 1e-12, 1e-9, 1e-11) == 0.5 + 1e-12
    x = brent_root(fn, 0.0, -0.5, 1.0, 0.5, 0.0, 1e-3)
    assert abs(fn(x)) <= 1e-3


def test_brent_failures_carry_what_was_tried():
    fn = lambda x: -1.0 if x < 0.3 else 1.0  # noqa: E731  (needs ~50 bisections)
    with pytest.raises(RootSolveError) as info:
        brent_root(fn, 0.0, fn(0.0), 1.0, fn(1.0), 0.0, 0.0, max_iter=5, what="test solve")
    error = info.value
    assert error.what == "test solve" and error.iterations == 5
    assert 0.0 <= error.last_iterate <= 1.0 and error.last_value == fn(error.last_iterate)
    assert "test solve" in str(error) and "last iterate" in str(error)
    with pytest.raises(RootSolveError, match="no sign change"):
        brent_root(fn, 0.5, fn(0.5), 1.0, fn(1.0), 1e-9, 0.0)
    nan_inside = lambda x: x - 0.3 if x in (0.0, 1.0) else float("nan")  # noqa: E731
    with pytest.raises(RootSolveError, match="NaN"):
        brent_root(nan_inside, 0.0, -0.3, 1.0, 0.7, 1e-12, 0.0)


# --- random materials and arguments ----------------------------------------------------

@st.composite
def materials(draw):
    cls = draw(st.sampled_from(CLASSES))
    m = cls(draw(st.floats(1.0, 2000.0)), draw(st.floats(0.02, 1.0)),
            draw(st.floats(0.02, 1.0)), draw(st.floats(0.0, 0.7)))
    m.max_contraction_velocity = draw(st.floats(2.0, 20.0))
    m.fibre_damping = draw(st.sampled_from([0.0, 0.05, 0.1]))
    m.ignore_force_velocity = draw(st.booleans())
    return m


@st.composite
def problems(draw):
    """(material, l, vm, excitation) with l from below T to T + 3 lo."""
    m = draw(materials())
    T, lo = m.tendon_slack_length, m.opt_fibre_length
    l = max(0.0, T + lo * draw(st.floats(-0.5, 3.0)))
    vm = lo * m.max_contraction_velocity * draw(st.one_of(st.just(0.0), st.floats(-1.5, 1.5)))
    a = draw(st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0)))
    return m, l, vm, a


def residual(m, l, vm, a):
    """G of lm as a float function (vm clipped as in the solve)."""
    if abs(vm / (m.opt_fibre_length * m.max_contraction_velocity)) < GTOL:
        vm = 0.0
    return lambda lm: m.equilibrium_residual(l, lm, vm, a)


def classify(m, l, vm, a):
    """Which branch of ArtiSynth's findLm applies: 'zero', 'top' or 'root'."""
    g = residual(m, l, vm, a)
    T = m.tendon_slack_length
    if g(0.0) >= -GTOL or l <= T:
        return "zero"
    return "top" if g(l - T) < -GTOL else "root"


def length_tolerance(m):
    return 1e-8 * (m.tendon_slack_length + m.opt_fibre_length)


def single_crossing(m, l, vm, a, points=400):
    """True if G changes sign exactly once on a grid over [0, l - T]."""
    lm = np.linspace(0.0, l - m.tendon_slack_length, points)
    g = m.equilibrium_residual(l, lm, residual_velocity(m, vm), a)
    return int(np.sum(np.diff(np.sign(g)) != 0)) == 1


def residual_velocity(m, vm):
    return 0.0 if abs(vm / (m.opt_fibre_length * m.max_contraction_velocity)) < GTOL else vm


@settings(max_examples=120, deadline=None)
@given(problems())
def test_solution_is_in_the_bracket_and_is_a_root(problem):
    m, l, vm, a = problem
    lm = m.compute_lm_with_constant_vm(l, vm, a)
    T = m.tendon_slack_length
    assert 0.0 <= lm <= max(l - T, 0.0)
    branch = classify(m, l, vm, a)
    if branch == "zero":
        assert lm == 0.0
    elif branch == "top":
        assert lm == l - T
    else:
        assert is_root(m, l, vm, a, lm)


def is_root(m, l, vm, a, lm):
    """|G(lm)| <= GTOL, or G changes sign within the length tolerance of lm."""
    g = residual(m, l, vm, a)
    step = 1.01 * length_tolerance(m)
    below, above = g(max(lm - step, 0.0)), g(min(lm + step, l - m.tendon_slack_length))
    return abs(g(lm)) <= GTOL or below * above <= 0


@settings(max_examples=60, deadline=None)
@given(problems(), st.floats(1e-6, 1e-4))
def test_solution_is_continuous_in_l(problem, relative_change):
    m, l, vm, a = problem
    dl = relative_change * m.opt_fibre_length
    assume(classify(m, l, vm, a) == "root" and classify(m, l + dl, vm, a) == "root")
    assume(single_crossing(m, l, vm, a) and single_crossing(m, l + dl, vm, a))
    lm1 = m.compute_lm_with_constant_vm(l, vm, a)
    lm2 = m.compute_lm_with_constant_vm(l + dl, vm, a)
    # implicit-function slope dlm/dl = -G_l / G_lm at the root, by AD
    x, y = ca.SX.sym("l"), ca.SX.sym("lm")
    g = m.equilibrium_residual(x, y, residual_velocity(m, vm), a)
    slopes = ca.Function("s", [x, y], [ca.jacobian(g, x), ca.jacobian(g, y)])
    steepest = 1.0  # the slope is in [0, 1] where the muscle force grows with lm
    for x, lm in ((l, lm1), (l + dl, lm2)):
        g_l, g_lm = (float(v) for v in slopes(x, lm))
        # away from degenerate roots: a taut tendon and a simple crossing
        assume(g_l < -1e-6 and g_lm > max(1e-6, 1e-3 * abs(g_l)))
        steepest = max(steepest, abs(g_l / g_lm))
    assert abs(lm2 - lm1) <= 2 * steepest * dl + 2.1 * length_tolerance(m)


@settings(max_examples=60, deadline=None)
@given(problems())
def test_casadi_static_solve_agrees_with_brent(problem):
    m, l, vm, a = problem
    assume(classify(m, l, vm, a) != "root" or single_crossing(m, l, vm, a))
    lm, force, g = (float(v) for v in m.static_solve_function()(l, vm, a))
    lm_brent = m.compute_lm_with_constant_vm(l, vm, a)
    flat = max(abs(residual(m, l, vm, a)(x)) for x in (lm, lm_brent)) <= GTOL
    # the same point, or both within GTOL of zero where G is that flat
    assert abs(lm - lm_brent) <= 1.01 * length_tolerance(m) or flat
    assert force == pytest.approx(m.tendon_force(l, lm), rel=1e-12, abs=1e-12)
    if classify(m, l, vm, a) == "root":
        assert is_root(m, l, vm, a, lm)
        assert g == pytest.approx(m.equilibrium_residual(l, lm, residual_velocity(m, vm), a),
                                  abs=1e-15)


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("phi", [0.0, 0.4])
def test_zero_excitation_balances_passive_and_tendon_forces(cls, phi):
    m = cls(100.0, 0.1, 0.2, phi)
    for l in np.linspace(0.0, 0.5, 26):
        lm = m.compute_lm_with_constant_vm(l, 0.0, 0.0)
        assert 0.0 <= lm <= max(l - 0.2, 0.0)
        if classify(m, l, 0.0, 0.0) == "root":
            passive, tendon = m.passive_muscle_force(l, lm), m.tendon_force(l, lm)
            assert passive == pytest.approx(tendon, abs=1e-6 * 100)
            # a muscle stretched past lo even with a slack tendon pulls on the tendon
            assert (tendon > 0) == (m.passive_muscle_force(l, l - 0.2) > 0)


def test_fallbacks():
    m = sm.Millard2012AxialMuscle(10.0, 0.5, 0.5, 0.0)
    # slack tendon
    assert m.compute_lm_with_constant_vm(0.4, 0.0, 1.0) == 0.0
    assert m.compute_lm_with_constant_vm(0.5, 0.0, 1.0) == 0.0
    # a damped muscle lengthening fast pushes more than the barely stretched tendon
    m.fibre_damping = 0.1
    assert m.compute_lm_with_constant_vm(0.5001, 5.0, 0.0) == 0.0
    # shortening faster than Vmax: no active force, damping pulls: lm = l - T
    assert m.compute_lm_with_constant_vm(0.75, -10.0, 1.0) == 0.25
    # tiny velocities count as zero
    m.fibre_damping = 0.0
    assert m.compute_lm_with_constant_vm(0.75, 1e-12, 1.0) == \
        m.compute_lm_with_constant_vm(0.75, 0.0, 1.0)


# --- invalid input ----------------------------------------------------------------------

@pytest.mark.parametrize("args, name", [
    ((-0.1, 0.0, 1.0), "l"), ((float("nan"), 0.0, 1.0), "l"), ((math.inf, 0.0, 1.0), "l"),
    ((0.8, float("nan"), 1.0), "vm"), ((0.8, 0.0, 1.5), "excitation"),
    ((0.8, 0.0, -0.1), "excitation"), ((0.8, 0.0, float("nan")), "excitation"),
    ((np.array([0.7, 0.8]), 0.0, 1.0), "l"), (("x", 0.0, 1.0), "l"),
])
def test_invalid_solve_arguments_raise_value_error(args, name):
    m = sm.Millard2012AxialMuscle()
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        m.compute_lm_with_constant_vm(*args)


@pytest.mark.parametrize("args, name", [
    ((-1.0, 0.0, 0.0, 1.0), "l"), ((0.3, float("nan"), 0.0, 1.0), "ldot"),
    ((0.3, 0.0, 0.0, 2.0), "excitation"),
])
def test_invalid_step_arguments_raise_value_error(args, name):
    m = sm.Thelen2003AxialMuscle()
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        m.compute_f(*args)
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        m.compute_dfdl(*args)


def test_invalid_state_arguments():
    m = sm.Millard2012AxialMuscle()
    with pytest.raises(ValueError, match="t1 must be greater than t0"):
        m.advance_state(0.1, 0.1)
    with pytest.raises(ValueError, match="^t0 must be"):
        m.advance_state(float("nan"), 0.1)
    with pytest.raises(ValueError, match="^lm must be"):
        m.set_muscle_length(-0.01)
    with pytest.raises(ValueError, match="unknown state fields"):
        m.set_state({"muscle_lenght": 0.1})


def test_compliant_tendon_needs_a_positive_slack_length():
    m = sm.Millard2012AxialMuscle(10, 0.5, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"tendon_slack_length must be in \(0, inf\)"):
        m.compute_f(0.5, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"tendon_slack_length must be in \(0, inf\)"):
        m.compute_lm_with_constant_vm(0.5, 0.0, 1.0)
    m.rigid_tendon = True
    assert m.compute_f(0.5, 0.0, 0.0, 1.0) > 0
