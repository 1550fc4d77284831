"""Jointed bodies: each joint type and chains against independently derived equations."""

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from symmuscle.model import CoordinateLimitForce, MechModel, RigidBody, rotation_matrix
from symmuscle.model.actuators import CoordinateActuator
from symmuscle.model.joints import (FreeJoint, HingeJoint, PlanarJoint, SliderJoint, SolidJoint,
                                    SphericalJoint, UniversalJoint)
from symmuscle.simulation import simulate

G = 9.81


def _residual(dae, x, xdot, u=None, t=0.0):
    u = dae.read_inputs() if u is None else u
    residual = dae.residual_function()
    return np.asarray(residual(xdot, x, np.zeros(0), u, dae.read_parameters(), t)).ravel()


def _speed_rows(dae, residual, coordinates):
    return np.array([residual[dae.states.slice(c, "speed")][0] for c in coordinates])


def _coordinate_state(dae, values, speeds, names):
    x = np.zeros(dae.states.size)
    for name, q, u in zip(names, values, speeds):
        x[dae.states.slice(name, "value")] = q
        x[dae.states.slice(name, "speed")] = u
    return x


def _coordinate_rates(dae, speeds, accelerations, names):
    return _coordinate_state(dae, speeds, accelerations, names)


# -- double pendulum ------------------------------------------------------------------
DP = dict(m1=1.3, m2=0.8, c1=0.4, c2=0.35, l1=1.0, I1=0.11, I2=0.07)


def double_pendulum():
    """Two bodies on hinges about z, gravity -y; angles from the hanging pose,
    the second relative to the first."""
    p = DP
    model = MechModel("dp")
    model.set_gravity(0, -G, 0)
    b1 = model.add_rigid_body(RigidBody("b1", p["m1"], (0.2, 0.3, p["I1"])))
    b2 = model.add_rigid_body(RigidBody("b2", p["m2"], (0.2, 0.3, p["I2"])))
    model.add_joint(HingeJoint("shoulder", None, b1, location_in_child=(0, p["c1"], 0)))
    model.add_joint(HingeJoint("elbow", b1, b2, location_in_parent=(0, p["c1"] - p["l1"], 0),
                               location_in_child=(0, p["c2"], 0)))
    return model


def double_pendulum_lagrange(q, u, a):
    """Inverse dynamics by hand from the Lagrangian (mass matrix, Coriolis, gravity)."""
    m1, m2, c1, c2, l1, I1, I2 = (DP[k] for k in ("m1", "m2", "c1", "c2", "l1", "I1", "I2"))
    t1, t2 = q
    d1, d2 = u
    M11 = I1 + I2 + m1 * c1 ** 2 + m2 * (l1 ** 2 + c2 ** 2 + 2 * l1 * c2 * math.cos(t2))
    M12 = I2 + m2 * (c2 ** 2 + l1 * c2 * math.cos(t2))
    M22 = I2 + m2 * c2 ** 2
    h = m2 * l1 * c2 * math.sin(t2)
    g1 = m1 * G * c1 * math.sin(t1) + m2 * G * (l1 * math.sin(t1) + c2 * math.sin(t1 + t2))
    g2 = m2 * G * c2 * math.sin(t1 + t2)
    M = np.array([[M11, M12], [M12, M22]])
    bias = np.array([-h * (2 * d1 * d2 + d2 ** 2) + g1, h * d1 ** 2 + g2])
    return M @ np.asarray(a) + bias, M, bias


NAMES = ("shoulder_theta", "elbow_theta")


def test_double_pendulum_residual_is_the_hand_derived_inverse_dynamics():
    dae = double_pendulum().dae()
    assert dae.state_names == ["shoulder_theta.value", "shoulder_theta.speed",
                               "elbow_theta.value", "elbow_theta.speed"]
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, u, a = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2), rng.uniform(-9, 9, 2)
        residual = _residual(dae, _coordinate_state(dae, q, u, NAMES),
                             _coordinate_rates(dae, u, a, NAMES))
        expected, _, _ = double_pendulum_lagrange(q, u, a)
        np.testing.assert_allclose(_speed_rows(dae, residual, NAMES), expected, rtol=1e-12,
                                   atol=1e-12)
        # the kinematic rows are qdot - u
        np.testing.assert_allclose(
            [residual[dae.states.slice(n, "value")][0] for n in NAMES], 0, atol=1e-15)


