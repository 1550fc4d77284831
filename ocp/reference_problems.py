"""Reference problems from the literature and from OpenSim Moco's examples,
built on symmuscle's materials, for tests, benchmarks and as templates."""

from __future__ import annotations

import casadi as ca

from symmuscle.dae import ImplicitDAE
from symmuscle.materials import DeGrooteFregly2016AxialMuscle

from .problem import FreeTime, OptimalControlProblem


def hanging_muscle_material():
    """The muscle of Moco's exampleHangingMuscle: Fo 30 N, lo 0.10 m,
    T 0.05 m, tendon strain 0.10 at Fo, fibre damping 0.01, Vmax 10 lo/s,
    pennation 0.10 rad."""
    muscle = DeGrooteFregly2016AxialMuscle(30.0, 0.10, 0.05, 0.10)
    muscle.tendon_strain_at_one_norm_force = 0.10
    muscle.fibre_damping = 0.01
    muscle.max_contraction_velocity = 10.0
    return muscle


def hanging_muscle_dae(muscle=None, mass=0.5, gravity=9.81):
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


def linearized_equilibrium_rate(muscle):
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


def hanging_muscle_problem(intervals=25, transcription="hermite_simpson", muscle=None):
    """Moco's exampleHangingMuscle as an :class:`OptimalControlProblem`:
    raise the mass from 0.15 m to 0.14 m, at rest at both ends, in minimum
    time t_f in [0.05, 1] s, with excitation in [0.01, 1], the initial
    activation equal to the initial excitation, and a 0.001-weighted cost on
    the initial velocity-equilibrium residual."""
    muscle = muscle or hanging_muscle_material()
    dae = hanging_muscle_dae(muscle)
    problem = OptimalControlProblem(dae, t_final=FreeTime(0.05, 1.0), intervals=intervals,
                                    transcription=transcription)
    problem.set_bounds("height", 0.14, 0.16)
    problem.set_initial("height", 0.15)
    problem.set_final("height", 0.14)
    problem.set_bounds("speed", -1, 1)
    problem.set_initial("speed", 0)
    problem.set_final("speed", 0)
    problem.set_bounds("excitation", 0.01, 1)
    problem.set_bounds("activation", 0.0, 1.0)
    problem.set_bounds("normalized_tendon_force", 0.0, 5.0)
    problem.add_initial_constraint(lambda v: v["activation"] - v["excitation"])
    rate = linearized_equilibrium_rate(muscle)
    problem.add_endpoint_cost(
        lambda v: rate(v["height"], v["speed"], v["normalized_tendon_force"],
                       v.derivative("normalized_tendon_force"), v["activation"]) ** 2,
        at="initial", weight=0.001, name="initial_velocity_equilibrium")
    problem.minimize_final_time()
    return problem
