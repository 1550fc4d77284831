"""Slack tendons in the model DAE (symmuscle.materials.equilibrium, regularized
residual): ArtiSynth's behaviour while slack (force 0, lm = l - T), its force
trace elsewhere, and a non-singular Jacobian in every state."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.demos import build_equilibrium_muscle_demo
from symmuscle.simulation import simulate
from symmuscle.verification import ARTISYNTH_DEMO_TABLE

T = 0.5          # the demo's tendon slack length
STEP = 0.01


def demo_material(cls=sm.Millard2012AxialMuscle, **properties):
    material = cls(10.0, 0.5, T, math.radians(20.0))
    material.set_properties(**properties)
    return material


def controller(t0, t1):
    """The demo's LengthController: (l, ldot) at t1."""
    if t1 <= 0.75:
        return 0.75 + t1, 1.0
    if t1 <= 1.5:
        return 0.75 + (1.5 - t1), -1.0
    return 0.75, 0.0


def artisynth_demo(excitation, ignore_force_velocity=False, n=200):
    """ArtiSynth's stepping of the demo's compliant muscle (the Python port of
    EquilibriumAxialMuscle, checked against ArtiSynth's table in
    test_equilibrium_demo): forces and muscle lengths at t = 0, 0.01, ..."""
    m = demo_material(ignore_force_velocity=ignore_force_velocity)
    m.set_muscle_length(m.compute_lm_with_constant_vm(0.75, 0.0, excitation))
    forces, lengths = [m.compute_f(0.75, 0.0, 0.0, excitation)], [m.get_muscle_length()]
    for k in range(n):
        t0, t1 = k * STEP, (k + 1) * STEP
        l, ldot = controller(t0, t1)
        m.advance_state(t0, t1)
        forces.append(m.compute_f(l, ldot, 0.0, excitation))
        lengths.append(m.get_muscle_length())
    return np.array(forces), np.array(lengths)


@pytest.fixture(scope="module", params=[False, True], ids=["fv", "ignore_fv"])
def slack_demo(request):
    ignore = request.param
    model = build_equilibrium_muscle_demo(ignore_force_velocity=ignore, excitation=0.0)
    return ignore, simulate(model, 2.0, STEP)


# -- the excitation-0 demo ------------------------------------------------------------
def test_excitation_zero_demo_runs_to_the_end(slack_demo):
    _, r = slack_demo
    assert r.t[-1] == 2.0 and len(r.t) == 201
    assert np.all(np.isfinite(r.states))


def test_slack_force_is_zero_and_muscle_length_is_l_minus_T(slack_demo):
    _, r = slack_demo
    l, lm, force = r["mus1.length"], r["mus1.muscle_length"], r["mus1.force"]
    slack = l - lm <= T * (1 + 1e-12)
    # slack while the fibre is shorter than optimal: the start, the end, and the hold
    assert slack[:20].all() and slack[-70:].all() and not slack[30:120].any()
    assert np.all(force[slack] == 0)
    np.testing.assert_allclose(lm[slack], l[slack] - T, rtol=0, atol=1e-12)


def test_slack_demo_follows_artisynth(slack_demo):
    ignore, r = slack_demo
    forces, lengths = artisynth_demo(0.0, ignore)
    # the same steps are slack (force exactly 0) ...
    np.testing.assert_array_equal(r["mus1.force"] == 0, forces == 0)
    assert (forces == 0).sum() == 94
    # ... and the taut part is ArtiSynth's trace (to its root tolerances)
    np.testing.assert_allclose(r["mus1.force"], forces, rtol=0, atol=2e-6)    # N, of 17
    # lm is looser only where fP and fT are both flat (ln = 1 at the tendon's slack
    # length, t = 0.22 and 1.28): there ArtiSynth's G-tolerance leaves lm loose
    np.testing.assert_allclose(r["mus1.muscle_length"], lengths, rtol=0, atol=5e-6)
    taut = forces > 0.1
    np.testing.assert_allclose(r["mus1.muscle_length"][taut], lengths[taut], rtol=0,
                               atol=1e-8)


def test_demo_runner_at_excitation_zero(tmp_path):
    from symmuscle.demos import run_equilibrium_muscle
    from symmuscle.simulation import read_csv

    outcome = run_equilibrium_muscle(tmp_path, excitation=0.0)
    table = read_csv(outcome["files"][0])
    assert table["t"][-1] == 2.0 and table["fv.mus1.force_norm"][-1] == 0.0
    assert max(outcome["max_difference"].values()) < 1e-3


