"""Forces along paths on jointed and free bodies: moment arms, lengthening speeds,
virtual power, actuators, reactions on free parents."""

import math

import numpy as np
import pytest

from paths_support import coordinate_state
from symmuscle.materials import LinearAxialMaterial, SimpleAxialMuscle
from symmuscle.model import (AxialSpring, FrameMarker, HingeJoint, MechModel, Muscle,
                             MultiPointMuscle,
                             MultiPointSpring, Particle, PathPoint, PointToPointActuator,
                             RigidBody, build_model)
from symmuscle.simulation import simulate

G = 9.81


def _residual(dae, x, xdot, u=None, t=0.0):
    u = dae.read_inputs() if u is None else u
    residual = dae.residual_function()
    return np.asarray(residual(xdot, x, np.zeros(0), u, dae.read_parameters(), t)).ravel()


@pytest.fixture(scope="module")
def arm():
    model = build_model("arm")
    return model, model.dae()


def _arm_state(dae, q, u):
    names = ("r_shoulder_elev", "r_elbow_flex")
    return coordinate_state(dae, dict(zip(names, q)), dict(zip(names, u)))


MUSCLES = ("BIClong", "BICshort", "BRA", "TRIlong", "TRIlat")


def test_arm_moment_arms_are_minus_dl_dq_by_finite_differences(arm):
    _, dae = arm
    rng = np.random.default_rng(5)
    h = 1e-6
    # elbow poses inside (0.35, 2.5): away from the conditional point's switch at 0.3
    # and the moving point's range ends, where l(q) has a jump or a kink
    poses = np.column_stack([rng.uniform(-1.2, 2.5, 12), rng.uniform(0.35, 2.5, 12)])
    worst = 0.0
    for q in poses:
        out = dae.evaluate_outputs(_arm_state(dae, q, (0, 0)))
        for k, name in enumerate(("r_shoulder_elev", "r_elbow_flex")):
            step = np.zeros(2)
            step[k] = h
            plus = dae.evaluate_outputs(_arm_state(dae, q + step, (0, 0)))
            minus = dae.evaluate_outputs(_arm_state(dae, q - step, (0, 0)))
            for m in MUSCLES:
                fd = -(plus[f"{m}.length"] - minus[f"{m}.length"]) / (2 * h)
                worst = max(worst, abs(out.get(f"{m}.moment_arm.{name}", 0.0) - fd))
    assert worst <= 1e-8


def test_arm_lengthening_speed_is_dl_dt(arm):
    _, dae = arm
    rng = np.random.default_rng(6)
    h = 1e-6
    for _ in range(8):
        q, u = np.array([rng.uniform(-1.2, 2.5), rng.uniform(0.35, 2.5)]), rng.normal(size=2)
        out = dae.evaluate_outputs(_arm_state(dae, q, u))
        plus = dae.evaluate_outputs(_arm_state(dae, q + h * u, u))
        minus = dae.evaluate_outputs(_arm_state(dae, q - h * u, u))
        for m in MUSCLES:
            fd = (plus[f"{m}.length"] - minus[f"{m}.length"]) / (2 * h)
            assert out[f"{m}.lengthening_speed"] == pytest.approx(fd, abs=1e-8)
            # lengthening speed = -(moment arms) . speeds
            arms = [out.get(f"{m}.moment_arm.{c}", 0.0)
                    for c in ("r_shoulder_elev", "r_elbow_flex")]
            assert out[f"{m}.lengthening_speed"] == pytest.approx(-np.dot(arms, u), abs=1e-15)


def test_arm_muscle_generalized_forces_are_tension_times_moment_arm(arm):
    model, _ = arm
    for m in MUSCLES:
        model.axial_spring(m).set_excitation(0.4)
    dae = model.dae()
    q, u = np.array([0.4, 1.1]), np.array([0.3, -0.5])
    x = _arm_state(dae, q, u)
    out = dae.evaluate_outputs(x)
    # residual with gravity switched off would need another model: compare two excitations
    # instead; the difference of the speed rows is the difference of sum_m T_m r_m
    model_off = build_model("arm")
    dae_off = model_off.dae()
    out_off = dae_off.evaluate_outputs(x)
    xdot = np.zeros_like(x)
    difference = _residual(dae, x, xdot) - _residual(dae_off, x, xdot)
    for k, c in enumerate(("r_shoulder_elev", "r_elbow_flex")):
        expected = -sum(out[f"{m}.force"] * out.get(f"{m}.moment_arm.{c}", 0.0)
                        - out_off[f"{m}.force"] * out_off.get(f"{m}.moment_arm.{c}", 0.0)
                        for m in MUSCLES)
        assert difference[dae.states.slice(c, "speed")][0] == pytest.approx(expected, rel=1e-12)
    for m in MUSCLES:
        model.axial_spring(m).set_excitation(0.0)


