"""CustomJoint (OpenSim's SpatialTransform) and CoordinateCoupler dynamics:
against a Lagrangian derived by hand, energy conservation, the equivalent
single-coordinate joint, moment arms along the constraint, and input errors."""

import math

import casadi as ca
import numpy as np
import pytest

from symmuscle.model import (Coordinate, CoordinateCoupler, CustomJoint, HingeJoint,
                             LinearFunction, MechModel, MultiPointSpring, MultiplierFunction,
                             PathPoint, RigidBody, SimmSpline, TransformAxis, opensim_joint)
from symmuscle.simulation import simulate

G = 9.81
SLIDE = SimmSpline([-1.0, 0.0, 0.8, 1.5], [0.05, 0.0, 0.12, 0.1])   # pivot x(q)
MASS, COM, IZZ = 1.7, np.array([0.0, -0.3, 0.0]), 0.05


def _rows(dae, x, xdot):
    r = np.asarray(dae.residual_function()(xdot, x, np.zeros(0), dae.read_inputs(),
                                dae.read_parameters(), 0.0)).ravel()
    return r


def _set(dae, vector, name, field, value):
    vector[dae.states.slice(name, field)] = value


def sliding_pendulum():
    """A body on a CustomJoint: rotation q about z and a pivot slide x = SLIDE(q)."""
    model = MechModel("sliding")
    model.set_gravity(0, -G, 0)
    body = model.add_rigid_body(RigidBody("bob", MASS, (0.02, 0.03, IZZ)))
    axes = [TransformAxis("q", (0, 0, 1)), TransformAxis(None, (1, 0, 0)),
            TransformAxis(None, (0, 1, 0)), TransformAxis("q", (1, 0, 0), SLIDE),
            TransformAxis(None, (0, 1, 0)), TransformAxis(None, (0, 0, 1))]
    model.add_joint(CustomJoint("pivot", None, body, axes, location_in_child=-COM))
    return model


def sliding_pendulum_lagrange(q, u, a):
    """ID by hand: p(q) = (s(q), 0) + R(q) c; M = m |p'|^2 + Izz, V = m g p_y."""
    c, s = math.cos(q), math.sin(q)
    dp = np.array([SLIDE.derivative(q) + (-s * COM[0] - c * COM[1]),
                   c * COM[0] - s * COM[1]])
    M = MASS * dp @ dp + IZZ
    h = 1e-6

    def inertia(q):
        c, s = math.cos(q), math.sin(q)
        d = np.array([SLIDE.derivative(q) - s * COM[0] - c * COM[1], c * COM[0] - s * COM[1]])
        return MASS * d @ d + IZZ

    dM = (inertia(q + h) - inertia(q - h)) / (2 * h)
    dV = MASS * G * dp[1]
    return M * a + 0.5 * dM * u * u + dV, 0.5 * M * u * u, MASS * G * (s * COM[0] + c * COM[1])


@pytest.mark.parametrize("q, u, a", [(0.3, 0.7, -1.2), (-0.6, -1.5, 2.0), (1.2, 0.2, 0.4),
                                     (-1.4, 2.0, -3.0)])
def test_custom_joint_inverse_dynamics_and_energy_match_lagrange(q, u, a):
    dae = sliding_pendulum().dae()
    x, xdot = np.zeros(dae.states.size), np.zeros(dae.states.size)
    _set(dae, x, "q", "value", q)
    _set(dae, x, "q", "speed", u)
    _set(dae, xdot, "q", "value", u)
    _set(dae, xdot, "q", "speed", a)
    row = _rows(dae, x, xdot)[dae.states.slice("q", "speed")][0]
    expected, kinetic, potential = sliding_pendulum_lagrange(q, u, a)
    assert row == pytest.approx(expected, rel=1e-8, abs=1e-9)
    outputs = dae.evaluate_outputs(x)
    assert outputs["sliding.kinetic_energy"] == pytest.approx(kinetic, rel=1e-12)
    assert outputs["sliding.potential_energy"] == pytest.approx(potential, rel=1e-12, abs=1e-14)


