"""Reference problems from the literature and from OpenSim Moco's examples,
built on symmuscle's materials, for tests, benchmarks and as templates."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from symmuscle.materials import DeGrooteFregly2016AxialMuscle

from .problem import FreeTime, OptimalControlProblem
from .transcriptions import Transcription

if TYPE_CHECKING:
    from symmuscle.model import MechModel


def hanging_muscle_material() -> DeGrooteFregly2016AxialMuscle:
    """The muscle of Moco's exampleHangingMuscle: Fo 30 N, lo 0.10 m,
    T 0.05 m, tendon strain 0.10 at Fo, fibre damping 0.01, Vmax 10 lo/s,
    pennation 0.10 rad."""
    muscle = DeGrooteFregly2016AxialMuscle(30.0, 0.10, 0.05, 0.10)
    muscle.tendon_strain_at_one_norm_force = 0.10
    muscle.fibre_damping = 0.01
    muscle.max_contraction_velocity = 10.0
    return muscle


def hanging_muscle_equations(muscle: DeGrooteFregly2016AxialMuscle | None = None,
                             mass: float = 0.5, gravity: float = 9.81) -> ca.Function:
    """The four equations of Moco's hanging muscle written out by hand, as
    ``F(xdot, x, excitation)`` with the states of :func:`hanging_muscle_model`
    in its order (height, speed, activation, normalized tendon force): the
    independent reference the component-built residual is tested against,
    and the residual of the benchmark's hand-written NLP.  The tendon-force
    row is De Groote's implicit muscle-tendon equilibrium with the fibre
    velocity implied by the tendon force rate; the muscle length is the
    height."""
    muscle = muscle or hanging_muscle_material()
    x, xdot, excitation = ca.SX.sym("x", 4), ca.SX.sym("xdot", 4), ca.SX.sym("excitation")
    height, speed, activation, ft = x[0], x[1], x[2], x[3]
    residual = ca.vertcat(
        xdot[0] - speed,
        mass * xdot[1] - (mass * gravity - muscle.max_iso_force * ft),
        xdot[2] - muscle.activation_derivative(excitation, activation),
        muscle.implicit_tendon_force_residual(height, speed, ft, xdot[3], activation))
    return ca.Function("hanging_muscle_equations", [xdot, x, excitation], [residual],
                       ["xdot", "x", "excitation"], ["F"])


def linearized_equilibrium_rate(muscle: DeGrooteFregly2016AxialMuscle) -> ca.Function:
    """Rate of the linearized muscle-tendon equilibrium residual (Millard et
    al. 2013, eq. A6), K_m vm - K_t (ldot - vm), with the stiffnesses of the
    muscle along the tendon (dFm/dlm at fixed vm) and of the tendon, as a
    ``casadi.Function`` of (l, ldot, ft, dft, activation).  It is zero when the
    muscle starts in velocity equilibrium (Moco's
    MocoInitialVelocityEquilibriumDGFGoal)."""
    l, ldot, ft, dft, a = (ca.SX.sym(n) for n in ("l", "ldot", "ft", "dft", "a"))
    lm_symbol, vm_symbol, ltn_symbol = ca.SX.sym("lm"), ca.SX.sym("vm"), ca.SX.sym("ltn")
    stiffness = ca.Function("muscle_stiffness", [l, lm_symbol, vm_symbol, a], [ca.jacobian(
        muscle.muscle_force(l, lm_symbol, vm_symbol, a), lm_symbol)])
    slope = ca.Function("tendon_slope", [ltn_symbol], [ca.jacobian(
        muscle.tendon_force_length(ltn_symbol), ltn_symbol)])
    lm = muscle.muscle_length_from_tendon_force(l, ft)
    vm = muscle.muscle_velocity_from_tendon_force_rate(l, ldot, ft, dft)
    tendon_stiffness = muscle.max_iso_force / muscle.tendon_slack_length * slope(
        (l - lm) / muscle.tendon_slack_length)
    rate = stiffness(l, lm, vm, a) * vm - tendon_stiffness * (ldot - vm)
    return ca.Function("linearized_equilibrium_rate", [l, ldot, ft, dft, a], [rate],
                       ["l", "ldot", "ft", "dft", "activation"], ["rate"])


def hanging_muscle_model(muscle: DeGrooteFregly2016AxialMuscle | None = None,
                         mass: float = 0.5, gravity: float = 9.81) -> MechModel:
    """Moco's exampleHangingMuscle built from model components: a
    :class:`~symmuscle.model.MechModel` with a rigid body ``mass`` on the
    SliderJoint ``slider`` (coordinate ``height``, along z, at 0.15 m),
    gravity along +z, and the MultiPointMuscle ``muscle`` from the ground's
    origin to the body's (so its length is the height), with the material
    of :func:`hanging_muscle_material` in De Groote's normalized-tendon-force
    form and activation dynamics with its 15/60 ms time constants.  Its DAE
    has Moco's four states ``height.value``, ``height.speed``,
    ``muscle.activation``, ``muscle.normalized_tendon_force`` and the input
    ``muscle.excitation``."""
    from symmuscle.model import MechModel, MultiPointMuscle, PathPoint, RigidBody, SliderJoint

    material = (muscle or hanging_muscle_material()).copy()
    material.tendon_force_state = True
    model = MechModel("hanging_muscle")
    model.set_gravity(0, 0, gravity)
    body = model.add_rigid_body(RigidBody("mass", mass, (0.01, 0.01, 0.01)))
    slider = model.add_joint(SliderJoint("slider", None, body, coordinates=["height"]))
    slider.coordinates[0].set_value(0.15)
    actuator = MultiPointMuscle("muscle", material=material,
                                points=[PathPoint(None), PathPoint(body)])
    actuator.activation_dynamics = True
    actuator.activation_time_constant = material.activation_time_constant
    actuator.deactivation_time_constant = material.deactivation_time_constant
    actuator.activation_smoothing = material.activation_dynamics_smoothing
    actuator.set_excitation(0.5)
    model.add_axial_spring(actuator)
    return model


#: The hanging muscle's variables by role.
HANGING_MUSCLE_NAMES = {"height": "height.value", "speed": "height.speed",
                        "activation": "muscle.activation", "excitation": "muscle.excitation",
                        "normalized_tendon_force": "muscle.normalized_tendon_force"}


def hanging_muscle_problem(intervals: int = 25,
                           transcription: str | Transcription = "hermite_simpson",
                           muscle: DeGrooteFregly2016AxialMuscle | None = None
                           ) -> OptimalControlProblem:
    """Moco's exampleHangingMuscle as an :class:`OptimalControlProblem` on
    :func:`hanging_muscle_model` (through ``model.dae()``; the model also
    gives the coordinate's units): raise the mass from 0.15 m to
    0.14 m, at rest at both ends, in minimum time t_f in [0.05, 1] s, with
    excitation in [0.01, 1], the initial activation equal to the initial
    excitation, and a 0.001-weighted cost on the initial velocity-equilibrium
    residual.  ``HANGING_MUSCLE_NAMES`` maps the roles to the variable names."""
    muscle = muscle or hanging_muscle_material()
    names = HANGING_MUSCLE_NAMES
    problem = OptimalControlProblem(hanging_muscle_model(muscle), t_final=FreeTime(0.05, 1.0),
                                    intervals=intervals, transcription=transcription)
    problem.set_bounds(names["height"], 0.14, 0.16)
    problem.set_initial(names["height"], 0.15)
    problem.set_final(names["height"], 0.14)
    problem.set_bounds(names["speed"], -1, 1)
    problem.set_initial(names["speed"], 0)
    problem.set_final(names["speed"], 0)
    problem.set_bounds(names["excitation"], 0.01, 1)
    problem.set_bounds(names["activation"], 0.0, 1.0)
    problem.set_bounds(names["normalized_tendon_force"], 0.0, 5.0)
    problem.add_initial_constraint(lambda v: v[names["activation"]] - v[names["excitation"]])
    rate = linearized_equilibrium_rate(muscle)
    problem.add_endpoint_cost(
        lambda v: rate(v[names["height"]], v[names["speed"]],
                       v[names["normalized_tendon_force"]],
                       v.derivative(names["normalized_tendon_force"]),
                       v[names["activation"]]) ** 2,
        at="initial", weight=0.001, name="initial_velocity_equilibrium")
    problem.minimize_final_time()
    return problem
