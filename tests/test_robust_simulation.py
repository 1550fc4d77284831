"""The simulator cannot pass by mistake: NaN and inf are failures, the
tolerance follows the residual's scale, and a failed run hands back what it
computed (symmuscle.simulation.simulate / integrators)."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symmuscle.demos import build_rigid_body_spring, build_simple_muscle
from symmuscle.model import AxialSpring, Controller, MechModel, Particle
from symmuscle.materials import LinearAxialMaterial
from symmuscle.simulation import SimulationError, SimulationResult, Simulator, simulate
from symmuscle.simulation.integrators import finite_norm

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def scaled_rigid_body_spring(scale):
    """RigidBodySpring with mass, inertia, stiffness and damping times ``scale``
    (and gravity unchanged): the same motion with forces ``scale`` times larger."""
    model = build_rigid_body_spring(20.0 * scale, 10.0 * scale)
    box = model.rigid_bodies()[0]
    box.set_inertia(box.mass * scale, box.get_inertia() * scale)
    return model


def falling_particle(rest_length=0.0, prescribed=None):
    """A 1 kg particle on a linear spring (stiffness 10) from a fixed point."""
    model = MechModel("fall")
    anchor = model.add_particle(Particle("anchor", 1.0, 0, 0, 0))
    anchor.set_dynamic(False)
    if prescribed is not None:
        anchor.set_prescribed_motion(prescribed)
    mass = model.add_particle(Particle("mass", 1.0, 0, 0, -0.5))
    spring = AxialSpring("spring", rest_length)
    spring.set_material(LinearAxialMaterial(10.0, 0.5))
    model.attach_axial_spring(anchor, mass, spring)
    return model


# -- NaN and inf are failures ------------------------------------------------------
def test_finite_norm_sees_nan_and_inf_which_norm_inf_skips():
    x = ca.MX.sym("x", 3)
    norms = ca.Function("norms", [x], [ca.norm_inf(x), finite_norm(x)])
    plain, finite = norms(ca.DM([1.0, math.nan, 2.0]))
    assert float(plain) == 2.0 and math.isnan(float(finite))   # norm_inf skips NaN
    assert math.isnan(float(norms(ca.DM([1.0, math.inf, 2.0]))[1]))
    assert float(norms(ca.DM([1.0, -3.0, 2.0]))[1]) == 3.0


@pytest.mark.parametrize("excitation", [math.nan, math.inf])
def test_non_finite_excitation_is_refused_before_stepping(excitation):
    model = build_simple_muscle(0.0)
    model.get("mus")._excitation = excitation     # past the clamp in set_excitation
    with pytest.raises(ValueError, match=r"mus\.excitation = (nan|inf)"):
        simulate(model, 0.1, 0.01)


def test_nan_excitation_from_the_command_line_fails_and_writes_nothing(tmp_path):
    from symmuscle.__main__ import main

    with pytest.raises((ValueError, SystemExit)) as failure:
        main(["demo", "simple_muscle", "--out", str(tmp_path), "--t-final", "0.2",
              "--excitation", "nan"])
    if isinstance(failure.value, SystemExit):
        assert failure.value.code not in (0, None)
    assert not (tmp_path / "simple_muscle.csv").exists()


def test_nan_rest_length_is_refused_by_the_spring():
    with pytest.raises(ValueError, match="rest_length"):
        falling_particle(rest_length=math.nan)


def test_nan_from_the_start_is_refused_before_the_first_step():
    """A driven point that is NaN from t = 0 (nothing a component can refuse)."""
    with pytest.raises(ValueError, match="initial outputs .* are not finite"):
        simulate(falling_particle(prescribed=lambda t: [t * ca.DM.nan(), 0, 0]), 1.0, 0.01)


SIMULATOR = Simulator(falling_particle(), 0.01)


@settings(max_examples=20, deadline=None)
@given(value=NON_FINITE, index=st.integers(0, 5))
def test_non_finite_initial_state_is_refused(value, index):
    """Components refuse NaN positions themselves; the simulator checks the
    state it starts from too (here set directly)."""
    x0 = SIMULATOR.x0.copy()
    SIMULATOR.x0[index] = value
    name = SIMULATOR.dae.state_names[index].replace(".", r"\.")
    try:
        with pytest.raises(ValueError, match=f"{name} = "):
            SIMULATOR.run(0.1)
    finally:
        SIMULATOR.x0 = x0


def test_infinite_damping_is_a_failure_not_a_frozen_body():
    model = falling_particle()
    with pytest.raises((SimulationError, ValueError)):
        model.get("spring").material.damping = math.inf     # refused as a property, or
        simulate(model, 0.5, 0.01)                           # a failed step, never a result


@pytest.mark.parametrize("t_bad", [0.305, 1.37])
def test_nan_in_the_middle_of_a_batched_run_keeps_the_steps_before(t_bad):
    """A driven point whose motion turns NaN at t_bad (symbolic, batched in CasADi)."""
    def motion(t):
        return [ca.if_else(t > t_bad, ca.DM.nan(), 0.0), 0, 0]

    clean = simulate(falling_particle(), 2.0, 0.01)
    with pytest.raises(SimulationError, match="not finite") as failure:
        simulate(falling_particle(prescribed=motion), 2.0, 0.01)
    error = failure.value
    k = clean.index(error.time)
    assert error.time == pytest.approx(math.floor(t_bad * 100) / 100)
    assert isinstance(error.result, SimulationResult)
    assert error.result.t[-1] == error.time and len(error.result.t) == k + 1
    np.testing.assert_array_equal(error.result.states, clean.states[:k + 1])
    np.testing.assert_array_equal(error.result["mass.position"], clean["mass.position"][:k + 1])
    assert error.state["mass.position.z"] == clean.states[k][clean.state_names.index(
        "mass.position.z")]


class LateNaNExcitation(Controller):
    """Sets the excitation to 0.2 before t = 0.5 and NaN from then on (directly,
    past any clamping or checking of Muscle.set_excitation)."""

    def __init__(self, muscle):
        self.muscle, self.name = muscle, "late_nan"

    def apply(self, t0, t1):
        self.muscle._excitation = 0.2 if t1 < 0.5 else math.nan


def test_nan_set_by_a_python_controller_keeps_the_steps_before():
    model = build_simple_muscle(0.2)
    model.add_controller(LateNaNExcitation(model.get("mus")))
    with pytest.raises(SimulationError, match="non-finite inputs") as failure:
        simulate(model, 1.0, 0.01)
    error = failure.value
    assert error.time == pytest.approx(0.49) and error.step[1] == pytest.approx(0.5)
    assert error.result.t[-1] == pytest.approx(0.49)
    assert np.all(np.isfinite(error.result.states))
    np.testing.assert_allclose(error.result["mus.excitation"], 0.2)


def test_a_failed_run_keeps_its_results_and_probes():
    # a constant 10 N pull outweighs the box: the marker is drawn into the fixed point
    with pytest.raises(SimulationError) as failure:
        simulate(build_simple_muscle(1.0), 5.0, 0.01)
    error = failure.value
    result = error.result
    assert result.t[-1] == error.time > 0
    assert result.stats["n_steps"] == len(result.t) - 1
    assert np.all(np.isfinite(result.states))
    reference = simulate(build_simple_muscle(1.0), error.time, 0.01)
    np.testing.assert_allclose(result["box.position"], reference["box.position"], rtol=0,
                               atol=1e-12)


# -- the tolerance follows the scale ----------------------------------------------
@pytest.mark.parametrize("scale", [1e4, 1e6, 1e8])
def test_large_forces_do_not_fail(scale):
    """Forces 1e4..1e8 times those of RigidBodySpring: an absolute 1e-10 on N
    was below their rounding; the motion is the same."""
    reference = simulate(scaled_rigid_body_spring(1.0), 1.0, 0.01)
    result = simulate(scaled_rigid_body_spring(scale), 1.0, 0.01)
    np.testing.assert_allclose(result["box.position"], reference["box.position"], rtol=0,
                               atol=1e-12)


@pytest.mark.parametrize("h", [1e-5, 1e-7])
def test_small_steps_do_not_fail(h):
    """(x1 - x0)/h rounds to eps |x| / h, above an absolute 1e-10 for h <= 1e-5."""
    reference = simulate(build_rigid_body_spring(), 0.01, 0.01 / 20)
    result = simulate(build_rigid_body_spring(), 200 * h, h)
    assert result.stats["n_steps"] == 200
    assert np.all(np.isfinite(result.states))
    # the box starts at rest: over a tiny time it barely moves, and falls with g
    drop = reference["box.position"][0, 2] - result["box.position"][-1, 2]
    assert drop == pytest.approx(0.5 * 9.8 * (200 * h) ** 2, rel=0.05)


def test_unconverged_steps_still_fail_at_unit_scale():
    """The relative rule keeps the absolute tolerance for unit-scale rows: one
    Newton iteration on a nonlinear step is not enough."""
    with pytest.raises(SimulationError, match="did not converge"):
        Simulator(build_simple_muscle(0.3), 0.05, max_iter=1).run(0.5)
