"""Millard2012 with De Groote's normalized tendon-force state (ArtiSynth's
curves): the exact inverse of the tendon spline, the shared tendon-force
laws against the muscle-length formulation, the slack treatments, the
default bounds, refusals, and an optimal control problem solved in both
formulations."""

import os
import sys

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from symmuscle.curves import millard2012 as curves
from symmuscle.curves.hermite import CubicHermiteSpline1d
from symmuscle.materials import Millard2012AxialMuscle
from symmuscle.materials.millard2012 import PLAIN_TENDON_FORCE_STATE_BOUNDS

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_scaling import star_model  # noqa: E402

from ocp import OptimalControlProblem  # noqa: E402
from symmuscle.model import MechModel, Muscle, Particle  # noqa: E402
from symmuscle.simulation import simulate  # noqa: E402

TENDON = curves.tendon_force_length_curve
LINEAR_SLOPE = curves.TENDON_FORCE_LENGTH_KNOTS[-1][2]
FO, T = 100.0, 0.2


def material(transition_strain=1e-4, pennation=0.0, damping=0.1, tendon_force_state=True):
    m = Millard2012AxialMuscle(FO, 0.1, T, pennation)
    m.fibre_damping = damping
    m.slack_transition_strain = transition_strain
    m.tendon_force_state = tendon_force_state
    return m


def function_of(build):
    y = ca.SX.sym("y")
    value = build(y)
    return ca.Function("f", [y], [value, ca.jacobian(value, y)])


# -- the inverse of the tendon spline --------------------------------------------------
def test_inverse_round_trip_over_the_toe_and_the_linear_region():
    knots = [k[1] for k in curves.TENDON_FORCE_LENGTH_KNOTS]
    forces = np.concatenate([np.logspace(-14, 0, 300), np.linspace(1e-6, 3.0, 3001), knots[1:]])
    lengths = np.asarray(TENDON.inverse(forces), float)
    assert np.all(lengths > 1.0) and np.all(np.diff(lengths[300:3301]) > 0)
    assert np.max(np.abs(np.asarray(TENDON(lengths), float) - forces)) < 1e-14
    # the other way: ltn -> fT -> ltn, from just above slack through the linear region
    ltn = np.concatenate([1 + np.logspace(-9, -1.5, 200), np.linspace(1.0001, 1.3, 2000)])
    assert np.max(np.abs(np.asarray(TENDON.inverse(TENDON(ltn)), float) - ltn)) < 2e-15
    # at the knots and in the linear region the inverse is known exactly
    for x, y, _ in curves.TENDON_FORCE_LENGTH_KNOTS[1:]:
        assert float(TENDON.inverse(y)) == pytest.approx(x, abs=1e-15)
    assert float(TENDON.inverse(2.0)) == pytest.approx(1.049 + 1.0 / LINEAR_SLOPE, abs=1e-15)
    # below the first knot (slope 0) there is no inverse: the slack length
    assert float(TENDON.inverse(0.0)) == 1.0 and float(TENDON.inverse(-0.3)) == 1.0


@pytest.mark.parametrize("force", [1e-5, 3.85e-4, 0.05, 0.17, 0.3, 0.67, 0.9, 1.5, 2.5])
def test_inverse_derivative_by_ad_is_the_finite_difference_and_one_over_the_slope(force):
    inverse = function_of(TENDON.inverse)
    value, slope = (float(v) for v in inverse(force))
    h = 1e-4 * force
    central = (float(inverse(force + h)[0]) - float(inverse(force - h)[0])) / (2 * h)
    assert slope == pytest.approx(central, rel=1e-6)
    assert slope * float(TENDON.slope(value)) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("spline", [TENDON, curves.regularized_tendon_force_length_curve(1e-4)])
def test_the_chosen_newton_steps_are_converged(spline):
    assert spline.inverse_steps == {TENDON: 4}.get(spline, 7)
    forces = np.concatenate([np.linspace(0.0, 1.2, 4001), np.logspace(-12, -1, 100)])
    reference = np.asarray(spline.inverse(forces), float)
    more = CubicHermiteSpline1d(spline.knots, "more", inverse_steps=spline.inverse_steps + 3)
    assert np.max(np.abs(np.asarray(more.inverse(forces), float) - reference)) <= 2.3e-16
    fewer = CubicHermiteSpline1d(spline.knots, "fewer", inverse_steps=spline.inverse_steps - 2)
    assert np.max(np.abs(np.asarray(fewer.inverse(forces), float) - reference)) > 1e-12


@pytest.mark.parametrize("bad", [0, -2, 2.5, True, "4"])
def test_inverse_steps_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="inverse_steps must be a positive integer"):
        CubicHermiteSpline1d(curves.TENDON_FORCE_LENGTH_KNOTS, inverse_steps=bad)


