"""De Groote's muscle while slack: OpenSim's negative tendon force below slack
(the default), the option to clip it, and both model formulations (muscle
length, tendon force) through slack and taut phases."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.curves import degroote2016 as dgf
from symmuscle.demos import end_point_x
from symmuscle.model import ExcitationController, MechModel, Muscle, Particle
from symmuscle.simulation import simulate

T = 0.5


def material(clip=False, tendon_force_state=False, damping=0.1):
    m = sm.DeGrooteFregly2016AxialMuscle(10.0, 0.5, T, math.radians(20.0))
    m.set_properties(clip_negative_tendon_force=clip, tendon_force_state=tendon_force_state,
                     ignore_passive_fibre_force=True, fibre_damping=damping)
    return m


def pulses(t):
    """Excitation 0.5 during two pulses, 0 otherwise: taut while active, slack between."""
    return 0.5 if 0.3 < t < 0.6 or 1.0 < t < 1.2 else 0.0


def driven_muscle(**options) -> MechModel:
    """The EquilibriumMuscleDemo motion (0.75 -> 1.5 -> 0.75) on one De Groote muscle."""
    mech = MechModel("dgf")
    mech.set_gravity(0, 0, 0)
    fixed = mech.add_particle(Particle("fixed", 1.0, 0, 0, 0))
    fixed.set_dynamic(False)
    driven = mech.add_particle(Particle("driven", 1.0, 0.75, 0, 0))
    driven.set_dynamic(False)
    driven.set_prescribed_motion(lambda t: [end_point_x(t), 0, 0])
    muscle = Muscle("mus")
    muscle.set_material(material(**options))
    mech.attach_axial_spring(fixed, driven, muscle)
    mech.add_controller(ExcitationController(muscle, pulses))
    muscle.set_excitation(0.0)
    return mech


# -- the curve ------------------------------------------------------------------------
@pytest.mark.parametrize("ltn", [0.9, 0.99, 0.999])
def test_tendon_curve_is_negative_below_slack_as_in_opensim(ltn):
    c1, c2, c3 = dgf.TENDON_C
    opensim = c1 * math.exp(dgf.tendon_shape(0.049) * (ltn - c2)) - c3
    assert opensim < 0
    assert float(material().tendon_force_length(ltn)) == pytest.approx(opensim, rel=1e-13)
    assert float(material(clip=True).tendon_force_length(ltn)) == 0.0


@pytest.mark.parametrize("ltn", [1.0, 1.01, 1.049, 1.2])
def test_clipping_keeps_the_curve_above_slack(ltn):
    assert float(material(clip=True).tendon_force_length(ltn)) == \
        float(material().tendon_force_length(ltn))


# -- the tendon-force form: the state is determined in every state -----------------------
@settings(max_examples=40, deadline=None)
@given(ft=st.floats(-0.15, 1.2), dft=st.floats(-5, 5), a=st.floats(0, 1),
       clip=st.booleans(), damping=st.sampled_from([0.0, 0.1]))
def test_tendon_force_row_derivative_is_at_most_minus_one(ft, dft, a, clip, damping):
    m = material(clip=clip, damping=damping)
    m.ignore_passive_fibre_force = False
    if clip and abs(ft) < 1e-9:
        return     # the kink of the clipped form
    x, xdot = ca.SX.sym("ft"), ca.SX.sym("dft")
    h = 0.01
    residual = m.implicit_tendon_force_residual(0.75, 0.3, x, xdot, a)
    row = ca.Function("row", [x, xdot], [ca.jacobian(residual, x) + ca.jacobian(residual, xdot) / h])
    assert float(row(ft, dft)) <= -1 + 1e-12


def test_clipped_tendon_force_form_has_lm_l_minus_T_while_slack():
    m = material(clip=True)
    for ft in (-0.1, -1e-3, 0.0):
        assert float(m.muscle_length_from_tendon_force(0.9, ft)) == pytest.approx(0.9 - T,
                                                                                  abs=1e-15)
        assert float(m.muscle_velocity_from_tendon_force_rate(0.9, 0.7, ft, 3.0)) == 0.7
        assert float(m.tension_from_tendon_force(ft)) == 0.0
    assert float(m.tension_from_tendon_force(0.4)) == pytest.approx(4.0)
    assert float(material().tension_from_tendon_force(-0.1)) == pytest.approx(-1.0)


# -- simulations through slack and taut phases ---------------------------------------------
@pytest.fixture(scope="module")
def runs():
    return {(state, clip): simulate(driven_muscle(tendon_force_state=state, clip=clip), 2.0, 0.01)
            for state in (False, True) for clip in (False, True)}


@pytest.mark.parametrize("state", [False, True], ids=["muscle_length", "tendon_force"])
def test_both_forms_run_through_slack_phases(runs, state):
    for clip in (False, True):
        r = runs[state, clip]
        assert r.t[-1] == 2.0 and np.all(np.isfinite(r.states))
        force = r["mus.force"]
        assert force.max() > 4          # taut and pulling during the pulses
        assert np.sum(force <= 0) > 90  # slack for about half the run


@pytest.mark.parametrize("state", [False, True], ids=["muscle_length", "tendon_force"])
def test_opensim_curve_pushes_while_damping_shortens_a_slack_muscle(runs, state):
    force = runs[state, False]["mus.force"]
    # ft equals the muscle force, here the fibre damping of the shortening fibre
    assert -0.2 * 10 < force.min() < -0.1


def test_clipped_forms_give_force_zero_and_lm_l_minus_T_while_slack(runs):
    for state in (False, True):
        r = runs[state, True]
        l, lm, force = r["mus.length"], r["mus.muscle_length"], r["mus.force"]
        assert force.min() == 0.0
        slack = force == 0
        if state:   # tendon-force form: exactly ArtiSynth's l - T
            np.testing.assert_allclose(lm[slack], l[slack] - T, rtol=0, atol=1e-12)
        else:       # muscle-length form: l - T + |M| T / k for a negative muscle force M
            offset = lm[slack] - (l[slack] - T)
            assert offset.min() > -1e-12 and offset.max() < 2e-3
            # and l - T (to Newton's tolerance) where the muscle force is not negative
            still = slack & (np.abs(np.gradient(lm, r.t)) < 1e-9)
            assert still.sum() > 20
            np.testing.assert_allclose(lm[still], l[still] - T, rtol=0, atol=1e-10)


def test_clipping_changes_only_the_slack_phases(runs):
    for state in (False, True):
        clipped, opensim = runs[state, True]["mus.force"], runs[state, False]["mus.force"]
        taut = (clipped > 0.5) & (opensim > 0.5)
        assert taut.sum() > 30
        np.testing.assert_allclose(clipped[taut], opensim[taut], rtol=1e-2)
