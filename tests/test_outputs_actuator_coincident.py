"""A point-to-point actuator whose points coincide: force and derivatives finite."""

import casadi as ca
import numpy as np

from symmuscle.model import FrameMarker, HingeJoint, MechModel, Particle, RigidBody
from symmuscle.model.actuators import PointToPointActuator


def test_point_to_point_actuator_is_finite_where_its_points_coincide():
    model = MechModel("p2p")
    model.set_gravity(0, 0, 0)
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.1, 0.1, 0.1)))
    model.add_joint(HingeJoint("pin", None, rod))
    anchor = model.add_particle(Particle("anchor", 1.0, 0.0, 0.5, 0.0))   # at the tip
    anchor.set_dynamic(False)
    tip = model.add_frame_marker(FrameMarker("tip", 0.0, 0.5, 0.0), rod)
    model.add_actuator(PointToPointActuator(anchor, tip, 20.0, name="pull")).set_control(0.5)
    dae = model.dae()
    residual, jac = ca.Function("r", [dae.xdot, dae.x, dae.u, dae.p, dae.t],
                                [dae.residual, ca.jacobian(dae.residual, dae.x)])(
        np.zeros(2), np.zeros(2), dae.read_inputs(), dae.read_parameters(), 0.0)
    assert np.all(np.isfinite(np.asarray(residual))), residual
    assert np.all(np.isfinite(np.asarray(jac))), jac
    out = dae.evaluate_outputs(np.zeros(2))
    assert out["pull.length"] == 0.0 and out["pull.force"] == 10.0
    # away from the coincidence the length is still |x1 - x0|
    out = dae.evaluate_outputs(np.array([np.pi / 2, 0.0]))
    assert out["pull.length"] == np.linalg.norm(out["tip.position"] - [0.0, 0.5, 0.0])