def test_a_spline_that_is_not_increasing_has_no_inverse():
    with pytest.raises(ValueError, match="increasing"):
        curves.active_force_length_curve.inverse(0.5)
    with pytest.raises(ValueError, match="not increasing"):
        CubicHermiteSpline1d([(0.0, 0.0, 5.0), (1.0, 1.0, 5.0)]).inverse(0.5)


@pytest.mark.parametrize("e0", [1e-4, 1e-3, 0.02, 0.1])
def test_regularized_spline_is_the_dae_curve_and_inverts_below_slack(e0):
    spline = curves.regularized_tendon_force_length_curve(e0)
    m = material(e0, tendon_force_state=False)
    l = 0.31
    lm = np.linspace(l - T * 1.2, l - T * 0.9, 1501)          # strains -0.1 .. 0.2
    # fR of the model DAE = muscle part - regularized residual
    dae_curve = np.array([float(m.muscle_force(l, x, 0.0, 0.3)) / FO
                          - float(m.regularized_residual(l, x, 0.0, 0.3)) for x in lm])
    ltn = (l - lm) / T
    assert np.max(np.abs(np.asarray(spline(ltn), float) - dae_curve)) < 1e-13
    forces = np.linspace(-0.2, 3.0, 3201)
    back = np.asarray(spline(spline.inverse(forces)), float)
    assert np.max(np.abs(back - forces)) < 1e-14
    assert spline.first_knot[2] == pytest.approx(float(TENDON(1 + e0)) / e0, rel=1e-15)


def test_toe_stiffness_inverse():
    for stiffness in (0.01, 1.4, 15.0):
        force = curves.tendon_force_at_toe_stiffness(stiffness)
        assert float(TENDON.slope(TENDON.inverse(force))) == pytest.approx(stiffness, rel=1e-12)
    for bad in (0.0, -1.0, 16.0):
        with pytest.raises(ValueError, match="stiffness must be in"):
            curves.tendon_force_at_toe_stiffness(bad)


# -- the tendon-force laws against the muscle-length formulation ---------------------------
def equilibrium_from_muscle_length(m, l, ldot, vm, a):
    """The muscle-length formulation's state for (l, vm, a): lm with the model
    DAE's residual 0 (plain G when e0 = 0), and the (ft, dft) it implies."""
    regularized = m.slack_transition_strain > 0
    residual = m.regularized_residual if regularized else m.equilibrium_residual
    lm = brentq(lambda x: float(residual(l, x, vm, a)), 1e-3, l, xtol=1e-16, rtol=1e-15,
                maxiter=500)
    x = ca.SX.sym("lm")
    curve = m.muscle_force(l, x, vm, a) / FO - residual(l, x, vm, a)
    tendon = ca.Function("fR", [x], [curve, ca.jacobian(curve, x)])
    ft, dft_dlm = (float(v) for v in tendon(lm))
    return lm, ft, dft_dlm * (vm - ldot)          # fR depends on l - lm


@settings(max_examples=60, deadline=None)
@given(l=st.floats(0.26, 0.36), ldot=st.floats(-0.5, 0.5), vm=st.floats(-0.5, 0.5),
       a=st.floats(0.0, 1.0), pennation=st.sampled_from([0.0, 0.2]))
def test_residual_is_zero_at_the_muscle_length_equilibrium(l, ldot, vm, a, pennation):
    m = material(1e-4, pennation)
    lm, ft, dft = equilibrium_from_muscle_length(m, l, ldot, vm, a)
    assert float(m.muscle_length_from_tendon_force(l, ft)) == pytest.approx(lm, abs=1e-12)
    assert float(m.muscle_velocity_from_tendon_force_rate(l, ldot, ft, dft)) == \
        pytest.approx(vm, abs=1e-9)
    assert abs(float(m.implicit_tendon_force_residual(l, ldot, ft, dft, a))) < 1e-9
    tension = float(m.regularized_tendon_force(l, lm))
    assert float(m.tension_from_tendon_force(ft)) == pytest.approx(tension, abs=1e-9 * FO)


@settings(max_examples=40, deadline=None)
@given(l=st.floats(0.30, 0.36), ldot=st.floats(-0.3, 0.3), vm=st.floats(-0.3, 0.3),
       a=st.floats(0.2, 1.0))
def test_plain_curve_residual_is_zero_at_the_taut_equilibrium(l, ldot, vm, a):
    m = material(0.0)
    lm, ft, dft = equilibrium_from_muscle_length(m, l, ldot, vm, a)
    assume(ft > 1e-6)
    assert abs(float(m.implicit_tendon_force_residual(l, ldot, ft, dft, a))) < 1e-9
    assert float(m.tension_from_tendon_force(ft)) == pytest.approx(
        float(m.tendon_force(l, lm)), abs=1e-9 * FO)