def test_double_pendulum_simulation_follows_the_lagrange_ode():
    model = double_pendulum()
    model.coordinate("shoulder_theta").set_default_value(1.2)
    model.coordinate("elbow_theta").set_default_value(-0.4)
    model.coordinate("elbow_theta").set_default_speed(1.5)

    def ode(_, y):
        _, M, bias = double_pendulum_lagrange(y[:2], y[2:], np.zeros(2))
        return np.concatenate([y[2:], np.linalg.solve(M, -bias)])

    reference = solve_ivp(ode, (0, 1.0), [1.2, -0.4, 0, 1.5], rtol=1e-12, atol=1e-12,
                          dense_output=True)
    result = simulate(model, 1.0, h=0.005, integrator="radau_iia")
    expected = reference.sol(result.t)
    np.testing.assert_allclose(result["shoulder_theta.value"], expected[0], atol=1e-8)
    np.testing.assert_allclose(result["elbow_theta.value"], expected[1], atol=1e-8)
    np.testing.assert_allclose(result["elbow_theta.speed"], expected[3], atol=1e-7)
    # the final state is written back into the coordinates
    assert model.coordinate("elbow_theta").get_value() == pytest.approx(expected[1][-1],
                                                                         abs=1e-8)


# -- single joints ---------------------------------------------------------------------
def _axis_frame(axis):
    """A rotation whose z column is the unit vector ``axis``."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def test_pendulum_on_an_offset_tilted_hinge():
    # axis through (0.3, 0.2, 1) tilted by beta from the horizontal x axis towards z;
    # centre of mass at distance d from the axis:
    # (I_nn + m d^2) theta'' + m g cos(beta) d sin(theta) = 0
    beta, d, m = 0.5, 0.25, 2.0
    inertia = np.array([[0.05, 0.01, 0.0], [0.01, 0.07, 0.02], [0.0, 0.02, 0.09]])
    R_F = _axis_frame([math.cos(beta), 0.0, math.sin(beta)])
    model = MechModel("hinge")
    model.set_gravity(0, 0, -G)
    body = model.add_rigid_body(RigidBody("body", m, np.eye(3)))
    # body frame axes = joint frame axes; body inertia given in those axes
    body.set_inertia(m, inertia)
    # centre of mass below the axis at theta = 0: along -(z_world projected) in F's x-y plane
    down = R_F.T @ np.array([0, 0, -1.0])
    down[2] = 0
    offset = d * down / np.linalg.norm(down)
    model.add_joint(HingeJoint("pin", None, body, location_in_parent=(0.3, 0.2, 1.0),
                               orientation_in_parent=R_F, location_in_child=-offset))
    dae = model.dae()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, u, a = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-5, 5)
        residual = _residual(dae, np.array([q, u]), np.array([u, a]))
        expected = (inertia[2, 2] + m * d ** 2) * a + m * G * math.cos(beta) * d * math.sin(q)
        assert residual[1] == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # the axis stays fixed: the point of the body on the axis does not move
    outputs = dae.evaluate_outputs(np.array([0.7, 1.3]))
    R = outputs["body.rotation"].reshape(3, 3)
    on_axis = outputs["body.position"] + R @ (-offset)
    np.testing.assert_allclose(on_axis, [0.3, 0.2, 1.0], atol=1e-14)
    assert np.allclose(outputs["body.angular_velocity"], 1.3 * R_F[:, 2], atol=1e-14)


def test_mass_on_a_tilted_slider_under_gravity_falls_with_g_sin_beta():
    beta, m = 0.4, 3.0
    R_F = _axis_frame([math.cos(beta), 0.0, math.sin(beta)])
    model = MechModel("slider")
    model.set_gravity(0, 0, -G)
    body = model.add_rigid_body(RigidBody("block", m, (0.1, 0.2, 0.3)))
    joint = model.add_joint(SliderJoint("rail", None, body, orientation_in_parent=R_F))
    joint.coordinates[0].set_default_value(0.5)
    joint.coordinates[0].set_default_speed(2.0)
    result = simulate(model, 1.0, h=0.05, integrator="radau_iia")
    t = result.t
    # Radau IIA is exact for this quadratic motion
    np.testing.assert_allclose(result["rail_z.value"],
                               0.5 + 2.0 * t - 0.5 * G * math.sin(beta) * t ** 2, atol=1e-11)
    np.testing.assert_allclose(result["block.position"][:, 1], 0.0, atol=1e-12)


def test_planar_joint_is_a_free_body_in_a_plane():
    # no gravity in the plane: translation and rotation are uncoupled and uniform
    model = MechModel("planar")
    model.set_gravity(0, 0, -G)           # normal to the joint plane: no effect on motion
    body = model.add_rigid_body(RigidBody("puck", 2.0, (0.1, 0.2, 0.3)))
    joint = model.add_joint(PlanarJoint("table", None, body, location_in_child=(0.1, 0, 0)))
    x, y, theta = joint.coordinates
    x.set_default_speed(0.5)
    theta.set_default_speed(2.0)
    # the joint frame origin is 0.1 off the centre of mass: the rotation swings the centre
    # of mass, and the coordinates are coupled through the offset
    dae = model.dae()
    rng = np.random.default_rng(3)
    names = [c.name for c in joint.coordinates]
    for _ in range(5):
        q, u, a = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        r = _speed_rows(dae, _residual(dae, _coordinate_state(dae, q, u, names),
                                       _coordinate_rates(dae, u, a, names)), names)
        # centre of mass c = (x, y) - 0.1 (cos th, sin th): hand-derived equations
        c, s = math.cos(q[2]), math.sin(q[2])
        acc = np.array([a[0] + 0.1 * (s * a[2] + c * u[2] ** 2),
                        a[1] + 0.1 * (-c * a[2] + s * u[2] ** 2)])
        fx, fy = 2.0 * acc
        torque = 0.3 * a[2] + (-0.1 * c) * fy - (-0.1 * s) * fx
        np.testing.assert_allclose(r, [fx, fy, torque], rtol=1e-12, atol=1e-12)


def test_spinning_top_on_a_ball_joint_precesses_steadily():
    # symmetric top, tip fixed at the origin, centre of mass at distance d along its axis;
    # steady precession at tilt theta: m g d = phidot (I3 omega3 - I1' phidot cos theta)
    m, d, I1, I3 = 1.0, 0.1, 0.004, 0.006
    theta, omega3 = 0.5, 60.0
    I1_tip = I1 + m * d ** 2
    a_, b_, c_ = I1_tip * math.cos(theta), -I3 * omega3, m * G * d
    phidot = (-b_ - math.sqrt(b_ ** 2 - 4 * a_ * c_)) / (2 * a_)       # slow precession
    model = MechModel("top")
    model.set_gravity(0, 0, -G)
    body = model.add_rigid_body(RigidBody("top", m, (I1, I1, I3)))
    joint = model.add_joint(SphericalJoint("tip", None, body, location_in_child=(0, 0, -d)))
    tilt = np.array([[1, 0, 0], [0, math.cos(theta), -math.sin(theta)],
                     [0, math.sin(theta), math.cos(theta)]])
    joint.set_orientation(tilt)
    # angular velocity = precession about world z + spin about the body axis; spin
    # rate psidot = omega3 - phidot cos(theta)
    omega_world = phidot * np.array([0, 0, 1.0]) + \
        (omega3 - phidot * math.cos(theta)) * tilt[:, 2]
    joint.set_angular_velocity(tilt.T @ omega_world)
    result = simulate(model, 1.0, h=0.002, integrator="radau_iia")
    rotation = result["top.rotation"].reshape(-1, 3, 3)
    axis = rotation[:, :, 2]
    np.testing.assert_allclose(axis[:, 2], math.cos(theta), atol=2e-7)
    azimuth = np.unwrap(np.arctan2(axis[:, 1], axis[:, 0]))
    np.testing.assert_allclose(azimuth - azimuth[0], phidot * result.t, atol=2e-6)
    energy = result["top.energy"]
    assert np.ptp(energy) <= 1e-9 * abs(energy[0])
    # the quaternion stays a unit quaternion
    q = result["tip.orientation"]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def test_solid_joint_welds_the_child_to_the_parent():
    model = MechModel("weld")
    model.set_gravity(0, -G, 0)
    b1 = model.add_rigid_body(RigidBody("b1", 1.0, (0.1, 0.1, 0.1)))
    b2 = model.add_rigid_body(RigidBody("b2", 2.0, (0.1, 0.1, 0.1)))
    model.add_joint(HingeJoint("pin", None, b1, location_in_child=(0, 0.5, 0)))
    model.add_joint(SolidJoint("weld", b1, b2, location_in_parent=(0, -0.5, 0),
                               location_in_child=(0, 0.5, 0)))
    dae = model.dae()
    assert dae.state_names == ["pin_theta.value", "pin_theta.speed"]
    # one rigid pendulum, centres of mass 0.5 and 1.5 below the pin
    q, u, a = 0.3, 0.0, 1.7
    residual = _residual(dae, np.array([q, u]), np.array([u, a]))
    inertia = 0.1 + 1.0 * 0.5 ** 2 + 0.1 + 2.0 * 1.5 ** 2
    assert residual[1] == pytest.approx(inertia * a + (1.0 * 0.5 + 2.0 * 1.5) * G * math.sin(q),
                                        rel=1e-12)


# -- a 3-D chain against Lagrange's equations derived in the test ----------------------------
def _chain_model():
    model = MechModel("chain")
    model.set_gravity(0, 0, -G)
    bodies = [model.add_rigid_body(RigidBody(f"link{i}", 1.0 + 0.3 * i,
                                             (0.02 + 0.01 * i, 0.03, 0.015)))
              for i in range(3)]
    model.add_joint(UniversalJoint("j0", None, bodies[0], location_in_child=(0, 0, 0.2)))
    model.add_joint(HingeJoint("j1", bodies[0], bodies[1], location_in_parent=(0, 0, -0.2),
                               orientation_in_parent=_axis_frame([1.0, 0.3, 0.0]),
                               location_in_child=(0, 0, 0.25),
                               orientation_in_child=_axis_frame([1.0, 0.3, 0.0])))
    model.add_joint(UniversalJoint("j2", bodies[1], bodies[2], location_in_parent=(0, 0, -0.25),
                                   location_in_child=(0.05, 0, 0.15)))
    return model, bodies


def _chain_lagrange(model, bodies):
    """Inverse dynamics from L = T - V by AD, with forward kinematics written here."""
    names = [c.name for c in model.coordinates()]
    q, qd, qdd = (ca.SX.sym(s, len(names)) for s in ("q", "qd", "qdd"))

    def Rz(a):
        return ca.vertcat(ca.horzcat(ca.cos(a), -ca.sin(a), 0), ca.horzcat(ca.sin(a), ca.cos(a), 0),
                          ca.horzcat(0, 0, 1))

    def Ry(a):
        return ca.vertcat(ca.horzcat(ca.cos(a), 0, ca.sin(a)), ca.horzcat(0, 1, 0),
                          ca.horzcat(-ca.sin(a), 0, ca.cos(a)))

    A = ca.DM(_axis_frame([1.0, 0.3, 0.0]))
    R0 = ca.mtimes(Rz(q[0]), Ry(q[1]))
    p0 = -ca.mtimes(R0, ca.DM([0, 0, 0.2]))
    R1 = ca.mtimes(ca.mtimes(ca.mtimes(R0, A), Rz(q[2])), A.T)
    p1 = p0 + ca.mtimes(R0, ca.DM([0, 0, -0.2])) - ca.mtimes(R1, ca.DM([0, 0, 0.25]))
    R2 = ca.mtimes(ca.mtimes(R1, Rz(q[3])), Ry(q[4]))
    p2 = p1 + ca.mtimes(R1, ca.DM([0, 0, -0.25])) - ca.mtimes(R2, ca.DM([0.05, 0, 0.15]))
    T, V = 0, 0
    for body, p, R in zip(bodies, (p0, p1, p2), (R0, R1, R2)):
        v = ca.mtimes(ca.jacobian(p, q), qd)
        Rdot = ca.reshape(ca.mtimes(ca.jacobian(ca.reshape(R, 9, 1), q), qd), 3, 3)
        W = ca.mtimes(R.T, Rdot)
        w = ca.vertcat(W[2, 1], W[0, 2], W[1, 0])
        T += 0.5 * body.mass * ca.dot(v, v) + 0.5 * ca.dot(w, ca.mtimes(ca.DM(body.inertia), w))
        V += body.mass * G * p[2]
    L = T - V
    dL_dqd = ca.gradient(L, qd)
    lhs = ca.mtimes(ca.jacobian(dL_dqd, qd), qdd) + ca.mtimes(ca.jacobian(dL_dqd, q), qd) \
        - ca.gradient(L, q)
    return ca.Function("lagrange", [q, qd, qdd], [lhs, T + V]), names


def test_3d_chain_residual_matches_lagrange_equations():
    model, bodies = _chain_model()
    lagrange, names = _chain_lagrange(model, bodies)
    dae = model.dae()
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, u, a = rng.uniform(-2, 2, 5), rng.uniform(-3, 3, 5), rng.uniform(-5, 5, 5)
        x = _coordinate_state(dae, q, u, names)
        residual = _residual(dae, x, _coordinate_rates(dae, u, a, names))
        expected, energy = lagrange(q, u, a)
        np.testing.assert_allclose(_speed_rows(dae, residual, names),
                                   np.asarray(expected).ravel(), rtol=1e-10, atol=1e-10)
        assert dae.evaluate_outputs(x)["chain.energy"] == pytest.approx(float(energy),
                                                                          rel=1e-13)


def test_undamped_3d_chain_conserves_energy_with_radau():
    model, bodies = _chain_model()
    for c, value, speed in zip(model.coordinates(), (0.6, -0.3, 0.8, 0.4, -0.5),
                               (0.5, 0.0, -1.0, 0.7, 0.2)):
        c.set_default_value(value)
        c.set_default_speed(speed)
    result = simulate(model, 5.0, h=0.004, integrator="radau_iia")
    energy = result["chain.energy"]
    drift = np.max(np.abs(energy - energy[0]))
    assert drift <= 1e-9 * abs(energy[0]), drift


# -- locked and prescribed coordinates, actuators, errors ------------------------------------
def test_locked_and_prescribed_coordinates_have_no_state():
    model = double_pendulum()
    shoulder, elbow = model.coordinates()
    shoulder.set_value(0.3)
    shoulder.set_locked(True)
    elbow.set_prescribed_motion(lambda t: 0.5 * ca.sin(2 * t))
    dae = model.dae()
    assert dae.state_names == []
    t = 0.4
    outputs = dae.evaluate_outputs(np.zeros(0), t=t)
    q = [0.3, 0.5 * math.sin(2 * t)]
    u = [0.0, math.cos(2 * t)]
    a = [0.0, -2 * math.sin(2 * t)]
    expected, _, _ = double_pendulum_lagrange(q, u, a)
    assert outputs["elbow_theta.value"] == pytest.approx(q[1], rel=1e-14)
    assert outputs["elbow_theta.speed"] == pytest.approx(u[1], rel=1e-14)
    # the generalized forces that hold the lock and drive the motion
    assert list(dae.constraint_forces) == ["shoulder_theta.constraint_force",
                                          "elbow_theta.constraint_force"]
    forces = np.asarray(dae.constraint_force_function()([], [], [], [], dae.p0, t)).ravel()
    np.testing.assert_allclose(forces, expected, rtol=1e-12)


def test_constraint_force_of_a_locked_shoulder_under_a_swinging_elbow():
    model = double_pendulum()
    shoulder, elbow = model.coordinates()
    shoulder.set_value(0.3)
    shoulder.set_locked(True)
    dae = model.dae()
    assert dae.state_names == ["elbow_theta.value", "elbow_theta.speed"]
    q, u, a = [0.3, -0.7], [0.0, 1.1], [0.0, 2.5]
    expected, _, _ = double_pendulum_lagrange(q, u, a)
    residual = _residual(dae, np.array([q[1], u[1]]), np.array([u[1], a[1]]))
    assert residual[1] == pytest.approx(expected[1], rel=1e-12)
    force = dae.constraint_force_function()([u[1], a[1]], [q[1], u[1]], [], [], dae.p0, 0.0)
    assert float(force) == pytest.approx(expected[0], rel=1e-12)


def test_coordinate_actuator_holds_the_pendulum_against_gravity():
    model = double_pendulum()
    shoulder, elbow = model.coordinates()
    actuators = [model.add_actuator(CoordinateActuator(c, 50.0, name=f"tau_{c.name}"))
                 for c in (shoulder, elbow)]
    dae = model.dae()
    assert dae.input_names == ["tau_shoulder_theta.control", "tau_elbow_theta.control"]
    assert dae.input_bounds["tau_elbow_theta.control"] == (-1.0, 1.0)
    q = np.array([0.4, 0.3])
    _, _, gravity = double_pendulum_lagrange(q, [0, 0], [0, 0])
    controls = gravity / 50.0
    for actuator, control in zip(actuators, controls):
        actuator.set_control(control)
    for c, value in zip((shoulder, elbow), q):
        c.set_default_value(value)
    result = simulate(model, 0.5, h=0.01)
    np.testing.assert_allclose(result["elbow_theta.value"], 0.3, atol=1e-12)
    np.testing.assert_allclose(result["tau_elbow_theta.force"], gravity[1], rtol=1e-14)


def test_closed_kinematic_loops_are_rejected():
    model = double_pendulum()
    b1, b2 = model.rigid_bodies()
    model.add_joint(HingeJoint("loop", None, b2))
    with pytest.raises(ValueError, match="closed kinematic loop"):
        model.dae()
    model = MechModel("cycle")
    b1 = model.add_rigid_body(RigidBody("b1"))
    b2 = model.add_rigid_body(RigidBody("b2"))
    model.add_joint(HingeJoint("a", b1, b2))
    model.add_joint(HingeJoint("b", b2, b1))
    with pytest.raises(ValueError, match="closed kinematic loop"):
        model.dae()


def test_bad_joint_input_names_the_parameter():
    body = RigidBody("b")
    with pytest.raises(ValueError, match="child must be a RigidBody"):
        HingeJoint("h", None, None)
    with pytest.raises(ValueError, match="location_in_parent"):
        HingeJoint("h", None, body, location_in_parent=(0, 1))
    with pytest.raises(ValueError, match="has 2 coordinates"):
        UniversalJoint("u", None, body, coordinates=["a"])
    model = double_pendulum()
    with pytest.raises(ValueError, match="names must be unique"):
        model.add_joint(HingeJoint("other", None, RigidBody("b3"), coordinates=["elbow_theta"]))


# -- coordinate limit forces ------------------------------------------------------------------
def _limited_pendulum(stiffness=50.0, damping=0.0):
    model = MechModel("limited")
    model.set_gravity(0, -G, 0)
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.02, 0.001, 0.02)))
    joint = model.add_joint(HingeJoint("pin", None, rod, location_in_child=(0, 0.25, 0)))
    theta = joint.coordinates[0]
    theta.set_range((-0.3, 0.4))
    model.add_force_effector(CoordinateLimitForce(theta, stiffness, damping, 0.05,
                                                  name="stop"))
    return model, theta


def test_limit_force_is_the_smooth_spring_past_each_limit():
    model, _ = _limited_pendulum(stiffness=50.0, damping=3.0)
    dae = model.dae()
    for q, u, expected_spring in ((0.0, 1.0, 0.0), (0.42, 0.0, -50 * 0.02 ** 2 / 0.1),
                                  (0.5, 2.0, -50 * (0.1 - 0.025)),
                                  (-0.4, -1.0, 50 * (0.1 - 0.025))):
        out = dae.evaluate_outputs(np.array([q, u]))
        d = q - 0.4 if q > 0 else -0.3 - q
        x = min(max(d / 0.05, 0.0), 1.0)
        damping = -3.0 * x * x * (3 - 2 * x) * u
        assert out["stop.force"] == pytest.approx(expected_spring + damping, rel=1e-13,
                                                  abs=1e-15)
        # the residual gets the force on the coordinate's speed row
        residual = _residual(dae, np.array([q, u]), np.array([u, 0.0]))
        gravity = 1.0 * G * 0.25 * math.sin(q)
        assert residual[1] == pytest.approx(gravity - out["stop.force"], rel=1e-12)


def test_limit_stops_a_pendulum_and_conserves_energy_without_damping():
    model, theta = _limited_pendulum()
    theta.set_default_speed(3.0)          # hits the upper limit
    result = simulate(model, 1.0, h=0.001, integrator="radau_iia")
    angle = result["pin_theta.value"]
    assert 0.45 < np.max(angle) < 0.7     # past the limit, into the spring, and back
    energy = result["limited.energy"]
    # the spring is C1: its stiffness jumps at the limit and at the end of the
    # transition, where Radau IIA loses order (measured drift 2.3e-8 of |E|)
    assert np.ptp(energy) <= 1e-7 * np.max(np.abs(energy))


def test_damped_limit_dissipates():
    model, theta = _limited_pendulum(damping=5.0)
    theta.set_default_speed(3.0)
    result = simulate(model, 1.0, h=0.001, integrator="radau_iia")
    energy = result["limited.energy"]
    assert energy[-1] < energy[0] - 0.1
    with pytest.raises(ValueError, match="transition must be in"):
        CoordinateLimitForce(theta, 1.0, transition=0.0)


# -- joint reactions ---------------------------------------------------------------------------
def _reactions(dae, x, xdot, u=None):
    u = dae.read_inputs() if u is None else u
    values = np.asarray(dae.joint_reaction_function()(xdot, x, [], u, dae.p0, 0.0)).ravel()
    return {name: values[3 * k:3 * k + 3] for k, name in enumerate(list(dae.joint_reactions))}


def test_joint_reactions_of_a_swinging_double_pendulum():
    model = double_pendulum()
    dae = model.dae(joint_reactions=True)
    assert list(dae.joint_reactions) == ["shoulder.reaction_torque", "shoulder.reaction_force",
                                        "elbow.reaction_torque", "elbow.reaction_force"]
    m1, m2, c1, c2, l1, I2 = (DP[k] for k in ("m1", "m2", "c1", "c2", "l1", "I2"))
    # hanging at rest: each joint carries the weight below it
    r = _reactions(dae, np.zeros(4), np.zeros(4))
    np.testing.assert_allclose(r["shoulder.reaction_force"], [0, (m1 + m2) * G, 0], atol=1e-12)
    np.testing.assert_allclose(r["elbow.reaction_force"], [0, m2 * G, 0], atol=1e-12)
    np.testing.assert_allclose(r["shoulder.reaction_torque"], 0, atol=1e-12)
    # swinging: Newton-Euler of the lower rod, by hand
    q, u, a = np.array([0.7, -0.4]), np.array([1.2, -0.8]), np.array([0.5, 2.0])
    x, xdot = _coordinate_state(dae, q, u, NAMES), _coordinate_rates(dae, u, a, NAMES)
    r = _reactions(dae, x, xdot)
    t12, w12, al12 = q.sum(), u.sum(), a.sum()

    def accel(length, angle, rate, acc):
        # second derivative of length * (sin(angle), -cos(angle))
        return length * np.array([math.cos(angle) * acc - math.sin(angle) * rate ** 2,
                                  math.sin(angle) * acc + math.cos(angle) * rate ** 2])

    a2 = accel(l1, q[0], u[0], a[0]) + accel(c2, t12, w12, al12)
    force_world = m2 * (a2 - np.array([0, -G]))
    R2 = np.array([[math.cos(t12), -math.sin(t12)], [math.sin(t12), math.cos(t12)]])
    np.testing.assert_allclose(r["elbow.reaction_force"][:2], R2.T @ force_world, rtol=1e-12)
    assert r["elbow.reaction_force"][2] == pytest.approx(0, abs=1e-12)
    # about the elbow (M's origin): I2 alpha + (centre of mass - elbow) x (m2 a2 - m2 g)
    arm = c2 * np.array([math.sin(t12), -math.cos(t12)])
    torque = I2 * al12 + arm[0] * force_world[1] - arm[1] * force_world[0]
    np.testing.assert_allclose(r["elbow.reaction_torque"], [0, 0, torque], rtol=1e-12,
                               atol=1e-12)
    # along the hinge it is the generalized force the elbow row needs
    expected, _, _ = double_pendulum_lagrange(q, u, a)
    assert torque == pytest.approx(expected[1], rel=1e-12)
    # without joint_reactions the residual is the same
    plain = model.dae()
    np.testing.assert_allclose(_residual(plain, x, xdot), _residual(dae, x, xdot), rtol=1e-14)


def test_free_joint_moves_like_a_free_body():
    inertia = np.array([[0.3, 0.02, 0.0], [0.02, 0.2, 0.01], [0.0, 0.01, 0.1]])
    q0 = np.array([0.9, 0.2, -0.3, 0.25])
    q0 /= np.linalg.norm(q0)
    velocity, omega_body = np.array([0.5, -0.2, 3.0]), np.array([2.0, -1.0, 4.0])

    free = MechModel("free")
    free.set_gravity(0, 0, -G)
    body = free.add_rigid_body(RigidBody("box", 2.0, inertia))
    body.set_pose((0.1, 0.2, 0.3), q0)
    R0 = body.get_rotation()
    body.set_velocity(velocity, R0 @ omega_body)

    jointed = MechModel("jointed")
    jointed.set_gravity(0, 0, -G)
    box = jointed.add_rigid_body(RigidBody("box", 2.0, inertia))
    joint = jointed.add_joint(FreeJoint("float", None, box))
    for c, value, speed in zip(joint.coordinates, (0.1, 0.2, 0.3), velocity):
        c.set_default_value(value)
        c.set_default_speed(speed)
    joint.set_orientation(q0)
    joint.set_angular_velocity(omega_body)

    a = simulate(free, 1.0, h=0.005, integrator="radau_iia")
    b = simulate(jointed, 1.0, h=0.005, integrator="radau_iia")
    np.testing.assert_allclose(b["box.position"], a["box.position"], atol=1e-10)
    for k in (0, 100, 200):
        np.testing.assert_allclose(b["box.rotation"][k].reshape(3, 3),
                                   rotation_matrix(a["box.orientation"][k]), atol=1e-9)
    np.testing.assert_allclose(b["box.angular_velocity"], a["box.angular_velocity"], atol=1e-8)
    assert np.ptp(b["jointed.energy"]) <= 1e-9 * np.max(np.abs(b["jointed.energy"]))
