"""Generated C for the jointed arm: its residual and a backward-Euler step
compile with strict flags and match CasADi."""

import shutil

import numpy as np
import pytest

from symmuscle import codegen
from symmuscle.model import build_model
from symmuscle.controllers import backward_euler_step
from symmuscle.simulation.integrators import Stepper

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    model = build_model("arm")
    for name, excitation in (("BIClong", 0.3), ("BRA", 0.2), ("TRIlat", 0.1)):
        model.axial_spring(name).set_excitation(excitation)
    dae = model.dae()
    step = Stepper(dae, "backward_euler")
    # the simulator's step with CasADi's code-generable Newton
    generable = backward_euler_step(dae, name="arm_step")
    directory = tmp_path_factory.mktemp("arm")
    code = codegen.generate([dae.residual_function(), generable], directory, "arm")
    # the step's C is long: compile without optimization to keep the test short
    # (the warnings stay errors)
    code.build(flags=codegen.C_FLAGS.replace("-O2", "-O0"))
    return dae, step, code.load()


def test_generated_residual_matches_casadi(generated):
    dae, _, library = generated
    rng = np.random.default_rng(7)
    u, p = dae.read_inputs(), dae.read_parameters()
    for _ in range(5):
        x = rng.uniform([-1, -2, 0.35, -2], [2.5, 2, 2.5, 2])   # elbow 0.35..2.5 (wraps too)
        xdot = rng.normal(size=4)
        expected = np.asarray(dae.residual_function()(xdot, x, [], u, p, 0.0)).ravel()
        ours = library[dae.residual_function().name()](xdot, x, np.zeros(0), u, p, 0.0).ravel()
        np.testing.assert_allclose(ours, expected, rtol=1e-12, atol=1e-12)


def test_generated_step_matches_the_simulators(generated):
    dae, step, library = generated
    u, p = dae.read_inputs(), dae.read_parameters()
    x1, norm = step(dae.x0, 0.0, 0.005, u, p, p)
    ours, ours_norm = library["arm_step"](dae.x0, 0.0, 0.005, u, p, p)
    assert norm <= 1e-10 and ours_norm.item() <= 1e-10
    np.testing.assert_allclose(ours.ravel(), x1, rtol=1e-12, atol=1e-13)
