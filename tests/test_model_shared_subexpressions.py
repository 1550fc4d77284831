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
    F = arm_dae.residual
    again = instructions(arm_dae.arguments, [ca.cse(F)])
    assert again >= (1 - LEFT_OVER) * arm_dae.residual_function().n_instructions()


def test_residual_and_outputs_share_their_subexpressions(arm_dae):
    arguments = arm_dae.arguments
    expressions = [arm_dae.residual] + list(arm_dae.outputs.values())
    again = instructions(arguments, ca.cse(expressions))
    assert again >= (1 - LEFT_OVER) * instructions(arguments, expressions)


def test_sharing_changes_no_value(arm_dae):
    plain = build_model("arm").dae(share_subexpressions=False)
    assert plain.residual_function().n_instructions() > \
        1.1 * arm_dae.residual_function().n_instructions()
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = arm_dae.x0 + 0.05 * rng.standard_normal(arm_dae.states.size)
        xdot = rng.standard_normal(arm_dae.states.size)
        u = rng.uniform(0, 1, arm_dae.inputs.size)
        p = arm_dae.read_parameters()
        np.testing.assert_array_equal(
            np.asarray(arm_dae.residual_function()(xdot, x, [], u, p, 0.1)),
            np.asarray(plain.residual_function()(xdot, x, [], u, p, 0.1)))
        shared, unshared = arm_dae.evaluate_outputs(x, u, p, 0.1), plain.evaluate_outputs(
            x, u, p, 0.1)
        assert list(shared) == list(unshared)
        for name in shared:
            np.testing.assert_array_equal(shared[name], unshared[name], err_msg=name)


def test_expressions_with_many_function_calls_are_left_unshared():
    """``casadi.cse`` is skipped above CSE_CALL_LIMIT calls of functions (its
    time grows with the call nodes); with fewer, repeated arithmetic is
    shared as without calls."""
    from symmuscle.model.residual import CSE_CALL_LIMIT, _Builder, _function_calls

    x = ca.SX.sym("x", 2)
    square = ca.Function("square", [x], [x * x], {"never_inline": True})
    repeated = ca.exp(x[0] * x[1]) + ca.exp(x[0] * x[1])
    assert _function_calls([repeated, x[1]]) == 0
    assert _function_calls([repeated, square(x)[1], square(2 * x)[0]]) == 2

    def shared(calls):
        builder = _Builder.__new__(_Builder)
        builder.outputs, builder.constraint_forces, builder.reactions = {}, {}, {}
        residual = repeated + sum(square(k * x)[1] for k in range(1, calls + 1))
        return ca.Function("f", [x], [builder.share_subexpressions(residual)])

    few, many = shared(CSE_CALL_LIMIT), shared(CSE_CALL_LIMIT + 1)
    assert _function_calls([few.call([x])[0]]) == CSE_CALL_LIMIT
    exponentials = [sum(f.instruction_id(k) == ca.OP_EXP for k in range(f.n_instructions()))
                    for f in (few, many)]
    assert exponentials == [1, 2]          # merged with few calls, left with many
