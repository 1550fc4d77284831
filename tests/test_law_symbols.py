"""A Law called on SX scalars copies its cached function's expression onto
them (symmuscle.evaluation.Law): the same values and derivatives as the
expression built on the symbols, for the curve families the materials use;
vectors and MX are still built directly."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symmuscle.curves import degroote2016, millard2012
from symmuscle.curves.opensim_millard2012 import active_force_length_curve

LAWS = {
    "degroote active force-length (width 1.5)":
        (lambda x: degroote2016.active_force_length(x, 1.5),
         lambda x: degroote2016.active_force_length.build(x, 1.5)),
    "degroote force-velocity":
        (degroote2016.force_velocity, degroote2016.force_velocity.build),
    "millard tendon force-length":
        (millard2012.tendon_force_length, millard2012.tendon_force_length.build),
    "opensim active force-length (Bezier)":
        (active_force_length_curve(), active_force_length_curve()._value.build),
}


@pytest.mark.parametrize("name", LAWS)
@settings(max_examples=25, deadline=None)
@given(x=st.floats(-0.5, 2.5, allow_nan=False))
def test_copied_expression_is_the_built_one(name, x):
    law, build = LAWS[name]
    s = ca.SX.sym("s")
    copied, built = law(s), build(s)
    assert isinstance(copied, ca.SX)
    functions = [ca.Function("f", [s], [e, ca.jacobian(e, s), ca.hessian(e, s)[0]])
                 for e in (copied, built)]
    ours, reference = ([float(v) for v in f(x)] for f in functions)
    for a, b in zip(ours, reference):
        assert a == pytest.approx(b, rel=1e-13, abs=1e-13)


def test_copied_expression_has_no_call_and_the_built_ones_size():
    s = ca.SX.sym("s")
    copied = ca.Function("c", [s], [millard2012.tendon_force_length(s)])
    built = ca.Function("b", [s], [millard2012.tendon_force_length.build(s)])
    assert not any(copied.instruction_id(k) == ca.OP_CALL
                   for k in range(copied.n_instructions()))
    # the same operations; constants are not shared with the cached function
    assert abs(copied.n_instructions() - built.n_instructions()) <= 3


def test_vectors_mixed_arguments_and_mx_still_work():
    v = ca.SX.sym("v", 3)
    vector = ca.Function("v", [v], [degroote2016.active_force_length(v, 1.5)])
    values = np.asarray(vector([0.8, 1.0, 1.2])).ravel()
    assert values == pytest.approx([float(degroote2016.active_force_length(x, 1.5))
                                    for x in (0.8, 1.0, 1.2)], rel=1e-14)
    s = ca.SX.sym("s")
    mixed = ca.Function("m", [s], [degroote2016.active_force_length(1.1, s)])
    assert float(mixed(1.5)) == pytest.approx(float(degroote2016.active_force_length(1.1, 1.5)),
                                              rel=1e-14)
    m = ca.MX.sym("m")
    built = degroote2016.active_force_length(m, 1.5)
    assert isinstance(built, ca.MX)
    assert float(ca.Function("x", [m], [built])(0.9)) == pytest.approx(
        float(degroote2016.active_force_length(0.9, 1.5)), rel=1e-14)