def test_custom_pin_equals_hinge():
    def build(kind):
        model = MechModel("m")
        model.set_gravity(0, -G, 0)
        b1 = model.add_rigid_body(RigidBody("b1", 1.3, (0.2, 0.3, 0.11)))
        b2 = model.add_rigid_body(RigidBody("b2", 0.8, (0.2, 0.3, 0.07)))
        frames = dict(location_in_child=(0.1, 0.4, 0.0), orientation_in_parent=np.eye(3))
        for name, parent, child, loc in (("j1", None, b1, (0, 0, 0)),
                                         ("j2", b1, b2, (0.05, -0.6, 0.02))):
            if kind == "hinge":
                joint = HingeJoint(name, parent, child, location_in_parent=loc,
                                   coordinates=[f"{name}_q"], **frames)
            else:
                joint = opensim_joint("PinJoint", name, parent, child, [f"{name}_q"],
                                      location_in_parent=loc, **frames)
            model.add_joint(joint)
        return model.dae()

    hinge, pin = build("hinge"), build("pin")
    rng = np.random.default_rng(0)
    for _ in range(3):
        x, xdot = rng.normal(size=hinge.states.size), rng.normal(size=hinge.states.size)
        np.testing.assert_allclose(_rows(pin, x, xdot), _rows(hinge, x, xdot), atol=1e-12)


def spatial_chain(coupled=True):
    """Three bodies: a Gimbal-like CustomJoint, a knee CustomJoint with spline
    translations and an oblique axis, and a patella whose coordinate ``beta``
    is coupled to the knee (``coupled``) or free."""
    model = MechModel("chain")
    model.set_gravity(0.3, -G, 0.2)
    thigh = model.add_rigid_body(RigidBody("thigh", 7.0, [[0.11, 0.004, 0.001],
                                                           [0.004, 0.02, -0.002],
                                                           [0.001, -0.002, 0.1]]))
    shank = model.add_rigid_body(RigidBody("shank", 3.0, (0.04, 0.004, 0.04)))
    cap = model.add_rigid_body(RigidBody("cap", 0.3, (1e-3, 2e-3, 1.5e-3)))
    hip = opensim_joint("GimbalJoint", "hip", None, thigh, ["hx", "hy", "hz"],
                        location_in_child=(0, 0.2, 0))
    knee_axes = [TransformAxis("knee", (0, 0, 1), LinearFunction(-1, 0)),
                 TransformAxis(None, (0.3, 1, 0.2), LinearFunction(0, 0.05)),
                 TransformAxis(None, (1, 0, 0)),
                 TransformAxis("knee", (1, 0, 0), SimmSpline([-1, 0, 1, 2], [0.01, 0, 0.004,
                                                                             0.003])),
                 TransformAxis("knee", (0, 1, 0), SimmSpline([-1, 0, 1, 2], [0.0, 0.0, -0.004,
                                                                             -0.01])),
                 TransformAxis(None, (0, 0, 1))]
    knee = CustomJoint("knee_j", thigh, shank, knee_axes, location_in_parent=(0, -0.2, 0),
                       location_in_child=(0, 0.18, 0))
    beta_of_knee = MultiplierFunction(SimmSpline([-1.2, 0, 1, 2.1], [-0.5, 0.1, 0.7, 1.0]), 1.2)
    cap_axes = [TransformAxis("beta", (0, 0, 1)), TransformAxis(None, (1, 0, 0)),
                TransformAxis(None, (0, 1, 0)),
                TransformAxis("beta", (1, 0, 0), SimmSpline([-1, 0, 1], [0, 0.01, 0.015])),
                TransformAxis(None, (0, 1, 0)), TransformAxis(None, (0, 0, 1))]
    cap_joint = CustomJoint("cap_j", thigh, cap, cap_axes, location_in_parent=(0.04, -0.19, 0))
    for joint in (hip, knee, cap_joint):
        model.add_joint(joint)
    if coupled:
        model.add_coordinate_coupler(CoordinateCoupler("cap_coupler", "beta", "knee",
                                                       beta_of_knee))
    spring = MultiPointSpring("band", points=[PathPoint(None, (0.1, 0.3, 0.05)),
                                              PathPoint(cap, (0.01, 0.02, 0.0)),
                                              PathPoint(shank, (0.02, 0.0, 0.01))])
    model.add_axial_spring(spring)
    return model, beta_of_knee


NAMES = ("hx", "hy", "hz", "knee", "beta")


def _chain_state(dae, values, speeds, accelerations):
    x, xdot = np.zeros(dae.states.size), np.zeros(dae.states.size)
    for name, q, u, a in zip(NAMES, values, speeds, accelerations):
        if (name, "value") in dae.states:
            _set(dae, x, name, "value", q)
            _set(dae, x, name, "speed", u)
            _set(dae, xdot, name, "value", u)
            _set(dae, xdot, name, "speed", a)
    return x, xdot


