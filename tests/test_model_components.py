"""Components of symmuscle.model: particles, markers, rigid bodies, MechModel."""

import math

import numpy as np
import pytest

from symmuscle.materials import LinearAxialMaterial, Millard2012AxialMuscle
from symmuscle.model import (AxialSpring, ExcitationController, FrameMarker, MechModel, Muscle,
                             Particle, RigidBody, quaternion_from_rotation, rotation_matrix)


# -- particles and markers ----------------------------------------------------------
def test_particle_constructors_follow_artisynth():
    named = Particle("p", 2.0, 1, 2, 3)
    assert named.name == "p" and named.mass == 2.0
    np.testing.assert_array_equal(named.get_position(), [1, 2, 3])
    unnamed = Particle(1.5, 0, 0, -0.5)  # Particle(mass, x, y, z)
    assert unnamed.name is None and unnamed.mass == 1.5
    np.testing.assert_array_equal(unnamed.get_position(), [0, 0, -0.5])
    assert named.is_dynamic()
    named.set_dynamic(False)
    assert not named.is_dynamic()


def test_particle_rejects_bad_values():
    with pytest.raises(ValueError, match="mass"):
        Particle("p", -1.0)
    with pytest.raises(ValueError, match="position"):
        Particle("p", 1.0).set_position((1, 2))
    with pytest.raises(ValueError, match="callable"):
        Particle("p", 1.0).set_prescribed_motion(3.0)
    with pytest.raises(ValueError, match="3 components"):
        Particle("p", 1.0).set_prescribed_motion(lambda t: [t, 0])


def test_prescribed_motion_makes_the_particle_driven():
    particle = Particle("p", 1.0)
    particle.set_prescribed_motion(lambda t: [2 * t, 0, 1])
    assert particle.has_prescribed_motion() and not particle.is_dynamic()


def test_frame_marker_position_and_velocity_follow_the_body():
    body = RigidBody("b")
    body.set_pose((1, 0, 0), rotation_matrix([math.cos(math.pi / 4), 0, 0,
                                              math.sin(math.pi / 4)]))  # 90 deg about z
    body.set_velocity((0, 0, 1), (0, 0, 2))
    marker = FrameMarker("m", 0.5, 0, 0)
    marker.set_frame(body)
    np.testing.assert_allclose(marker.get_position(), [1, 0.5, 0], atol=1e-15)
    # v + w x (R r) = (0, 0, 1) + (0, 0, 2) x (0, 0.5, 0)
    np.testing.assert_allclose(marker.get_velocity(), [-1, 0, 1], atol=1e-15)
    np.testing.assert_array_equal(FrameMarker(1, 2, 3).get_location(), [1, 2, 3])


# -- rigid bodies ---------------------------------------------------------------------
def test_create_box_mass_and_inertia():
    box = RigidBody.create_box("box", 0.5, 0.3, 0.3, 20)
    assert box.mass == pytest.approx(0.9)
    expected = 0.9 / 12 * np.array([0.18, 0.34, 0.34])
    np.testing.assert_allclose(np.diag(box.get_inertia()), expected, rtol=1e-14)
    with pytest.raises(ValueError, match="widths"):
        RigidBody.create_box("box", 0.5, -1, 0.3, 20)
    with pytest.raises(ValueError, match="density"):
        RigidBody.create_box("box", 0.5, 0.3, 0.3, 0)


def test_inertia_must_be_positive_definite():
    with pytest.raises(ValueError, match="positive definite"):
        RigidBody("b", 1.0, (1, -1, 1))
    with pytest.raises(ValueError, match="mass"):
        RigidBody("b", 0.0)


@pytest.mark.parametrize("q", [(1, 0, 0, 0), (0.1, 0.7, -0.3, 0.2), (0.0, 0.0, 1.0, 0.0),
                               (0.01, 0.02, 0.03, 0.999)])