@settings(max_examples=40, deadline=None)
@given(l=st.floats(0.26, 0.36), ldot=st.floats(-0.5, 0.5), ft=st.floats(-0.12, 2.0),
       dft=st.floats(-5.0, 5.0), a=st.floats(0.0, 1.0))
def test_residual_derivatives_by_ad_are_the_finite_differences(l, ldot, ft, dft, a):
    m = material(1e-4)
    knot_forces = [k[1] for k in curves.regularized_tendon_force_length_curve(1e-4).knots]
    assume(all(abs(ft - f) > 1e-3 for f in knot_forces))    # C1 there, not C2
    x = ca.SX.sym("x", 4)
    residual = m.implicit_tendon_force_residual(x[0], x[1], x[2], x[3], a)
    f = ca.Function("r", [x], [residual, ca.jacobian(residual, x)])
    point = np.array([l, ldot, ft, dft])
    jacobian = np.asarray(f(point)[1], float).ravel()
    assert np.all(np.isfinite(jacobian))
    for i, step in enumerate((1e-7, 1e-6, 1e-7, 1e-6)):
        e = np.zeros(4)
        e[i] = step
        central = (float(f(point + e)[0]) - float(f(point - e)[0])) / (2 * step)
        assert jacobian[i] == pytest.approx(central, rel=1e-5, abs=1e-5)


# -- slack -------------------------------------------------------------------------------
def test_regularized_slack_shortens_the_tendon_by_T_ft_over_k():
    m = material(1e-4)
    k = curves.regularized_tendon_force_length_curve(1e-4).first_knot[2]
    for ft in (-0.1, -1e-3):
        lT = T * (1 + ft / k)
        assert float(m.tendon_length_from_force(ft)) == pytest.approx(lT, rel=1e-13)
        assert float(m.muscle_velocity_from_tendon_force_rate(0.3, 0.7, ft, 2.0)) == \
            pytest.approx(0.7 - T * 2.0 / k, rel=1e-13)
        assert float(m.tension_from_tendon_force(ft)) == 0.0
    assert float(m.tension_from_tendon_force(0.4)) == pytest.approx(0.4 * FO)


def test_plain_curve_holds_the_slack_length_for_non_positive_force():
    m = material(0.0)
    for ft in (-0.1, -1e-3, 0.0):
        assert float(m.muscle_length_from_tendon_force(0.3, ft)) == pytest.approx(0.3 - T,
                                                                                  abs=1e-15)
        assert float(m.muscle_velocity_from_tendon_force_rate(0.3, 0.7, ft, 3.0)) == 0.7
        assert float(m.tension_from_tendon_force(ft)) == 0.0
    # the slack branch's derivatives are finite (dR/dft = -1, no NaN from the inverse)
    x = ca.SX.sym("ft")
    row = ca.Function("row", [x], [ca.jacobian(
        m.implicit_tendon_force_residual(0.3, 0.1, x, 0.5, 0.3), x)])
    assert float(row(-0.05)) == -1.0
    assert np.isfinite(float(row(0.2)))


def test_simulation_through_slack_and_taut_phases_matches_the_muscle_length_state():
    """A 0.5 kg mass thrown up at 0.8 m/s below a passive muscle (Fo 30 N, lo
    0.1 m, T 0.05 m): the tendon goes slack, the mass falls back and stretches
    it.  The same DAE in both states (the regularized slack branch); l stays
    above T."""
    results = {}
    for state in (False, True):
        mech = MechModel("thrown")
        mech.set_gravity(0, 0, -9.81)
        top = mech.add_particle(Particle("top", 1.0, 0, 0, 0))
        top.set_dynamic(False)
        mass = mech.add_particle(Particle("mass", 0.5, 0, 0, -0.15))
        mass.set_velocity((0, 0, 0.8))
        m = Millard2012AxialMuscle(30.0, 0.1, 0.05, 0.1)
        m.fibre_damping = 0.1
        m.tendon_force_state = state
        muscle = Muscle("mus")
        muscle.set_material(m)
        muscle.set_excitation(0.0)
        mech.attach_axial_spring(top, mass, muscle)
        results[state] = simulate(mech, 0.5, 0.001, "radau_iia")
    lm_form, ft_form = results[False], results[True]
    slack = lm_form["mus.force"] <= 0
    assert 100 < slack.sum() < 150 and np.array_equal(ft_form["mus.force"] <= 0, slack)
    assert lm_form["mus.force"].max() > 15.0 and lm_form["mus.length"].min() > 0.11
    assert ft_form["mass.position"][:, 2] == pytest.approx(lm_form["mass.position"][:, 2],
                                                           abs=1e-5)
    assert ft_form["mus.force"] == pytest.approx(lm_form["mus.force"], abs=0.05)


