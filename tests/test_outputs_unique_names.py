"""Names are unique across a model's components and joint coordinates, so that
every output name (``NAME.value``, ``NAME.force``, ...) means one thing."""

import pytest

from symmuscle.model import AxialSpring, MechModel, Particle, RigidBody
from symmuscle.model.actuators import CoordinateActuator
from symmuscle.model.joints import HingeJoint, UniversalJoint


def hinge_model():
    model = MechModel("m")
    body = model.add_rigid_body(RigidBody("body", 1.0, (0.1, 0.1, 0.1)))
    model.add_joint(HingeJoint("pin", None, body, coordinates=["angle"]))
    return model


@pytest.mark.parametrize("add", [
    lambda m: m.add_particle(Particle("angle", 1.0, 0, 0, 0)),
    lambda m: m.add_rigid_body(RigidBody("angle", 1.0, (0.1, 0.1, 0.1))),
    lambda m: m.attach_axial_spring(m.add_particle(Particle("a", 1, 0, 0, 0)),
                                    m.add_particle(Particle("b", 1, 1, 0, 0)),
                                    AxialSpring("angle")),
    lambda m: m.add_actuator(CoordinateActuator(m.coordinate("angle"), name="angle")),
])
def test_a_component_cannot_take_a_coordinates_name(add):
    model = hinge_model()
    with pytest.raises(ValueError, match="already has a component or coordinate named "
                                         "'angle'; names must be unique"):
        add(model)
    assert model.axial_springs() == [] and model.actuators() == []
    assert model.find("angle") is None and model.coordinate("angle").name == "angle"


def test_a_joint_cannot_repeat_a_name_among_its_coordinates_or_a_components():
    model = hinge_model()
    with pytest.raises(ValueError, match="named 'body'"):
        model.add_joint(HingeJoint("other", None, RigidBody("b2"), coordinates=["body"]))
    with pytest.raises(ValueError, match="named 'twice'"):
        model.add_joint(UniversalJoint("u", None, RigidBody("b3"), coordinates=["twice", "twice"]))
    with pytest.raises(ValueError, match="named 'pin'"):
        model.add_joint(HingeJoint("pin", None, RigidBody("b4")))
    assert [j.name for j in model.joints()] == ["pin"]
    model.add_particle(Particle("free_name", 1.0, 0, 0, 0))       # other names still go in
    assert model.find("free_name") is not None