def test_quaternion_rotation_round_trip(q):
    q = np.array(q) / np.linalg.norm(q)
    R = rotation_matrix(q)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0)
    back = quaternion_from_rotation(R)
    np.testing.assert_allclose(back, q if q[0] >= 0 else -q, atol=1e-14)


def test_set_pose_rejects_a_non_rotation():
    with pytest.raises(ValueError, match="rotation matrix"):
        RigidBody("b").set_pose((0, 0, 0), np.diag([1, 1, -1]))


# -- springs and the model --------------------------------------------------------------
def test_axial_spring_keeps_its_api_and_gains_points():
    spring = AxialSpring("s", 0.5)
    assert spring.compute_f(1.5) == pytest.approx(1.0)  # LinearAxialMaterial(1, 0)
    p0, p1 = Particle("a", 1.0), Particle("b", 1.0)
    spring.set_points(p0, p1)
    assert spring.get_first_point() is p0 and spring.get_second_point() is p1
    with pytest.raises(ValueError):
        spring.set_points(p0, p0)


def test_muscle_length_state_only_for_compliant_equilibrium_materials():
    muscle = Muscle("m")
    assert not muscle.has_muscle_length_state()
    muscle.set_material(Millard2012AxialMuscle())
    assert muscle.has_muscle_length_state()
    rigid = Millard2012AxialMuscle()
    rigid.rigid_tendon = True
    muscle.set_material(rigid)
    assert not muscle.has_muscle_length_state()
    with pytest.raises(ValueError, match="muscle_length"):
        muscle.set_muscle_length(-1)


def test_mech_model_adds_and_looks_up_components():
    mech = MechModel("mech")
    np.testing.assert_array_equal(mech.get_gravity(), [0, 0, -9.8])
    mech.set_gravity(0, 0, 0)
    np.testing.assert_array_equal(mech.gravity, [0, 0, 0])
    p0 = mech.add_particle(Particle("p0", 1.0))
    p1 = mech.add_particle(Particle(1.0, 1, 0, 0))
    assert p1.name == "particle1"
    spring = mech.attach_axial_spring(p0, p1, AxialSpring("s"))
    assert mech.get("s") is spring and mech.axial_spring("s") is spring
    assert mech.particle("p0") is p0
    with pytest.raises(KeyError):
        mech.rigid_body("p0")
    with pytest.raises(ValueError, match="unique"):
        mech.add_particle(Particle("p0", 1.0))
    with pytest.raises(ValueError, match="Particle"):
        mech.add_particle(RigidBody("b"))
    with pytest.raises(ValueError, match="apply"):
        mech.add_controller(object())


def test_excitation_controller_sets_the_excitation_at_t1():
    muscle = Muscle("m")
    controller = ExcitationController(muscle, lambda t: 2 * t)
    controller.apply(0.1, 0.2)
    assert muscle.get_excitation() == pytest.approx(0.4)
    controller.apply(0.6, 0.7)
    assert muscle.get_excitation() == 1.0  # clamped
    with pytest.raises(ValueError, match="Muscle"):
        ExcitationController(Particle("p", 1.0), 0.5)


def test_spring_between_unregistered_points_is_rejected():
    mech = MechModel()
    p0 = mech.add_particle(Particle("p0", 1.0))
    stray = Particle("stray", 1.0, 1, 0, 0)
    spring = AxialSpring("s")
    spring.set_points(p0, stray)
    mech.add_axial_spring(spring)
    with pytest.raises(ValueError, match="end points"):
        mech.dae()


def test_marker_needs_a_body_of_the_model():
    mech = MechModel()
    mech.add_frame_marker(FrameMarker("m", 0, 0, 0), RigidBody("elsewhere"))
    with pytest.raises(ValueError, match="rigid body"):
        mech.dae()


def test_spring_material_is_copied():
    material = LinearAxialMaterial(5, 0)
    spring = AxialSpring("s")
    spring.set_material(material)
    material.stiffness = 7
    assert spring.material.stiffness == 5
