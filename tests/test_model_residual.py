"""The model residual F(xdot, x, z, u, p, t) = 0 and its outputs."""

import math

import numpy as np
import pytest

from symmuscle.dae import ImplicitDAE
from symmuscle.demos import (build_equilibrium_muscle_demo, build_rigid_body_spring,
                             build_simple_muscle)
from symmuscle.materials import LinearAxialMaterial, SimpleAxialMuscle
from symmuscle.model import AxialSpring, FrameMarker, MechModel, Muscle, Particle, RigidBody


def _rows(dae, residual, owner, field):
    return np.asarray(residual).reshape(-1)[dae.states.slice(owner, field)]


def _evaluate(dae, xdot=None, u=None, t=0.0):
    x = dae.x0
    xdot = np.zeros_like(x) if xdot is None else xdot
    u = dae.read_inputs() if u is None else u
    return dae.residual_function()(xdot, x, np.zeros(0), u, dae.read_parameters(), t)


def _two_particles(material, spring_class=AxialSpring, positions=((0, 0, 0), (1, 0, 0)),
                   velocities=((0, 0, 0), (0, 0, 0)), rest_length=0.0):
    mech = MechModel("mech")
    mech.set_gravity(0, 0, 0)
    p0 = mech.add_particle(Particle("p0", 1.0, *positions[0]))
    p1 = mech.add_particle(Particle("p1", 2.0, *positions[1]))
    p0.set_velocity(velocities[0])
    p1.set_velocity(velocities[1])
    spring = spring_class("s", rest_length)
    spring.set_material(material)
    mech.attach_axial_spring(p0, p1, spring)
    return mech, spring


def test_force_sign_convention_on_the_points():
    # F = k (l - l0) = 3 (2 - 0.5) = 4.5 along u = (p1 - p0)/|p1 - p0| = (0, 0.6, 0.8)
    mech, _ = _two_particles(LinearAxialMaterial(3, 0), positions=((1, 0, 0), (1, 1.2, 1.6)),
                             rest_length=0.5)
    dae = mech.dae()
    residual = _evaluate(dae)
    u = np.array([0, 0.6, 0.8])
    # rows are m vdot - f, so with vdot = 0 they are -f
    np.testing.assert_allclose(_rows(dae, residual, "p0", "velocity"), -4.5 * u, atol=1e-14)
    np.testing.assert_allclose(_rows(dae, residual, "p1", "velocity"), 4.5 * u, atol=1e-14)
    assert dae.evaluate_outputs(dae.x0)["s.force"] == pytest.approx(4.5)


def test_length_rate_is_the_projected_relative_velocity():
    mech, _ = _two_particles(LinearAxialMaterial(0, 2),
                             positions=((0, 0, 0), (0, 3, 4)),
                             velocities=((1, 1, 0), (5, 2, 2)))
    dae = mech.dae()
    out = dae.evaluate_outputs(dae.x0)
    ldot = np.dot([0, 0.6, 0.8], [4, 1, 2])
    assert out["s.length"] == pytest.approx(5.0)
    assert out["s.length_rate"] == pytest.approx(ldot)
    assert out["s.force"] == pytest.approx(2 * ldot)  # damping only


def test_zero_length_gives_zero_force():
    mech, _ = _two_particles(SimpleAxialMuscle(5, 1, 10), Muscle,
                             positions=((0.3, 0, 0), (0.3, 0, 0)))
    mech.get("s").set_excitation(1.0)
    dae = mech.dae()
    residual = np.asarray(_evaluate(dae)).reshape(-1)
    assert np.all(np.isfinite(residual))
    np.testing.assert_array_equal(_rows(dae, residual, "p0", "velocity"), 0)
    assert dae.evaluate_outputs(dae.x0)["s.force"] == 0


def test_kinematic_rows_and_gravity():
    mech = MechModel()
    mech.add_particle(Particle("p", 2.0, 0, 0, 1)).set_velocity((1, 2, 3))
    dae = mech.dae()
    xdot = np.zeros(6)
    xdot[:3] = (1, 2, 3)
    xdot[3:] = (0, 0, -9.8)  # free fall is a solution
    np.testing.assert_allclose(np.asarray(_evaluate(dae, xdot)).reshape(-1), 0, atol=1e-14)
    out = dae.evaluate_outputs(dae.x0)
    assert out["mech.kinetic_energy"] == pytest.approx(14.0)
    assert out["mech.potential_energy"] == pytest.approx(2 * 9.8)


def test_demo_initial_tensions():
    dae = build_rigid_body_spring().dae()
    assert dae.evaluate_outputs(dae.x0)["spr.force"] == pytest.approx(10.0, rel=1e-14)
    for a in (0.0, 0.3, 1.0):
        dae = build_simple_muscle(a).dae()
        out = dae.evaluate_outputs(dae.x0)
        assert out["mus.force"] == pytest.approx(10.0 + 10 * a, rel=1e-14)
        np.testing.assert_allclose(out["mkr.position"], [0.5, 0, 0])


def test_marker_force_becomes_body_force_and_torque():
    # box of RigidBodySpring, tension 10 at marker (-0.25, 0, 0) pulling towards the origin
    mech = build_rigid_body_spring()
    mech.set_gravity(0, 0, 0)
    box = mech.rigid_body("box")
    c, s = math.cos(math.pi / 8), math.sin(math.pi / 8)
    box.set_orientation([c, 0, 0, s])  # 45 deg about z
    dae = mech.dae()
    residual = _evaluate(dae)
    out = dae.evaluate_outputs(dae.x0)
    marker = out["mkr.position"]
    f = -out["spr.force"] * marker / np.linalg.norm(marker)  # force on the marker
    np.testing.assert_allclose(_rows(dae, residual, "box", "velocity"), -f, atol=1e-13)
    arm = marker - box.get_position()
    torque_body = box.get_rotation().T @ np.cross(arm, f)
    np.testing.assert_allclose(_rows(dae, residual, "box", "angular_velocity"), -torque_body,
                               atol=1e-13)