# -- bounds ------------------------------------------------------------------------------
def test_default_bounds():
    lower, upper = PLAIN_TENDON_FORCE_STATE_BOUNDS
    assert upper == 5.0 and lower == pytest.approx(3.8538e-4, rel=1e-4)
    assert float(TENDON.slope(TENDON.inverse(lower))) == pytest.approx(0.05 * LINEAR_SLOPE,
                                                                       rel=1e-12)
    assert material(0.0).tendon_force_state_bounds() == PLAIN_TENDON_FORCE_STATE_BOUNDS
    m = material(1e-4)
    lower, upper = m.tendon_force_state_bounds()
    k = float(TENDON(1.0001)) / 1e-4
    assert (lower, upper) == (pytest.approx(-k, rel=1e-14), 5.0)
    assert float(m.tendon_length_from_force(lower)) == pytest.approx(0.0, abs=1e-15)
    names = [f"m{i}.normalized_tendon_force" for i in range(3)]
    assert star_model(3, "millard_ft").dae().state_bounds == {n: (lower, upper) for n in names}
    assert star_model(3, "millard_ft_plain").dae().state_bounds == {
        n: PLAIN_TENDON_FORCE_STATE_BOUNDS for n in names}


# -- refusals ----------------------------------------------------------------------------
@pytest.mark.parametrize("bad", ["yes", 1, None, 0.0])
def test_tendon_force_state_must_be_a_switch(bad):
    m = material()
    with pytest.raises(ValueError, match="tendon_force_state"):
        m.tendon_force_state = bad
    assert m.tendon_force_state is True


def test_opensim_curves_refuse_the_tendon_force_state():
    m = Millard2012AxialMuscle(FO, 0.1, T, 0.0, curves="opensim")
    m.tendon_force_state = True
    for call in (m.check_properties, m.tendon_force_state_bounds,
                 lambda: m.implicit_tendon_force_residual(0.3, 0.0, 0.2, 0.0, 0.3)):
        with pytest.raises(ValueError, match="tendon_force_state=True needs curves='artisynth'"):
            call()
    m.tendon_force_state = False
    m.check_properties()                          # the muscle-length state is fine


def test_symbolic_transition_strain_is_refused():
    m = material()
    m.slack_transition_strain = ca.SX.sym("e0")
    with pytest.raises(ValueError, match="numeric slack_transition_strain"):
        m.tendon_length_from_force(0.3)


# -- an optimal control problem in both formulations -------------------------------------------
def one_muscle_problem(muscle, intervals=20):
    """One star muscle against the spring: the particle, at rest at t = 0, tracks
    x = 1 cm + 0.5 cm (1 - cos 2 pi t) with a small effort; the muscle stays
    taut (smooth states, one optimum)."""
    problem = OptimalControlProblem(star_model(1, muscle).dae(), t_final=1.0,
                                    intervals=intervals)
    t = np.linspace(0, 1, 201)
    problem.track("mass.position.x", t, 0.01 + 0.005 * (1 - np.cos(2 * np.pi * t)), weight=1e4)
    problem.minimize_effort(weight=1e-3)
    problem.set_guess("m0.excitation", 0.2)
    for name in ("velocity.x", "velocity.y", "velocity.z", "position.y", "position.z"):
        problem.set_initial(f"mass.{name}", 0.0)
    return problem


def test_ocp_reaches_the_muscle_length_optimum():
    solutions = {muscle: one_muscle_problem(muscle).solve(quiet=True, tolerance=1e-10)
                 for muscle in ("millard", "millard_ft", "millard_ft_plain")}
    reference = solutions["millard"]
    assert reference.objective == pytest.approx(1.3504531e-6, rel=1e-6)
    for muscle in ("millard_ft", "millard_ft_plain"):
        solution = solutions[muscle]
        # the same DAE, other state polynomials: the same optimum to 2.3e-6 and
        # excitations to 1.4e-6 (a tendon stiffness 2 % off: 7.6e-5 and 6.5e-6)
        assert solution.objective == pytest.approx(reference.objective, rel=1e-5)
        assert solution["m0.excitation"] == pytest.approx(reference["m0.excitation"], abs=4e-6)
        assert solution["m0.muscle_length"] == pytest.approx(reference["m0.muscle_length"],
                                                             abs=5e-7)
        assert solution["m0.force"].min() > 1.0       # taut: both slack treatments agree
