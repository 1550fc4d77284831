"""Optimal control on jointed models: the same residual, coordinate ranges as
bounds, coordinate actuators as controls, marker tracking, free final time."""

import math

import numpy as np
import pytest

import ocp
from symmuscle.model import (CoordinateActuator, FrameMarker, HingeJoint, MechModel, RigidBody,
                             SliderJoint)
from symmuscle.simulation import simulate

G = 9.81


def slider_model(mass=2.0, force=10.0):
    """A block on a horizontal slider (gravity across it), pushed by a force actuator."""
    model = MechModel("slider")
    model.set_gravity(0, -G, 0)
    block = model.add_rigid_body(RigidBody("block", mass, (0.1, 0.1, 0.1)))
    joint = model.add_joint(SliderJoint("rail", None, block))
    joint.coordinates[0].set_range((-0.1, 1.0))
    model.add_actuator(CoordinateActuator(joint.coordinates[0], force, name="push"))
    return model


def test_minimum_time_on_a_slider_is_bang_bang():
    # rest to rest over D with |F| <= Fmax: t_f = 2 sqrt(D m / Fmax)
    model = slider_model()
    problem = ocp.OptimalControlProblem(model, ocp.FreeTime(0.1, 3.0, 1.0), intervals=40)
    assert problem.bounds["rail_z.value"] == (-0.1, 1.0)       # the coordinate's range
    assert problem.physical_bounds["push.control"] == (-1.0, 1.0)   # the control range
    for name, start, end in (("rail_z.value", 0.0, 0.8), ("rail_z.speed", 0.0, 0.0)):
        problem.set_initial(name, start)
        problem.set_final(name, end)
    problem.minimize_final_time()
    solution = problem.solve(quiet=True)
    assert solution.t_final == pytest.approx(2 * math.sqrt(0.8 * 2.0 / 10.0), rel=2e-3)
    early = solution.time_of("push.control") < 0.3
    assert np.all(solution["push.control"][early] > 0.99)


def test_range_bounds_hold_in_the_solution():
    model = slider_model()
    problem = ocp.OptimalControlProblem(model, 1.0, intervals=30)
    problem.set_initial("rail_z.value", 0.0)
    problem.set_initial("rail_z.speed", 0.0)
    # push towards 2 m; the range stops the block at 1 m
    times = np.linspace(0, 1, 11)
    problem.track("rail_z.value", times, 2 * times, weight=1.0)
    solution = problem.solve(quiet=True)
    assert np.max(solution["rail_z.value"]) <= 1.0 + 1e-8
    assert np.max(solution["rail_z.value"]) == pytest.approx(1.0, abs=1e-6)


def pendulum(torque=2.0):
    model = MechModel("pendulum")
    model.set_gravity(0, -G, 0)
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.02, 0.001, 0.02)))
    joint = model.add_joint(HingeJoint("pin", None, rod, location_in_child=(0, 0.25, 0)))
    model.add_frame_marker(FrameMarker("tip", 0.0, -0.25, 0.0), rod)
    model.add_actuator(CoordinateActuator(joint.coordinates[0], torque, name="motor"))
    return model


def test_tracking_a_marker_recovers_the_torque():
    # simulate a known torque, then find it again from the tip marker's trajectory
    def motor(t):
        return 0.3 * math.sin(3 * t)

    truth_model = pendulum()
    motor_actuator = truth_model.actuators()[0]

    class Drive:
        def apply(self, t0, t1):
            motor_actuator.set_control(motor(t1))

    truth_model.add_controller(Drive())
    truth = simulate(truth_model, 2.0, h=0.002, integrator="radau_iia")
    problem = ocp.OptimalControlProblem(pendulum(), 2.0, intervals=40)
    problem.set_initial("pin_theta.value", 0.0)
    problem.set_initial("pin_theta.speed", 0.0)
    for k, axis in enumerate("xy"):
        problem.track(f"tip.position.{axis}", truth.t, truth["tip.position"][:, k],
                      weight=1e4)
    problem.minimize_effort(weight=1e-6)
    solution = problem.solve(quiet=True, tolerance=1e-8)
    t = solution.time_of("motor.control")
    inner = (t > 0.1) & (t < 1.9)
    expected = np.array([motor(s) for s in t])
    # measured: 1.1e-3 (Hermite-Simpson, 40 intervals) on a torque of amplitude 0.3
    assert np.max(np.abs(solution["motor.control"][inner] - expected[inner])) <= 3e-3
    angle = np.interp(solution.time_of("pin_theta.value"), truth.t, truth["pin_theta.value"])
    assert np.ptp(angle) > 0.5                                   # a real swing
    assert np.max(np.abs(solution["pin_theta.value"] - angle)) <= 1e-4


def test_tracking_with_a_free_final_time():
    """Track z(t) = 0.2 t^2 (constant force 0.8 N, control 0.08) to z = 0.8: the
    reference is met exactly only for t_f = 2 s (the points' times are symbolic)."""
    model = slider_model()
    problem = ocp.OptimalControlProblem(model, ocp.FreeTime(0.5, 3.0, 1.0), intervals=30)
    times = np.linspace(0.0, 3.0, 61)
    problem.track("rail_z.value", times, 0.2 * times ** 2)
    for name, value in (("rail_z.value", 0.0), ("rail_z.speed", 0.0)):
        problem.set_initial(name, value)
    problem.set_final("rail_z.value", 0.8)
    solution = problem.solve(quiet=True)
    assert solution.t_final == pytest.approx(2.0, rel=1e-3)
    t = solution.time_of("rail_z.value")
    assert np.max(np.abs(solution["rail_z.value"] - 0.2 * t ** 2)) < 5e-4   # samples 0.05 s apart