def test_separate_muscle_and_tendon_agree_while_slack(slack_demo):
    _, r = slack_demo
    assert np.max(np.abs(r["mus0.force_norm"] - r["mus1.force_norm"])) < 1e-3


def test_taut_trace_is_unchanged_by_the_regularization():
    """At excitation 1 the tendon is always taut beyond the transition strain:
    the regularized DAE reproduces the plain residual's run (and so the facts
    table, checked at rel 1e-6 in test_simulate_equilibrium_demo)."""
    regularized = simulate(build_equilibrium_muscle_demo(), 2.0, STEP)
    plain_model = build_equilibrium_muscle_demo()
    plain_model.get("mus1").material.slack_transition_strain = 0.0
    plain = simulate(plain_model, 2.0, STEP)
    np.testing.assert_allclose(regularized["mus1.force"], plain["mus1.force"], rtol=1e-10)
    for t, _, with_fv, _ in ARTISYNTH_DEMO_TABLE:
        assert regularized["mus1.force_norm"][regularized.index(t)] == pytest.approx(
            with_fv, rel=1e-6)


@pytest.mark.parametrize("newton", ["exact", "simplified"])
def test_plain_residual_fails_on_the_slack_demo(newton):
    """What the regularization fixes: without it the run stops while slack
    (the singular iteration matrix is a failed step for either Newton, also
    when the simplified one solves exact Newton's failed step again)."""
    model = build_equilibrium_muscle_demo(excitation=0.0)
    model.get("mus1").material.slack_transition_strain = 0.0
    with pytest.raises(sm.simulation.SimulationError) as failure:
        simulate(model, 2.0, STEP, newton=newton)
    assert failure.value.result.t[-1] == failure.value.time
    if newton == "exact":
        assert failure.value.time > 1.3


# -- the Jacobian -----------------------------------------------------------------------
def muscle_row_jacobian(material, h=STEP):
    """d/dlm of the backward-Euler muscle row R(l, lm, (lm - lm_prev)/h, a)."""
    l, lm, vm, a = (ca.SX.sym(n) for n in ("l", "lm", "vm", "a"))
    rows = [material.regularized_residual(l, lm, vm, a),
            material.equilibrium_residual(l, lm, vm, a)]
    return ca.Function("J", [l, lm, vm, a],
                       [ca.jacobian(r, lm) + ca.jacobian(r, vm) / h for r in rows])


@pytest.mark.parametrize("l, plain_singular", [(0.8, True), (0.97, True), (1.2, False)])
def test_muscle_row_is_non_singular_across_the_transition(l, plain_singular):
    """Fibre damping 0, excitation 0, the tendon strain from -5 % to +5 %
    (l = 0.97: the fibre reaches its optimal length at the tendon's slack length;
    l = 1.2: the stretched fibre's passive force keeps even the plain residual
    regular)."""
    material = demo_material()
    jacobian = muscle_row_jacobian(material)
    strains = np.linspace(-0.05, 0.05, 4001)
    values = np.array([[float(v) for v in jacobian(l, l - T * (1 + e), 0.0, 0.0)]
                       for e in strains])
    k = float(material.tendon_force_length(1 + material.slack_transition_strain)) \
        / material.slack_transition_strain
    # the bound of the Hermite band for a quadratic toe: 2/3 k / T
    assert values[:, 0].min() > 0.66 * k / T
    plain_minimum = np.abs(values[:, 1]).min()
    assert (plain_minimum < 1e-2 * k / T) == plain_singular


def test_demo_step_jacobian_condition_number(slack_demo):
    """The backward-Euler Jacobian of the whole demo along the excitation-0 run:
    finite condition number (the 1e-5 kg junction sets it at 1e5), where the
    plain residual is singular at every slack step."""
    _, r = slack_demo
    conditions = {}
    for e0 in (1e-4, 0.0):
        model = build_equilibrium_muscle_demo(excitation=0.0)
        model.get("mus1").material.slack_transition_strain = e0
        dae = model.dae()
        n = dae.states.size
        x, x0, t = ca.SX.sym("x", n), ca.SX.sym("x0", n), ca.SX.sym("t")
        u, p = ca.SX.sym("u", dae.inputs.size), ca.SX.sym("p", dae.parameters.size)
        F = dae.residual_function()((x - x0) / STEP, x, ca.SX(0, 1), u, p, t)
        J = ca.Function("J", [x, x0, u, p, t], [ca.jacobian(F, x)])
        u0, p0 = dae.read_inputs(), dae.read_parameters()
        conditions[e0] = np.array([np.linalg.cond(np.array(J(r.states[k], r.states[k - 1], u0,
                                                               p0, r.t[k])))
                                   for k in range(1, len(r.t))])
    assert conditions[1e-4].max() < 2e5
    assert np.sum(conditions[0.0] > 1e15) >= 90


