"""Units of joint-coordinate quantities depend on the coordinate's kind: a hinge
angle is in rad (speed rad/s, generalized force N m, moment arm m), a slider's
displacement in m (m/s, N, moment arm -dl/dq dimensionless)."""

import numpy as np
import pytest

import symmuscle as sm
from symmuscle.model import CoordinateLimitForce, MechModel, RigidBody
from symmuscle.model.actuators import CoordinateActuator
from symmuscle.model.joints import HingeJoint, SliderJoint
from symmuscle.simulation import OutputProbe, read_csv, simulate
from symmuscle.simulation.units import model_units, unit_of

EXPECTED = {
    HingeJoint: {"value": "rad", "speed": "rad/s", "force": "N m", "moment_arm": "m"},
    SliderJoint: {"value": "m", "speed": "m/s", "force": "N", "moment_arm": "-"},
}


def one_joint_model(joint_class):
    """A body on one joint, pulled by a spring from a ground point to a marker,
    driven by a coordinate actuator and held by a limit force."""
    model = MechModel("one_joint")
    body = model.add_rigid_body(RigidBody("body", 1.0, (0.1, 0.1, 0.1)))
    joint = model.add_joint(joint_class("joint", None, body))
    c = joint.coordinates[0]
    c.set_range((-0.5, 0.5))
    anchor = model.add_particle(sm.Particle("anchor", 1.0, 0.3, 0.2, 0.1))
    anchor.set_dynamic(False)
    tip = model.add_frame_marker(sm.FrameMarker("tip"), body, (0.1, 0.05, 0.0))
    model.attach_axial_spring(anchor, tip, sm.AxialSpring("spring", 0.1,
                                                          sm.LinearAxialMaterial(5.0, 0.1)))
    model.add_actuator(CoordinateActuator(c, 2.0, name="drive"))
    model.add_force_effector(CoordinateLimitForce(c, 10.0, name="limit"))
    return model, c


@pytest.mark.parametrize("joint_class", [HingeJoint, SliderJoint])
def test_csv_headers_carry_the_coordinates_units(joint_class, tmp_path):
    model, c = one_joint_model(joint_class)
    units = EXPECTED[joint_class]
    model.add_output_probe(OutputProbe("coordinate", [f"{c.name}.value", f"{c.name}.speed"]))
    result = simulate(model, 0.02, 0.01)
    names = [f"{c.name}.value", f"{c.name}.speed", "drive.force", "limit.force",
             f"spring.moment_arm.{c.name}", "spring.force"]
    header = result.to_csv(tmp_path / "r.csv", names).read_text().splitlines()[0].split(",")
    assert header == ["t (s)", f"{c.name}.value ({units['value']})",
                      f"{c.name}.speed ({units['speed']})", f"drive.force ({units['force']})",
                      f"limit.force ({units['force']})",
                      f"spring.moment_arm.{c.name} ({units['moment_arm']})",
                      "spring.force (N)"]
    table = read_csv(tmp_path / "r.csv")
    np.testing.assert_array_equal(table[f"{c.name}.value"], result[f"{c.name}.value"])
    probe = model.output_probes()[0]
    header = probe.to_csv(tmp_path / "p.csv").read_text().splitlines()[0].split(",")
    assert header == ["t (s)", f"{c.name}.value ({units['value']})",
                      f"{c.name}.speed ({units['speed']})"]
    fig = result.plot(None, [[f"{c.name}.value"], [f"spring.moment_arm.{c.name}"]])
    assert [ax.get_ylabel() for ax in fig.axes] == [f"value ({units['value']})",
                                                   f"moment arm ({units['moment_arm']})"]


@pytest.mark.parametrize("joint_class", [HingeJoint, SliderJoint])
def test_model_units_name_every_coordinate_quantity(joint_class):
    model, c = one_joint_model(joint_class)
    units = model_units(model)
    kind = EXPECTED[joint_class]
    assert units == {f"{c.name}.value": kind["value"], f"{c.name}.speed": kind["speed"],
                     f"{c.name}.constraint_force": kind["force"],
                     f"{c.name}.prescribed_force": kind["force"],
                     f"spring.moment_arm.{c.name}": kind["moment_arm"],
                     "drive.force": kind["force"], "limit.force": kind["force"]}
    # the model's mapping wins over the name; other names keep their unit
    assert unit_of("drive.force", units) == kind["force"] and unit_of("drive.force") == "N"
    assert unit_of("body.position.x", units) == "m"
    assert unit_of(f"{c.name}.value") is None          # rad or m: only the model knows


@pytest.mark.parametrize("joint_class", [HingeJoint, SliderJoint])
def test_optimal_control_solutions_carry_the_coordinates_units(joint_class, tmp_path):
    import ocp

    model, c = one_joint_model(joint_class)
    problem = ocp.OptimalControlProblem(model, 0.2, intervals=4)
    problem.set_initial(f"{c.name}.value", 0.0)
    problem.set_initial(f"{c.name}.speed", 0.0)
    problem.minimize_effort()
    solution = problem.solve(quiet=True)
    units = EXPECTED[joint_class]
    solution.to_csv(tmp_path / "s.csv")
    header = (tmp_path / "s.csv").read_text().splitlines()[0].split(",")
    for name, unit in [(f"{c.name}.value", units["value"]), (f"{c.name}.speed", units["speed"]),
                       ("drive.force", units["force"]),
                       (f"spring.moment_arm.{c.name}", units["moment_arm"])]:
        assert f"{name} ({unit})" in header
    fig = solution.plot(None, [f"{c.name}.value", "drive.force"])
    assert [ax.get_ylabel() for ax in fig.axes] == [f"{c.name}.value ({units['value']})",
                                                   f"drive.force ({units['force']})"]
    assert solution.detached().units == solution.units      # kept by a pickled copy
