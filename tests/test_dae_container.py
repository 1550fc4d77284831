"""The one DAE container (symmuscle.dae.ImplicitDAE): names, values and
functions of a hand-written DAE and of a model's DAE."""

import casadi as ca
import numpy as np
import pytest

from ocp.reference_problems import hanging_muscle_model
from symmuscle.dae import ImplicitDAE


def oscillator(**options):
    x, xdot, u, k = ca.SX.sym("x", 2), ca.SX.sym("xdot", 2), ca.SX.sym("u"), ca.SX.sym("k")
    arguments = dict(state_names=["q", "v"], input_names=["f"], parameter_names=["k"],
                     outputs={"tip": ca.vertcat(x[0], 2 * x[0], 3 * x[1]), "power": u * x[1]},
                     p0=[4.0])
    arguments.update(options)
    return ImplicitDAE(x, xdot, ca.vertcat(xdot[0] - x[1], xdot[1] + k * x[0] - u), u=u, p=k,
                       **arguments)


def test_vector_outputs_are_read_whole_or_entry_by_entry():
    dae = oscillator()
    assert dae.output_names == ["tip.x", "tip.y", "tip.z", "power"]
    assert dae.index("tip.y") == ("output", "tip.y") and dae.index("v") == ("x", 1)
    point = ([0, 0], [0.5, -2.0], [], [3.0], [4.0], 0.0)
    assert float(dae.output_function(["tip.z"])(*point)) == -6.0
    whole, power = dae.output_function(["tip", "power"])(*point)
    assert np.asarray(whole).ravel().tolist() == [0.5, 1.0, -6.0] and float(power) == -6.0
    assert dae.evaluate_outputs([0.5, -2.0], [3.0])["tip"].tolist() == [0.5, 1.0, -6.0]
    with pytest.raises(ValueError, match="unknown output 'tip.w'"):
        dae.output_function(["tip.w"])


def test_a_hand_written_dae_reads_its_own_values():
    dae = oscillator(x0=[1.0, 0.0], u0=[0.5])
    assert dae.read_state().tolist() == [1.0, 0.0] and dae.u0.tolist() == [0.5]
    assert dae.p0.tolist() == [4.0] and dae.z0.size == 0
    # F = (xdot0 - v, xdot1 + k q - f)
    assert np.asarray(dae.residual_function()([0, 0], [1.0, 0.0], [], dae.u0, dae.p0, 0)
                      ).ravel().tolist() == [0.0, 3.5]
    assert dae.projection_function()([3.0, 4.0]).full().ravel().tolist() == [3.0, 4.0]
    with pytest.raises(ValueError, match="not built from a model"):
        dae.write_state([0.0, 0.0])


@pytest.mark.parametrize("options, message", [
    ({"state_names": ["q"]}, "state_names has 1 entries for 2 variables"),
    ({"input_names": ["f", "g"]}, "input_names has 2 entries for 1 variables"),
    ({"x0": [1.0]}, "x0 must have 2 entries, got 1"),
    ({"p0": [1.0, 2.0]}, "p0 must have 1 entries, got 2"),
    ({"input_names": ["q"]}, "state, algebraic and input names must be unique"),
])
def test_inconsistent_names_and_values_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        oscillator(**options)


def test_the_residual_must_have_a_row_per_state_and_algebraic():
    x, xdot = ca.SX.sym("x", 2), ca.SX.sym("xdot", 2)
    with pytest.raises(ValueError, match="the residual has 1 rows; states \\+ algebraics = 2"):
        ImplicitDAE(x, xdot, xdot[0] - x[1])


def test_a_models_dae_reads_and_writes_its_components():
    model = hanging_muscle_model()
    dae = model.dae()
    assert dae.u0.tolist() == [0.5]
    muscle = model.axial_springs()[0]
    muscle.set_excitation(0.25)                     # read now, not when the DAE was built
    assert dae.read_inputs().tolist() == [0.25]
    x = dae.x0.copy()
    x[:2] = [0.145, -0.2]
    dae.write_state(x)
    assert model.coordinate("height").get_value() == 0.145
    assert dae.read_state()[:2].tolist() == [0.145, -0.2]
    assert dae.evaluate_outputs(x)["muscle.length"] == pytest.approx(0.145, abs=1e-15)
    assert dae.state(x, "height", "value").tolist() == [0.145]
