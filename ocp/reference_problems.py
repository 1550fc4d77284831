"""Reference problems from the literature and from OpenSim Moco's examples,
built on symmuscle's materials, for tests, benchmarks and as templates."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from symmuscle.dae import ImplicitDAE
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


def hanging_muscle_dae(muscle: DeGrooteFregly2016AxialMuscle | None = None, mass: float = 0.5,
                       gravity: float = 9.81) -> ImplicitDAE:
    """A mass hanging from a DeGrooteFregly2016 muscle (Moco's exampleHangingMuscle).

    Gravity pulls the body along +x, away from the muscle's origin at x = 0;
    the muscle path length is the body's ``height`` (its x coordinate).
    States: height, speed, activation, normalized tendon force; control:
    excitation.  The muscle uses De Groote's implicit tendon-force form: the
    residual row of the tendon force is the muscle-tendon equilibrium with
    the fibre velocity implied by the tendon force rate.
    """
    muscle = muscle or hanging_muscle_material()
    x = ca.SX.sym("x", 4)
    xdot = ca.SX.sym("xdot", 4)
    e = ca.SX.sym("excitation")
    height, speed, activation, ft = x[0], x[1], x[2], x[3]
    tendon_force = muscle.max_iso_force * ft
    residual = ca.vertcat(
        xdot[0] - speed,
        mass * xdot[1] - (mass * gravity - tendon_force),
        xdot[2] - muscle.activation_derivative(e, activation),
        muscle.implicit_tendon_force_residual(height, speed, ft, xdot[3], activation),
    )
    lm = muscle.muscle_length_from_tendon_force(height, ft)
    outputs = {
        "tendon_force": tendon_force,
        "fibre_length": muscle.fibre_length(lm),
        "normalized_fibre_velocity": muscle.normalized_fibre_velocity(
            height, lm, muscle.muscle_velocity_from_tendon_force_rate(height, speed, ft, xdot[3])),
    }
    return ImplicitDAE(
        x=x, xdot=xdot, u=e, residual=residual,
        state_names=["height", "speed", "activation", "normalized_tendon_force"],
        control_names=["excitation"], outputs=outputs,
        initial_state=[0.15, 0.0, 0.5, 0.5], control_bounds={"excitation": (0.0, 1.0)})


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
    :class:`~symmuscle.model.MechModel` with a fixed ``origin`` particle at
    x = 0, a ``mass`` particle at x = 0.15 m and gravity along +x, joined by
    the Muscle ``muscle`` (the material of :func:`hanging_muscle_material`
    with De Groote's normalized-tendon-force state, and activation dynamics
    with 15/60 ms time constants)."""
    from symmuscle.model import MechModel, Muscle, Particle

    material = (muscle or hanging_muscle_material()).copy()
    material.tendon_force_state = True
    model = MechModel("hanging_muscle")
    model.set_gravity(gravity, 0, 0)
    origin = model.add_particle(Particle("origin", 1.0, 0.0, 0.0, 0.0))
    origin.set_dynamic(False)
    body = model.add_particle(Particle("mass", mass, 0.15, 0.0, 0.0))
    actuator = Muscle("muscle")
    actuator.set_material(material)
    actuator.activation_dynamics = True
    actuator.activation_time_constant = material.activation_time_constant
    actuator.deactivation_time_constant = material.deactivation_time_constant
    actuator.activation_smoothing = material.activation_dynamics_smoothing
    actuator.set_excitation(0.5)
    model.attach_axial_spring(origin, body, actuator)
    return model


#: Variable names of the two ways to build the hanging muscle.
HANGING_MUSCLE_NAMES = {
    "components": {"height": "mass.position.x", "speed": "mass.velocity.x",
                   "activation": "muscle.activation", "excitation": "muscle.excitation",
                   "normalized_tendon_force": "muscle.normalized_tendon_force",
                   "length": "muscle.length", "length_rate": "muscle.length_rate"},
    "dae": {"height": "height", "speed": "speed", "activation": "activation",
            "excitation": "excitation", "normalized_tendon_force": "normalized_tendon_force",
            "length": "height", "length_rate": "speed"},
}


def hanging_muscle_problem(intervals: int = 25,
                           transcription: str | Transcription = "hermite_simpson",
                           muscle: DeGrooteFregly2016AxialMuscle | None = None,
                           built_from: str = "components") -> OptimalControlProblem:
    """Moco's exampleHangingMuscle as an :class:`OptimalControlProblem`:
    raise the mass from 0.15 m to 0.14 m, at rest at both ends, in minimum
    time t_f in [0.05, 1] s, with excitation in [0.01, 1], the initial
    activation equal to the initial excitation, and a 0.001-weighted cost on
    the initial velocity-equilibrium residual.

    ``built_from='components'`` (default) builds the model from
    :func:`hanging_muscle_model` through ``model.dae()``, the path users
    take (variables ``mass.position.x``, ``muscle.excitation``, ...; the
    mass starts at rest on the x axis and stays there); ``'dae'`` uses the hand-written
    four-state :func:`hanging_muscle_dae` (``height``, ``excitation``, ...).
    Both have the same optimum.  ``HANGING_MUSCLE_NAMES[built_from]`` maps
    the role names to the variable names."""
    if built_from not in HANGING_MUSCLE_NAMES:
        raise ValueError(f"built_from must be one of {sorted(HANGING_MUSCLE_NAMES)}, "
                         f"got {built_from!r}")
    muscle = muscle or hanging_muscle_material()
    names = HANGING_MUSCLE_NAMES[built_from]
    model = hanging_muscle_model(muscle) if built_from == "components" else \
        hanging_muscle_dae(muscle)
    problem = OptimalControlProblem(model, t_final=FreeTime(0.05, 1.0), intervals=intervals,
                                    transcription=transcription)
    if built_from == "components":
        for coordinate in "yz":                # no force acts across the x axis
            problem.set_initial(f"mass.position.{coordinate}", 0.0)
            problem.set_initial(f"mass.velocity.{coordinate}", 0.0)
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
        lambda v: rate(v[names["length"]], v[names["length_rate"]],
                       v[names["normalized_tendon_force"]],
                       v.derivative(names["normalized_tendon_force"]),
                       v[names["activation"]]) ** 2,
        at="initial", weight=0.001, name="initial_velocity_equilibrium")
    problem.minimize_final_time()
    return problem
