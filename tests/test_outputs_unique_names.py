"""Names: components are unique among components and coordinates among
coordinates; a component may share a coordinate's name (OpenSim names
coordinate actuators after their coordinates) because their variables differ
(``angle.value`` and ``angle.control``), and a model whose variables would
still collide is refused when its DAE is built."""

import numpy as np
import pytest

from symmuscle.model import AxialSpring, MechModel, Particle, RigidBody
from symmuscle.model.actuators import CoordinateActuator
from symmuscle.model.joints import HingeJoint, UniversalJoint
from symmuscle.model.residual import Layout


def hinge_model():
    model = MechModel("m")
    body = model.add_rigid_body(RigidBody("body", 1.0, (0.1, 0.1, 0.1)))
    model.add_joint(HingeJoint("pin", None, body, coordinates=["angle"]))
    return model


def test_a_coordinate_actuator_may_take_its_coordinates_name():
    model = hinge_model()
    actuator = model.add_actuator(CoordinateActuator(model.coordinate("angle"), 2.0,
                                                     name="angle"))
    assert model.find("angle") is actuator and model.coordinate("angle").name == "angle"
    dae = model.dae()
    assert "angle.value" in dae.state_names and "angle.speed" in dae.state_names
    assert "angle.control" in dae.input_names
    assert {"angle.value", "angle.force"} <= set(dae.output_names)
    # the actuator's torque reaches the coordinate it is named after
    x, z, residual = dae.x0, np.zeros(dae.nz), dae.residual_function()
    speed = dae.state_names.index("angle.speed")
    rows = [np.asarray(residual(np.zeros(len(x)), x, z, [u], dae.p0, 0.0)).ravel()[speed]
            for u in (0.0, 0.5)]
    assert rows[0] - rows[1] == pytest.approx(0.5 * 2.0)


@pytest.mark.parametrize("add", [
    lambda m: m.add_particle(Particle("pin", 1.0, 0, 0, 0)),
    lambda m: m.add_rigid_body(RigidBody("body", 1.0, (0.1, 0.1, 0.1))),
    lambda m: m.attach_axial_spring(m.add_particle(Particle("a", 1, 0, 0, 0)),
                                    m.add_particle(Particle("b", 1, 1, 0, 0)),
                                    AxialSpring("pin")),
])
def test_a_component_cannot_take_another_components_name(add):
    model = hinge_model()
    with pytest.raises(ValueError, match="already has a component named '(pin|body)'; "
                                         "component names must be unique"):
        add(model)
    assert model.axial_springs() == [] and [b.name for b in model.rigid_bodies()] == ["body"]


def test_a_joint_cannot_repeat_a_coordinate_name():
    model = hinge_model()
    with pytest.raises(ValueError, match="coordinate named 'angle'"):
        model.add_joint(HingeJoint("other", None, RigidBody("b2"), coordinates=["angle"]))
    with pytest.raises(ValueError, match="coordinate named 'twice'"):
        model.add_joint(UniversalJoint("u", None, RigidBody("b3"), coordinates=["twice", "twice"]))
    with pytest.raises(ValueError, match="component named 'pin'"):
        model.add_joint(HingeJoint("pin", None, RigidBody("b4")))
    assert [j.name for j in model.joints()] == ["pin"]
    model.add_particle(Particle("free_name", 1.0, 0, 0, 0))       # other names still go in
    assert model.find("free_name") is not None


def test_two_variables_with_one_name_are_refused():
    layout = Layout()
    layout.add("angle", "value", 1)
    with pytest.raises(ValueError, match="two model variables are named 'angle.value'"):
        layout.add("angle", "value", 1)
    assert layout.names == ["angle.value"]