def _hinge_with_muscle(via=(0.3, 0.0, 0.0)):
    """A rod on a hinge about z at the origin (centre of mass 0.5 along -y), a muscle
    from the ground point a over a via point on the rod to the rod's point b."""
    model = MechModel("hinge_muscle")
    model.set_gravity(0, -G, 0)
    rod = model.add_rigid_body(RigidBody("rod", 2.0, (0.1, 0.01, 0.2)))
    model.add_joint(HingeJoint("pin", None, rod, location_in_child=(0, 0.5, 0)))
    muscle = MultiPointMuscle("mus", material=SimpleAxialMuscle(0.0, 0.0, 100.0), points=[
        PathPoint(None, (0.4, 0.2, 0.0)), PathPoint(rod, via), PathPoint(rod, (0.05, -0.3, 0))])
    model.add_axial_spring(muscle)
    return model, muscle


def test_muscle_driven_hinge_matches_hand_derived_equation():
    model, muscle = _hinge_with_muscle()
    muscle.set_excitation(0.7)
    dae = model.dae()
    a = np.array([0.4, 0.2])
    # rod points relative to the pin (the rod's origin is its centre of mass, 0.5 below)
    via, end = np.array([0.3, -0.5]), np.array([0.05, -0.8])

    def rotate(theta, v):
        return np.array([math.cos(theta) * v[0] - math.sin(theta) * v[1],
                         math.sin(theta) * v[0] + math.cos(theta) * v[1]])

    def length(theta):
        # the via -> end segment is fixed in the rod: only the first one changes
        return np.linalg.norm(rotate(theta, via) - a) + np.linalg.norm(end - via)

    for theta, speed, acc in ((0.3, 0.0, 1.0), (-0.8, 2.0, -3.0), (1.5, -1.0, 0.5)):
        dl = (length(theta + 1e-7) - length(theta - 1e-7)) / 2e-7
        tension = 100.0 * 0.7
        inertia = 0.2 + 2.0 * 0.25
        expected = inertia * acc + 2.0 * G * 0.5 * math.sin(theta) + tension * dl
        residual = _residual(dae, np.array([theta, speed]), np.array([speed, acc]))
        assert residual[1] == pytest.approx(expected, rel=1e-7)
        out = dae.evaluate_outputs(np.array([theta, speed]))
        assert out["mus.moment_arm.pin_theta"] == pytest.approx(-dl, rel=1e-7)
        assert out["mus.length"] == pytest.approx(length(theta), rel=1e-14)


def test_spring_over_a_via_point_conserves_energy_on_a_hinge():
    model, _ = _hinge_with_muscle()
    spring = MultiPointSpring("spring", rest_length=0.3, material=LinearAxialMaterial(200.0, 0.0),
                              points=[PathPoint(None, (-0.4, 0.3, 0.0)),
                                      PathPoint(model.rigid_body("rod"), (0.0, 0.2, 0.1)),
                                      PathPoint(model.rigid_body("rod"), (-0.05, -0.3, 0))])
    model.add_axial_spring(spring)
    model.coordinate("pin_theta").set_default_value(1.0)
    result = simulate(model, 2.0, h=0.002, integrator="radau_iia")
    energy = result["hinge_muscle.energy"]
    assert np.ptp(result["pin_theta.value"]) > 0.5
    assert np.ptp(energy) <= 1e-9 * np.max(np.abs(energy))


