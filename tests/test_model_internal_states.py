"""Internal states of springs in the model DAE: first-order activation
dynamics and De Groote's normalized-tendon-force state."""

import casadi as ca
import numpy as np
import pytest

import ocp
from symmuscle.materials import (DeGrooteFregly2016AxialMuscle, Millard2012AxialMuscle,
                                 SimpleAxialMuscle)
from symmuscle.model import ExcitationController, MechModel, Muscle, Particle
from symmuscle.simulation import simulate

import reference as ref


def hanging_mass(material, activation_dynamics=False, excitation=0.5):
    """A 0.5 kg particle hanging 0.15 m below a fixed point from one muscle."""
    mech = MechModel("hang")
    mech.set_gravity(0, 0, -9.81)
    top = mech.add_particle(Particle("top", 1.0, 0, 0, 0))
    top.set_dynamic(False)
    mass = mech.add_particle(Particle("mass", 0.5, 0, 0, -0.15))
    muscle = Muscle("mus")
    muscle.set_material(material)
    muscle.activation_dynamics = activation_dynamics
    muscle.set_excitation(excitation)
    mech.attach_axial_spring(top, mass, muscle)
    return mech


def dgf(tendon_force_state):
    m = DeGrooteFregly2016AxialMuscle(30.0, 0.10, 0.05, 0.10)
    m.tendon_strain_at_one_norm_force = 0.10
    m.fibre_damping = 0.01
    m.tendon_force_state = tendon_force_state
    return m


def test_activation_state_follows_first_order_dynamics():
    mech = hanging_mass(SimpleAxialMuscle(100.0, 5.0, 10.0), activation_dynamics=True,
                        excitation=1.0)
    assert mech.dae().state_names[-1] == "mus.activation"
    mech.get("mus").set_activation(0.0)            # start relaxed, excitation 1
    assert mech.dae().x0[-1] == 0.0
    result = simulate(mech, 0.1, 0.0005, "radau_iia", tol=1e-8)
    # reference: the activation ODE alone, integrated by CVODES
    a = ca.SX.sym("a")
    ode = ref.degroote_activation_rate(1.0, a, tanh=ca.tanh)
    integrate = ca.integrator("act", "cvodes", {"x": a, "ode": ode}, 0.0,
                              list(result.t[1:]), {"abstol": 1e-12, "reltol": 1e-12})
    reference = np.asarray(integrate(x0=0.0)["xf"]).ravel()
    simulated = result["mus.activation"][1:]
    assert simulated == pytest.approx(reference, abs=1e-6)
    assert simulated[-1] > 0.95          # ~tau_a (0.5 + 1.5 a) time constant


def test_activation_dynamics_changes_the_force_only_through_the_activation():
    plain = hanging_mass(SimpleAxialMuscle(100.0, 5.0, 10.0), excitation=0.3).dae()
    dynamic = hanging_mass(SimpleAxialMuscle(100.0, 5.0, 10.0), activation_dynamics=True,
                           excitation=0.3).dae()
    assert dynamic.states.size == plain.states.size + 1
    x = dynamic.x0
    assert x[-1] == pytest.approx(0.3)         # initial activation = excitation
    y_plain = plain.evaluate_outputs(plain.x0)
    y_dynamic = dynamic.evaluate_outputs(x)
    assert y_dynamic["mus.force"] == pytest.approx(y_plain["mus.force"], rel=1e-14)


def test_tendon_force_state_matches_the_muscle_length_formulation():
    results = {}
    for state in (False, True):
        mech = hanging_mass(dgf(state), excitation=0.4)
        results[state] = simulate(mech, 0.2, 0.001, "radau_iia")
    assert "mus.normalized_tendon_force" in results[True].names()
    assert "mus.muscle_length" in results[False].names()
    f_lm, f_ft = results[False]["mus.force"], results[True]["mus.force"]
    assert f_ft == pytest.approx(f_lm, rel=1e-6, abs=1e-8)
    z_lm = results[False]["mass.position"][:, 2]
    z_ft = results[True]["mass.position"][:, 2]
    assert z_ft == pytest.approx(z_lm, abs=1e-9)
    assert np.ptp(z_lm) > 1e-3                     # the mass really moves


def test_rigid_tendon_muscles_in_an_optimal_control_problem():
    mech = MechModel("pair")
    mech.set_gravity(0, 0, 0)
    left = mech.add_particle(Particle("left", 1.0, 0, 0, 0))
    right = mech.add_particle(Particle("right", 1.0, 0.4, 0, 0))
    left.set_dynamic(False)
    right.set_dynamic(False)
    mass = mech.add_particle(Particle("mass", 1.0, 0.2, 0, 0))
    for name, anchor in (("a", left), ("b", right)):
        material = Millard2012AxialMuscle(200.0, 0.15, 0.05, 0.0)
        material.rigid_tendon = True
        muscle = Muscle(name)
        muscle.set_material(material)
        mech.attach_axial_spring(anchor, mass, muscle)
    problem = ocp.OptimalControlProblem(mech, t_final=0.5, intervals=30)
    for c in "xyz":
        problem.set_initial(f"mass.velocity.{c}", 0.0).set_final(f"mass.velocity.{c}", 0.0)
    problem.set_initial("mass.position.x", 0.2).set_final("mass.position.x", 0.22)
    problem.set_initial("mass.position.y", 0.0).set_initial("mass.position.z", 0.0)
    problem.minimize_effort()
    solution = problem.solve(quiet=True)
    assert solution.success
    assert solution["mass.position.x"][-1] == pytest.approx(0.22, abs=1e-8)
    # the simulator, driven by the optimal excitations, reproduces the motion
    for name in ("a", "b"):
        t, e = solution.time_of(f"{name}.excitation"), solution[f"{name}.excitation"]
        mech.add_controller(ExcitationController(
            mech.get(name), lambda time, t=t, e=e: float(np.interp(time, t, e))))
    result = simulate(mech, 0.5, 0.0005, "radau_iia")
    x_sim = result["mass.position"][:, 0]
    x_ocp = np.interp(result.t, solution.time_of("mass.position.x"), solution["mass.position.x"])
    assert np.max(np.abs(x_sim - x_ocp)) < 2e-4
    assert x_sim[-1] == pytest.approx(0.22, abs=2e-4)


@pytest.mark.parametrize("tendon_force_state", [False, True])
def test_initial_muscle_length_is_the_equilibrium_at_the_initial_activation(tendon_force_state):
    """With activation dynamics the force is made with the activation state, so
    the initial zero-velocity equilibrium is taken at the initial activation
    (0.1 here), not at the excitation (0.8)."""
    material = Millard2012AxialMuscle(100.0, 0.1, 0.05, 0.1) if not tendon_force_state \
        else dgf(True)
    mech = hanging_mass(material, activation_dynamics=True, excitation=0.8)
    mech.get("mus").set_activation(0.1)
    dae = mech.dae()
    x0 = dae.x0
    assert x0[dae.state_names.index("mus.activation")] == 0.1
    at = {a: float(material.compute_lm_with_constant_vm(0.15, 0.0, a)) for a in (0.1, 0.8)}
    assert abs(at[0.1] - at[0.8]) > 1e-4                 # the two equilibria differ
    if tendon_force_state:
        ft = x0[dae.state_names.index("mus.normalized_tendon_force")]
        expected = float(material.tendon_force(0.15, ca.DM(at[0.1]))) / material.max_iso_force
        assert ft == pytest.approx(expected, rel=1e-12)
    else:
        assert x0[dae.state_names.index("mus.muscle_length")] == pytest.approx(at[0.1], rel=1e-12)