@pytest.mark.parametrize("seed", range(3))
def test_coupled_dynamics_eliminate_the_constraint(seed):
    """The knee row of the coupled model is the free model's knee row plus
    f'(knee) times its beta row, at beta = f(knee) with the matching speed
    f' u and acceleration f'' u^2 + f' a (elimination by hand)."""
    coupled, f = spatial_chain(True)
    free, _ = spatial_chain(False)
    a, b = coupled.dae(), free.dae()
    rng = np.random.default_rng(seed)
    q, u, acc = rng.uniform(-1, 1, 4), rng.normal(size=4), rng.normal(size=4)
    h = 1e-5
    f1 = float(f.derivative(q[3]))
    f2 = (float(f.derivative(q[3] + h)) - float(f.derivative(q[3] - h))) / (2 * h)
    beta = (float(f(q[3])), f1 * u[3], f2 * u[3] ** 2 + f1 * acc[3])
    x_a, xdot_a = _chain_state(a, q, u, acc)
    x_b, xdot_b = _chain_state(b, np.r_[q, beta[0]], np.r_[u, beta[1]], np.r_[acc, beta[2]])
    rows_a, rows_b = _rows(a, x_a, xdot_a), _rows(b, x_b, xdot_b)

    def row(dae, rows, name):
        return rows[dae.states.slice(name, "speed")][0]

    for name in ("hx", "hy", "hz"):
        assert row(a, rows_a, name) == pytest.approx(row(b, rows_b, name), rel=1e-7, abs=1e-8)
    eliminated = row(b, rows_b, "knee") + f1 * row(b, rows_b, "beta")
    assert row(a, rows_a, "knee") == pytest.approx(eliminated, rel=1e-7, abs=1e-8)
    ya, yb = a.evaluate_outputs(x_a), b.evaluate_outputs(x_b)
    for name in ("cap.position", "cap.velocity", "band.length", "chain.energy"):
        np.testing.assert_allclose(ya[name], yb[name], rtol=1e-12, atol=1e-13)
    assert ya["beta.value"] == pytest.approx(beta[0], abs=1e-15)
    assert ya["beta.speed"] == pytest.approx(beta[1], abs=1e-14)


def test_coupled_value_speed_and_moment_arm_follow_the_constraint():
    model, beta_of_knee = spatial_chain(True)
    dae = model.dae()
    q, u = np.array([0.2, -0.3, 0.4, 0.6]), np.array([0.1, 0.2, -0.3, 0.9])
    x, _ = _chain_state(dae, q, u, np.zeros(4))
    y = dae.evaluate_outputs(x)
    assert y["beta.value"] == pytest.approx(beta_of_knee(0.6), abs=1e-15)
    assert y["beta.speed"] == pytest.approx(beta_of_knee.derivative(0.6) * 0.9, abs=1e-14)
    assert "band.moment_arm.beta" not in y

    def length(knee):
        x, _ = _chain_state(dae, np.r_[q[:3], knee], u, np.zeros(4))
        return dae.evaluate_outputs(x)["band.length"]

    h = 1e-6
    total = (length(0.6 + h) - length(0.6 - h)) / (2 * h)
    assert y["band.moment_arm.knee"] == pytest.approx(-total, abs=1e-8)


def test_undamped_coupled_chain_conserves_energy():
    model, _ = spatial_chain(True)
    for name, value in (("hx", 0.3), ("hy", -0.2), ("hz", 0.5), ("knee", 0.4)):
        model.coordinate(name).set_value(value)
    result = simulate(model, 1.0, h=0.004, integrator="radau_iia")
    energy = result["chain.energy"]
    assert np.max(np.abs(energy - energy[0])) <= 1e-8 * np.max(np.abs(energy))
    assert np.ptp(result["knee.value"]) > 0.1          # it moved


def _two_hinges():
    model = MechModel("m")
    b1 = model.add_rigid_body(RigidBody("b1", 1.0))
    b2 = model.add_rigid_body(RigidBody("b2", 1.0))
    model.add_joint(HingeJoint("j1", None, b1, coordinates=["a"]))
    model.add_joint(HingeJoint("j2", b1, b2, coordinates=["b"]))
    return model