def test_newton_euler_gyroscopic_term():
    mech = MechModel()
    mech.set_gravity(0, 0, 0)
    body = mech.add_rigid_body(RigidBody("b", 2.0, (1.0, 2.0, 3.0)))
    body.set_velocity((0, 0, 0), (1.0, 2.0, 3.0))  # identity pose: world = body frame
    dae = mech.dae()
    rows = _rows(dae, _evaluate(dae), "b", "angular_velocity")
    w, Jw = np.array([1.0, 2.0, 3.0]), np.array([1.0, 4.0, 9.0])
    np.testing.assert_allclose(rows, np.cross(w, Jw), atol=1e-14)
    # quaternion rate rows: qdot = q (x) (0, w) / 2 = (0, w/2) at q = 1
    np.testing.assert_allclose(_rows(dae, _evaluate(dae), "b", "orientation"),
                               -0.5 * np.array([0, 1, 2, 3]), atol=1e-14)


def test_equilibrium_muscle_layout_and_initial_state():
    dae = build_equilibrium_muscle_demo().dae()
    assert dae.state_names[-1] == "mus1.muscle_length"
    assert dae.input_names == ["mus0.excitation", "mus1.excitation"]
    assert dae.x0[-1] == pytest.approx(0.239253058397022, abs=1e-12)
    residual = np.asarray(_evaluate(dae)).reshape(-1)
    assert abs(residual[-1]) < 1e-9  # the zero-velocity equilibrium
    # the junction particle starts where muscle and tendon forces balance
    np.testing.assert_allclose(_rows(dae, residual, "pc0", "velocity"), 0, atol=1e-7)
    out = dae.evaluate_outputs(dae.x0)
    assert out["mus0.force_norm"] == pytest.approx(out["mus1.force_norm"], rel=1e-8)
    assert out["mus1.force_norm"] == pytest.approx(2.90573949912087, rel=1e-9)


def test_muscle_length_defaults_to_the_static_equilibrium():
    mech = build_equilibrium_muscle_demo()
    mech.get("mus1").set_muscle_length(None)
    assert mech.dae().x0[-1] == pytest.approx(0.239253058397022, abs=1e-12)


def test_prescribed_motion_enters_through_time():
    dae = build_equilibrium_muscle_demo().dae()
    at = {t: dae.evaluate_outputs(dae.x0, t=t) for t in (0.3, 1.2, 1.8)}
    assert at[0.3]["mus1.length"] == pytest.approx(1.05)
    assert at[1.2]["mus1.length"] == pytest.approx(1.05)
    assert at[1.8]["mus1.length"] == pytest.approx(0.75)
    np.testing.assert_allclose(at[0.3]["pr1.velocity"], [1, 0, 0])
    np.testing.assert_allclose(at[1.2]["pr1.velocity"], [-1, 0, 0])


def test_fixed_body_marker_is_a_parameter():
    mech = MechModel()
    ground = mech.add_rigid_body(RigidBody("ground"))
    ground.set_dynamic(False)
    ground.set_pose((0, 0, 1))
    marker = mech.add_frame_marker(FrameMarker("m"), ground, (0, 0, 0.5))
    p = mech.add_particle(Particle("p", 1.0, 0, 0, 0))
    mech.attach_axial_spring(marker, p, AxialSpring("s"))
    dae = mech.dae()
    assert "ground.position.z" in dae.parameter_names
    assert dae.evaluate_outputs(dae.x0)["s.length"] == pytest.approx(1.5)


def test_a_hand_written_dae_of_the_same_expressions_has_the_same_residual():
    dae = build_equilibrium_muscle_demo().dae()
    hand = ImplicitDAE(dae.x, dae.xdot, dae.residual, dae.z, dae.u, dae.p, dae.t,
                       state_names=dae.state_names, input_names=dae.input_names,
                       parameter_names=dae.parameter_names, p0=dae.p0)
    assert hand.states.names == dae.state_names and hand.x0.tolist() == [0.0] * dae.nx
    args = [np.ones(dae.states.size) * 0.1, dae.x0, np.zeros(0), dae.read_inputs(),
            dae.read_parameters(), 0.2]
    np.testing.assert_array_equal(np.asarray(hand.residual_function()(*args)),
                                  np.asarray(dae.residual_function()(*args)))
    np.testing.assert_array_equal(hand.read_parameters(), dae.read_parameters())
    with pytest.raises(ValueError, match="not built from a model"):
        hand.write_state(dae.x0)


def test_initial_internal_states_are_computed_when_x0_is_first_read(monkeypatch):
    """A model's DAE defers the equilibrium solves of its internal states to
    the first read of ``x0`` (a DAE evaluated along a prescribed motion never
    needs them); the value read is the eagerly computed one's."""
    import symmuscle.model.components as components

    calls = []
    original = components.initial_internal_states

    def counted(*args, **kwargs):
        calls.append(args[0].name)
        return original(*args, **kwargs)

    reference = build_equilibrium_muscle_demo().dae()
    expected = np.array(reference.x0)
    monkeypatch.setattr(components, "initial_internal_states", counted)
    dae = build_equilibrium_muscle_demo().dae()
    assert calls == []
    x0 = np.array(dae.x0)
    assert len(calls) >= 1
    assert np.array_equal(x0, expected)
    count = len(calls)
    dae.x0                                   # computed once
    assert len(calls) == count
    dae.x0 = np.zeros(dae.nx)                # a value set is kept as it is
    assert np.array_equal(dae.x0, np.zeros(dae.nx))
