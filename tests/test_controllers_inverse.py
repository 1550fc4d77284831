"""Inverse force: closed form vs safeguarded Newton, round trips through the
forward laws, clamping, the model-level controller, and the generated C."""

import numpy as np
import pytest

import symmuscle as sm
from symmuscle.controllers import (InverseForce, InverseForceController, build_compliant_model,
                                   build_demo_model, read_state)

import controllers_support as support

RNG = np.random.default_rng(11)


def forward(material, l, ldot, a):
    return float(material.compute_f(l, ldot, 0.0, a))


def direct_samples(label, count=40):
    """(l, ldot, a) where the material has active force."""
    l_range = {"simple": (0.5, 1.5), "peck": (1.05, 1.45), "blemker": (0.7, 1.3)}.get(
        label, (0.55, 0.8))
    return [(RNG.uniform(*l_range), RNG.uniform(-0.5, 0.5), RNG.uniform(0.02, 0.98))
            for _ in range(count)]


DIRECT = ["millard_rigid", "thelen_rigid", "degroote_rigid", "simple", "peck", "blemker"]
COMPLIANT = ["millard_compliant", "thelen_compliant"]


def test_closed_form_is_detected_symbolically():
    inverses = support.generated().inverses
    linear = {label: inverse.linear for label, inverse in inverses.items()}
    assert linear == {"millard_rigid": True, "thelen_rigid": False, "degroote_rigid": True,
                      "simple": True, "peck": True, "blemker": True,
                      "millard_compliant": True, "thelen_compliant": False}
    assert not inverses["millard_compliant"].function.has_free()


@pytest.mark.parametrize("label", DIRECT)
def test_direct_inverse_round_trip(label):
    inverse = support.generated().inverses[label]
    material = inverse.material
    for l, ldot, a in direct_samples(label):
        force = forward(material, l, ldot, a)
        excitation, tension = inverse(l, ldot, 0.0, force)
        assert tension == pytest.approx(force, rel=1e-11, abs=1e-11)
        slope = forward(material, l, ldot, 1.0) - forward(material, l, ldot, 0.0)
        if abs(slope) > 1e-6:
            assert excitation == pytest.approx(a, abs=1e-9), (l, ldot)


@pytest.mark.parametrize("label", DIRECT)
def test_unreachable_tensions_clamp(label):
    inverse = support.generated().inverses[label]
    material = inverse.material
    for l, ldot, _ in direct_samples(label, 10):
        low, high = forward(material, l, ldot, 0.0), forward(material, l, ldot, 1.0)
        full = 1.0 if high > low else 0.0      # no active force here: excitation 0
        assert inverse(l, ldot, 0.0, high + 1.0) == pytest.approx((full, high), rel=1e-12)
        assert inverse(l, ldot, 0.0, low - 1.0) == pytest.approx((0.0, low), rel=1e-12,
                                                                  abs=1e-12)


@pytest.mark.parametrize("label", COMPLIANT)
def test_compliant_inverse_matches_the_backward_euler_step(label):
    inverse = support.generated().inverses[label]
    step = inverse.material.step_function()
    checked = 0
    while checked < 25:
        l, h, a = RNG.uniform(0.65, 0.75), 0.01, RNG.uniform(0.05, 0.95)
        lm_prev = RNG.uniform(0.47, 0.52)
        lm, force, residual = (float(v) for v in step(l, lm_prev, h, a))
        if abs(residual) > 1e-10 or force <= 1e-6:
            continue        # slack tendon: every small excitation gives this force
        checked += 1
        excitation, lm_found, tension = inverse(l, lm_prev, h, force)
        assert excitation == pytest.approx(a, abs=1e-8)
        assert lm_found == pytest.approx(lm, abs=1e-10)
        assert tension == pytest.approx(force, rel=1e-9)
    # beyond what full excitation reaches in one step: excitation 1, its force reported
    lm, most, _ = (float(v) for v in step(0.7, 0.5, 0.01, 1.0))
    assert inverse(0.7, 0.5, 0.01, most + 5.0) == pytest.approx((1.0, lm, most), rel=1e-9)
    assert inverse(0.7, 0.5, 0.01, -1.0)[0] == 0.0


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="does not depend on the excitation"):
        InverseForce(sm.Millard2012AxialTendon(10, 0.5))
    with pytest.raises(ValueError, match="iterations must be an integer in"):
        InverseForce(sm.SimpleAxialMuscle(1, 0, 1), iterations=0)
    with pytest.raises(ValueError, match="material must be an AxialMaterial"):
        InverseForce("Millard")
    with pytest.raises(ValueError, match="unknown muscles"):
        InverseForceController(build_demo_model(), {"nope": 1.0})