def test_two_point_path_spring_equals_axial_spring_between_particles():
    def model_with(spring):
        model = MechModel("pair")
        p0 = model.add_particle(Particle("p0", 1.0, 0.1, 0.2, 0.3))
        p1 = model.add_particle(Particle("p1", 2.0, 1.0, -0.5, 0.7))
        p0.set_velocity((0.3, -0.2, 0.5))
        p1.set_velocity((-0.1, 0.4, 0.2))
        spring.set_material(LinearAxialMaterial(7.0, 1.5))
        model.attach_axial_spring(p0, p1, spring)
        return model.dae()

    direct = model_with(AxialSpring("s", 0.4))
    by_power = model_with(MultiPointSpring("s", 0.4))
    assert direct.state_names == by_power.state_names
    xdot = np.linspace(-1, 1, direct.states.size)
    np.testing.assert_allclose(_residual(by_power, by_power.x0, xdot),
                               _residual(direct, direct.x0, xdot), rtol=1e-14, atol=1e-14)


def test_path_over_a_free_body_equals_two_springs_through_a_marker():
    # a path of constant tension over a point of a free body pulls the body like two
    # muscles of that tension meeting there
    def model_with(two_springs):
        model = MechModel("free")
        body = model.add_rigid_body(RigidBody("box", 3.0, (0.2, 0.3, 0.4)))
        body.set_pose((0.2, 0.1, -0.3), (0.9, 0.1, -0.3, 0.2))
        body.set_velocity((0.1, 0.2, -0.3), (0.5, -0.4, 0.3))
        a = model.add_particle(Particle("a", 1.0, -1.0, 0.0, 0.5))
        b = model.add_particle(Particle("b", 1.0, 1.0, 0.5, 0.0))
        a.set_dynamic(False)
        b.set_dynamic(False)
        if two_springs:
            marker = model.add_frame_marker(FrameMarker("m", 0.1, 0.2, 0.05), body)
            for name, p in (("s0", a), ("s1", b)):
                muscle = Muscle(name, 0.0)
                muscle.set_material(SimpleAxialMuscle(0.0, 0.0, 5.0))
                muscle.set_excitation(0.6)
                model.attach_axial_spring(p, marker, muscle)
        else:
            muscle = MultiPointMuscle("path", 0.0, SimpleAxialMuscle(0.0, 0.0, 5.0),
                                      points=[a, PathPoint(body, (0.1, 0.2, 0.05)), b])
            muscle.set_excitation(0.6)
            model.add_axial_spring(muscle)
        return model.dae()

    springs, path = model_with(True), model_with(False)
    xdot = np.linspace(-1, 1, springs.states.size)
    np.testing.assert_allclose(_residual(path, path.x0, xdot),
                               _residual(springs, springs.x0, xdot), rtol=1e-12, atol=1e-12)


def test_hinged_child_on_a_free_body_conserves_momentum_and_energy():
    model = MechModel("floating")
    model.set_gravity(0, 0, 0)
    base = model.add_rigid_body(RigidBody("base", 4.0, (0.3, 0.2, 0.4)))
    arm_link = model.add_rigid_body(RigidBody("link", 1.0, (0.05, 0.02, 0.05)))
    base.set_velocity((0.1, 0.0, -0.2), (0.3, 0.5, -0.2))
    joint = model.add_joint(HingeJoint("hinge", base, arm_link, location_in_parent=(0.2, 0, 0),
                                       orientation_in_parent=(0.8, 0.6, 0.0, 0.0),
                                       location_in_child=(0, 0.3, 0)))
    joint.coordinates[0].set_default_speed(2.0)
    result = simulate(model, 1.0, h=0.002, integrator="radau_iia")
    momentum = 4.0 * result["base.velocity"] + 1.0 * result["link.velocity"]
    np.testing.assert_allclose(momentum - momentum[0], 0.0, atol=1e-10)
    energy = result["floating.energy"]
    assert np.ptp(energy) <= 1e-9 * energy[0]
    assert np.ptp(result["hinge_theta.value"]) > 1.0


