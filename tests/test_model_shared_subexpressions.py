"""The model DAE shares its repeated subexpressions (``casadi.cse`` in
:mod:`symmuscle.model.residual`): eliminating common subexpressions again
finds almost nothing left to merge (a second pass finds the few copies the
first one's rebuilt nodes create: 8 of the arm residual's 3,492
instructions), in the residual and across the residual and the outputs,
while the unshared build has 18 % more; and the sharing changes no value
of the arm."""

import casadi as ca
import numpy as np
import pytest

from symmuscle.model import build_model


#: what a second elimination may still remove, relative
LEFT_OVER = 0.01


def instructions(arguments, expressions):
    return ca.Function("f", arguments, expressions).n_instructions()


@pytest.fixture(scope="module")
def arm_dae():
    return build_model("arm").dae()


def test_residual_has_no_repeated_subexpression(arm_dae):
    s = arm_dae.symbols
    arguments = [s["xdot"], s["x"], s["z"], s["u"], s["p"], s["t"]]
    F = arm_dae.expressions["residual"]
    again = instructions(arguments, [ca.cse(F)])
    assert again >= (1 - LEFT_OVER) * arm_dae.residual.n_instructions()


def test_residual_and_outputs_share_their_subexpressions(arm_dae):
    s = arm_dae.symbols
    arguments = [s["xdot"], s["x"], s["z"], s["u"], s["p"], s["t"]]
    expressions = [arm_dae.expressions["residual"]] + list(
        arm_dae.expressions["outputs"].values())
    again = instructions(arguments, ca.cse(expressions))
    assert again >= (1 - LEFT_OVER) * instructions(arguments, expressions)


def test_sharing_changes_no_value(arm_dae):
    plain = build_model("arm").dae(share_subexpressions=False)
    assert plain.residual.n_instructions() > 1.1 * arm_dae.residual.n_instructions()
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = arm_dae.x0 + 0.05 * rng.standard_normal(arm_dae.states.size)
        xdot = rng.standard_normal(arm_dae.states.size)
        u = rng.uniform(0, 1, arm_dae.inputs.size)
        p = arm_dae.read_parameters()
        np.testing.assert_array_equal(np.asarray(arm_dae.residual(xdot, x, [], u, p, 0.1)),
                                      np.asarray(plain.residual(xdot, x, [], u, p, 0.1)))
        np.testing.assert_array_equal(np.asarray(arm_dae.outputs(x, u, p, 0.1)),
                                      np.asarray(plain.outputs(x, u, p, 0.1)))