def test_model_controller_gives_the_desired_tension_at_the_current_state():
    model = build_demo_model()
    desired = {"east": 12.0, "west": 3.0, "north": 1e3, "south": -1.0}
    controller = InverseForceController(model, desired)
    dae = controller.dae
    x = dae.x0.copy()
    x[:3], x[3:6] = [0.02, -0.01, 0.0], [0.1, 0.05, 0.0]
    forces = controller.desired_forces(0.0)
    u, tension = (np.asarray(v).ravel() for v in controller.function(x, 0.0, forces))
    values = dae.evaluate_outputs(x, u, controller.parameters, 0.0)
    achieved = np.array([values[f"{name}.force"] for name in controller.muscle_names])
    np.testing.assert_allclose(achieved, tension, rtol=1e-12)
    np.testing.assert_allclose(achieved[:2], [12.0, 3.0], rtol=1e-11)
    assert u[2] == 1.0 and u[3] == 0.0          # out of reach: clamped


def test_model_controller_in_a_simulation_sets_the_excitations():
    model = build_compliant_model()
    controller = model.add_controller(InverseForceController(model, {"left": 30.0,
                                                                     "right": 30.0}))
    result = sm.simulation.simulate(model, 0.2, 0.01)
    assert len(controller.history) == 20
    # isometric-ish balance: equal tensions keep the particle near the middle
    assert abs(result["mass.position"][-1, 0] - 0.3) < 1e-6
    assert result["left.force"][-1] == pytest.approx(30.0, rel=1e-6)
    # what the controllers read is the simulator's state, muscle lengths included
    np.testing.assert_array_equal(read_state(controller.dae, model), result.states[-1])


@support.needs_toolchain
def test_generated_inverses_match_python():
    generated = support.generated()
    compiled = generated.compiled("materials")
    for label, inverse in generated.inverses.items():
        c_function = compiled[inverse.function.name()]
        for _ in range(30):
            if inverse.compliant:
                args = (RNG.uniform(0.6, 0.8), RNG.uniform(0.45, 0.55), 0.01,
                        RNG.uniform(-1, 12))
            else:
                args = (RNG.uniform(0.3, 1.6), RNG.uniform(-1, 1), 0.0, RNG.uniform(-1, 12))
            expected = inverse(*args)
            got = [v.item() for v in c_function(*args)]
            assert got == list(expected), label              # bitwise, as the README says


@support.needs_toolchain
def test_generated_model_inverses_match_python():
    generated = support.generated()
    compiled = generated.compiled("inverse")
    for name, function in generated.functions["inverse"].items():
        n = function.size1_in(0)
        for _ in range(20):
            controller_x = np.zeros(n)
            if name.startswith("demo"):
                controller_x[:3] = RNG.uniform(-0.03, 0.03, 3)
                controller_x[3:6] = RNG.uniform(-0.3, 0.3, 3)
            else:
                controller_x[:3] = [0.3 + RNG.uniform(-0.02, 0.02), 0, 0]
                controller_x[3:6] = [RNG.uniform(-0.3, 0.3), 0, 0]
                controller_x[6:] = RNG.uniform(0.09, 0.11, 2)
            forces = RNG.uniform(-5, 60, function.size1_in(2))
            expected = [np.asarray(v).ravel() for v in function(controller_x, 0.0, forces)]
            got = [np.asarray(v).ravel() for v in compiled[name](controller_x, 0.0, forces)]
            for e, g in zip(expected, got):
                np.testing.assert_array_equal(g, e)