# -- the regularized tendon curve ----------------------------------------------------------
CURVES = {
    "millard": lambda: demo_material(),
    "thelen": lambda: demo_material(sm.Thelen2003AxialMuscle),
    "degroote_clipped": lambda: demo_material(sm.DeGrooteFregly2016AxialMuscle,
                                              clip_negative_tendon_force=True),
}


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(sorted(CURVES)), e0=st.floats(1e-6, 1e-2),
       strain=st.floats(-0.2, 0.2))
def test_regularized_curve_is_increasing(name, e0, strain):
    material = CURVES[name]()
    material.slack_transition_strain = e0
    l, lm = ca.SX.sym("l"), ca.SX.sym("lm")
    slope = ca.Function("slope", [l, lm], [ca.jacobian(
        -material.regularized_residual(l, lm, 0.0, 0.0) + material.muscle_force(
            l, lm, 0.0, 0.0) / material.max_iso_force, l)])
    # d fR / dl at l = 1, lm = l - T (1 + strain): fR' / T > 0
    assert float(slope(1.0, 1.0 - T * (1 + strain))) > 0


@pytest.mark.parametrize("name", sorted(CURVES))
def test_regularized_curve_is_c1_and_exact_above_the_transition(name):
    material = CURVES[name]()
    e0 = material.slack_transition_strain
    l = 1.0

    def curve(strain):   # fR(strain) = muscle part - R
        lm = l - T * (1 + strain)
        return float(material.muscle_force(l, lm, 0.0, 0.0) / material.max_iso_force
                     - material.regularized_residual(l, lm, 0.0, 0.0))

    d = 1e-9
    for knot in (0.0, e0):
        left = (curve(knot - d) - curve(knot - 3 * d)) / (2 * d)
        right = (curve(knot + 3 * d) - curve(knot + d)) / (2 * d)
        assert left == pytest.approx(right, rel=1e-3)           # C1 ...
        jump = abs(curve(knot + d) - curve(knot - d))
        assert jump == pytest.approx(2 * d * right, rel=1e-3)   # ... and C0: no jump
    for strain in (e0, 2 * e0, 0.01, 0.04):
        lm = l - T * (1 + strain)
        assert float(material.regularized_tendon_force(l, lm)) == pytest.approx(
            float(material.tendon_force(l, lm)), rel=1e-12, abs=1e-14)
        assert float(material.regularized_residual(l, lm, 0.2, 0.5)) == pytest.approx(
            float(material.equilibrium_residual(l, lm, 0.2, 0.5)), rel=1e-12, abs=1e-14)
    # within the band the tension differs from fT by less than Fo fT(1 + e0)
    bound = material.max_iso_force * float(material.tendon_force_length(1 + e0))
    for strain in np.linspace(0, e0, 11):
        lm = l - T * (1 + strain)
        assert abs(float(material.regularized_tendon_force(l, lm))
                   - float(material.tendon_force(l, lm))) <= bound
    for strain in (-0.1, -1e-6, 0.0):
        assert float(material.regularized_tendon_force(l, l - T * (1 + strain))) == 0


@settings(max_examples=30, deadline=None)
@given(l=st.floats(0.05, 0.5), vm=st.floats(-1, 1))
def test_slack_root_is_zero_muscle_length_when_l_is_below_T(l, vm):
    """ArtiSynth returns lm = 0 when l <= T; the regularized residual's root
    for a muscle that carries no force is lm = max(l - T, 0) = 0."""
    material = demo_material()
    assert float(material.regularized_residual(l, 0.0, 0.0, 0.0)) == pytest.approx(0, abs=1e-15)
    residual = float(material.regularized_residual(l, 0.01, 0.0, 0.0))
    assert residual > 0     # longer than the root: positive, as everywhere above it


@settings(max_examples=25, deadline=None)
@given(strain=st.floats(-0.05, 0.05), vm=st.floats(-2, 2), a=st.floats(0, 1),
       damping=st.sampled_from([0.0, 0.1]))