def test_coupler_errors():
    model = _two_hinges()
    with pytest.raises(ValueError, match="coupled to itself"):
        CoordinateCoupler("c", "a", "a", LinearFunction())
    with pytest.raises(ValueError, match="function must be"):
        CoordinateCoupler("c", "a", "b", 3.0)
    with pytest.raises(ValueError, match="scale_factor"):
        CoordinateCoupler("c", "a", "b", LinearFunction(), scale_factor=math.nan)
    with pytest.raises(ValueError, match="independent coordinate 'zz' is not a coordinate"):
        model.add_coordinate_coupler(CoordinateCoupler("c", "a", "zz", LinearFunction()))
    with pytest.raises(ValueError, match="dependent coordinate 'a' is not a coordinate"):
        model.add_coordinate_coupler(CoordinateCoupler("c", Coordinate("a"), "b",
                                                       LinearFunction()))
    model.coordinate("b").set_locked(True)
    with pytest.raises(ValueError, match="'b' is locked or prescribed"):
        model.add_coordinate_coupler(CoordinateCoupler("c", "b", "a", LinearFunction()))
    model.coordinate("b").set_locked(False)
    model.add_coordinate_coupler(CoordinateCoupler("c", "b", "a", LinearFunction(2.0)))
    with pytest.raises(ValueError, match="already the dependent of 'c'"):
        model.add_coordinate_coupler(CoordinateCoupler("d", "b", "a", LinearFunction()))
    with pytest.raises(ValueError, match="chains of couplers"):
        model.add_coordinate_coupler(CoordinateCoupler("d", "a", "b", LinearFunction()))
    # locked after coupling: refused when the DAE is built
    model.coordinate("b").set_locked(True)
    with pytest.raises(ValueError, match="'b' is locked or prescribed; unlock it"):
        model.dae()


def test_custom_joint_errors():
    body = RigidBody("b", 1.0)
    axes = [TransformAxis(None, (1, 0, 0)) for _ in range(6)]
    with pytest.raises(ValueError, match="six TransformAxis"):
        CustomJoint("j", None, body, axes[:5])
    with pytest.raises(ValueError, match="TransformAxis.axis must be a nonzero"):
        TransformAxis("q", (0, 0, 0))
    with pytest.raises(ValueError, match="TransformAxis.function"):
        TransformAxis("q", (0, 0, 1), 2.0)
    axes[0] = TransformAxis("q", (0, 0, 2))
    with pytest.raises(ValueError, match=r"coordinates must be named \['q'\]"):
        CustomJoint("j", None, body, axes, coordinates=["p"])
    joint = CustomJoint("j", None, body, axes)
    np.testing.assert_allclose(joint.axes[0].axis, [0, 0, 1])      # normalized
    with pytest.raises(ValueError, match="OpenSim joint type must be one of"):
        opensim_joint("EllipsoidJoint", "e", None, RigidBody("c", 1.0), [])
    with pytest.raises(ValueError, match="PinJoint 'p' has 1 coordinates, got 2"):
        opensim_joint("PinJoint", "p", None, RigidBody("c", 1.0), ["a", "b"])


def test_motion_types():
    body = RigidBody("b", 1.0)
    axes = [TransformAxis("r", (0, 0, 1)), TransformAxis("c", (1, 0, 0), LinearFunction(1.3)),
            TransformAxis(None, (0, 1, 0)), TransformAxis("t", (1, 0, 0)),
            TransformAxis("r", (0, 1, 0), SimmSpline([0, 1], [0, 1])),
            TransformAxis("s", (0, 0, 1), SimmSpline([0, 1], [0, 1]))]
    joint = CustomJoint("j", None, body, axes)
    assert [c.name for c in joint.coordinates] == ["r", "c", "t", "s"]
    assert [joint.motion_type(n) for n in ("r", "c", "t", "s")] == \
        ["rotational", "coupled", "translational", "coupled"]
    assert [c.kind for c in joint.coordinates] == \
        ["rotational", "rotational", "translational", "translational"]


def test_reversed_joint_inverts_the_transform():
    body = RigidBody("b", 1.0)
    axes = [TransformAxis("q", (0.2, 0.3, 1.0)), TransformAxis(None, (1, 0, 0)),
            TransformAxis(None, (0, 1, 0)), TransformAxis("q", (1, 0, 0), SimmSpline(
                [0, 1, 2], [0, 0.1, 0.3])), TransformAxis(None, (0, 1, 0), LinearFunction(0, 2)),
            TransformAxis(None, (0, 0, 1))]
    forward = CustomJoint("f", None, body, axes)
    backward = CustomJoint("b", None, RigidBody("c", 1.0), axes, reverse=True)
    p, R = (np.array(ca.evalf(v)) for v in forward.transform([ca.SX(0.7)]))
    p_b, R_b = (np.array(ca.evalf(v)) for v in backward.transform([ca.SX(0.7)]))
    np.testing.assert_allclose(R_b, R.T, atol=1e-15)
    np.testing.assert_allclose(p_b, -R.T @ p, atol=1e-15)