def test_point_to_point_actuator_on_a_hinge():
    model = MechModel("p2p")
    model.set_gravity(0, 0, 0)
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.1, 0.1, 0.1)))
    model.add_joint(HingeJoint("pin", None, rod))
    anchor = model.add_particle(Particle("anchor", 1.0, 1.0, 0.0, 0.0))
    anchor.set_dynamic(False)
    tip = model.add_frame_marker(FrameMarker("tip", 0.0, 0.5, 0.0), rod)
    actuator = model.add_actuator(PointToPointActuator(anchor, tip, 20.0, name="pull"))
    actuator.set_control(0.5)
    dae = model.dae()
    theta = 0.3
    out = dae.evaluate_outputs(np.array([theta, 0.0]))
    tip_position = np.array([-0.5 * math.sin(theta), 0.5 * math.cos(theta), 0.0])
    assert out["tip.position"] == pytest.approx(tip_position, abs=1e-15)
    # torque of a 10 N pull from the tip towards the anchor about z
    direction = (np.array([1.0, 0, 0]) - tip_position) / np.linalg.norm(
        np.array([1.0, 0, 0]) - tip_position)
    torque = np.cross(tip_position, 10.0 * direction)[2]
    residual = _residual(dae, np.array([theta, 0.0]), np.zeros(2))
    assert residual[1] == pytest.approx(-torque, rel=1e-13)
    assert out["pull.force"] == 10.0


def test_two_point_spring_on_a_jointed_body_equals_the_same_path_spring():
    # the direct two-point force on a marker of a jointed body and the virtual-power
    # force of a path through the same points give the same residual
    def model_with(spring):
        model, _ = _hinge_with_muscle()
        anchor = model.add_particle(Particle("anchor", 1.0, 0.6, 0.4, 0.1))
        anchor.set_dynamic(False)
        tip = model.add_frame_marker(FrameMarker("tip", 0.1, -0.2, 0.05), model.rigid_body("rod"))
        spring.set_material(LinearAxialMaterial(30.0, 2.0))
        model.attach_axial_spring(anchor, tip, spring)
        return model.dae()

    direct, by_power = model_with(AxialSpring("s", 0.2)), model_with(MultiPointSpring("s", 0.2))
    for x, xdot in (([0.4, 1.5], [1.5, -2.0]), ([-1.0, -0.5], [-0.5, 3.0])):
        np.testing.assert_allclose(_residual(by_power, np.array(x), np.array(xdot)),
                                   _residual(direct, np.array(x), np.array(xdot)),
                                   rtol=1e-13, atol=1e-13)
        out = direct.evaluate_outputs(np.array(x))
        assert out["s.lengthening_speed"] == pytest.approx(out["s.length_rate"], abs=1e-15)
        assert "s.moment_arm.pin_theta" in out


def test_shoulder_reaction_balances_gravity_and_the_muscles_from_the_ground():
    # the arm held still: shoulder reaction + pulls of the ground-anchored muscles
    # + weight = 0 (the reaction includes the path forces)
    model = build_model("arm")
    for name in MUSCLES:
        model.axial_spring(name).set_excitation(0.3)
    dae = model.dae(joint_reactions=True)
    q = np.array([0.4, 0.8])                          # no wrapping at this pose
    x = _arm_state(dae, q, (0, 0))
    out = dae.evaluate_outputs(x)
    values = np.asarray(dae.joint_reaction_function()(np.zeros(4), x, [], dae.read_inputs(), dae.p0,
                                            0.0)).ravel()
    reactions = {n: values[3 * k:3 * k + 3] for k, n in enumerate(list(dae.joint_reactions))}
    R = out["humerus.rotation"].reshape(3, 3)        # shoulder M axes = humerus axes
    reaction = R @ reactions["shoulder.reaction_force"]
    total = reaction.copy()
    description = {m["name"]: m for m in model_description()["muscles"]}
    centers = {b["name"]: np.array(b["mass_center"]) for b in model_description()["bodies"]}
    for name in ("BIClong", "BICshort", "TRIlong"):
        first, second = description[name]["path"][:2]
        assert first["body"] == "ground" and second["body"] == "humerus"
        anchor = np.array(first["location"])
        point = out["humerus.position"] + R @ (np.array(second["location"]) - centers["humerus"])
        total += out[f"{name}.force"] * (anchor - point) / np.linalg.norm(anchor - point)
    weight = (1.864572 + 1.534315) * np.array([0, -9.80665, 0])
    np.testing.assert_allclose(total + weight, 0, atol=1e-9)
    assert np.linalg.norm(reaction + weight) > 100   # the muscles matter


def model_description():
    from symmuscle.model.description import load_description

    return load_description("arm")