def test_regularized_residual_derivatives_match_finite_differences(strain, vm, a, damping):
    material = demo_material(fibre_damping=damping)
    l = 1.1
    lm = l - T * (1 + strain)
    e0 = material.slack_transition_strain
    if min(abs(strain), abs(strain - e0)) < 1e-6:
        return    # at a knot the one-sided second derivatives differ
    x, v = ca.SX.sym("lm"), ca.SX.sym("vm")
    residual = material.regularized_residual(l, x, v, a)
    gradient = ca.Function("g", [x, v], [ca.jacobian(residual, ca.vertcat(x, v))])
    value = ca.Function("r", [x, v], [residual])
    # inside the slack transition (strains 0 to e0 = 1e-4, i.e. T e0 = 5e-5 m of
    # muscle length) the curvature is large (d2r/dlm2 about 1e4, the third
    # derivative about 1e9): the central difference needs a step far below T e0
    d = 1e-8
    fd_lm = (float(value(lm + d, vm)) - float(value(lm - d, vm))) / (2 * d)
    fd_vm = (float(value(lm, vm + d)) - float(value(lm, vm - d))) / (2 * d)
    ad = np.array(gradient(lm, vm)).reshape(-1)
    assert ad[0] == pytest.approx(fd_lm, rel=1e-5, abs=1e-6)
    assert ad[1] == pytest.approx(fd_vm, rel=1e-5, abs=1e-6)


def test_symbolic_properties_give_the_numeric_values():
    material = demo_material()
    symbolic = demo_material()
    symbolic.tendon_slack_length = ca.SX.sym("T")
    symbolic.slack_transition_strain = ca.SX.sym("e0")
    l, lm = ca.SX.sym("l"), ca.SX.sym("lm")
    f = ca.Function("f", [l, lm, symbolic.tendon_slack_length, symbolic.slack_transition_strain],
                    [symbolic.regularized_residual(l, lm, 0.0, 0.3),
                     symbolic.regularized_tendon_force(l, lm)])
    for strain in (-0.01, 0.5e-4, 0.02):
        lm_value = 1.0 - T * (1 + strain)
        residual, force = f(1.0, lm_value, T, 1e-4)
        assert float(residual) == pytest.approx(
            material.regularized_residual(1.0, lm_value, 0.0, 0.3), rel=1e-13, abs=1e-15)
        assert float(force) == pytest.approx(material.regularized_tendon_force(1.0, lm_value),
                                             rel=1e-13, abs=1e-15)


def test_transition_strain_range():
    material = demo_material()
    for bad in (-1e-4, 0.2, math.nan):
        with pytest.raises(ValueError, match="slack_transition_strain"):
            material.slack_transition_strain = bad
    assert material.slack_transition_strain == 1e-4


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(["millard", "thelen"]), l=st.floats(0.3, 1.6),
       fraction=st.floats(0.0, 1.0), vm=st.floats(-5, 5))
def test_unexcited_muscle_row_is_non_singular_in_every_state(name, l, fraction, vm):
    """Excitation 0, fibre damping 0: dR/dlm >= 2/3 k / T for any total length,
    muscle length in [0, l] and muscle velocity (G's own derivative is 0
    wherever the tendon is slack and the fibre shorter than optimal)."""
    material = CURVES[name]()
    e0 = material.slack_transition_strain
    k = float(material.tendon_force_length(1 + e0)) / e0
    regularized, _ = muscle_row_jacobian(material)(l, fraction * l, vm, 0.0)
    assert float(regularized) >= 0.66 * k / T


@pytest.mark.parametrize("strain", [-0.02, 0.0, 0.3e-4, 0.7e-4, 0.01])
def test_equilibrium_pair_is_the_two_laws(strain):
    """What the DAE uses (one evaluation) equals the two public laws, on numbers
    and on symbols."""
    material = demo_material(fibre_damping=0.05)
    l = 1.05
    lm = l - T * (1 + strain)
    residual, tension = material.regularized_equilibrium(l, lm, -0.3, 0.4)
    assert residual == material.regularized_residual(l, lm, -0.3, 0.4)
    assert tension == material.regularized_tendon_force(l, lm)
    x = ca.SX.sym("lm")
    pair = ca.Function("pair", [x], list(material.regularized_equilibrium(l, x, -0.3, 0.4)))
    assert [float(v) for v in pair(lm)] == pytest.approx([residual, tension], rel=1e-14,
                                                         abs=1e-16)
