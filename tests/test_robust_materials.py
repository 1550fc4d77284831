"""Robustness of the material laws, the symbolic step functions and the
controllers: NaN in gives NaN out (or an error), never a plausible number;
excitations outside [0, 1] and mismatched shapes are refused; a step with
h <= 0 returns NaN."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.controllers import backward_euler_step, build_model, make_controller
from symmuscle.evaluation import nan_guarded
from symmuscle.model import Muscle

NAN = math.nan


def _rigid(cls):
    m = cls()
    m.rigid_tendon = True
    return m


#: Every stateless law (compliant equilibrium muscles: see the step functions),
#: with properties that make it evaluable, and a length inside its range.
STATELESS = {
    "LinearAxialMaterial": (lambda: sm.LinearAxialMaterial(10, 1), 1.2),
    "SimpleAxialMuscle": (lambda: sm.SimpleAxialMuscle(20, 10, 10), 0.5),
    "ConstantAxialMuscle": (lambda: sm.ConstantAxialMuscle(5, 0.1, 1), 1.0),
    "LinearAxialMuscle": (lambda: sm.LinearAxialMuscle.create(1, 1.0), 1.2),
    "PeckAxialMuscle": (lambda: sm.PeckAxialMuscle.create(1, 1, 2, 0, 1), 1.2),
    "BlemkerAxialMuscle": (lambda: sm.BlemkerAxialMuscle(), 1.1),
    "Millard2012AxialTendon": (lambda: sm.Millard2012AxialTendon(), 0.205),
    "Thelen2003AxialTendon": (lambda: sm.Thelen2003AxialTendon(), 0.205),
    "Blankevoort1991AxialLigament": (lambda: sm.Blankevoort1991AxialLigament(100, 1.0), 1.05),
    "Millard2012 rigid": (lambda: _rigid(sm.Millard2012AxialMuscle), 0.3),
    "Thelen2003 rigid": (lambda: _rigid(sm.Thelen2003AxialMuscle), 0.3),
    "DeGroote2016 rigid": (lambda: _rigid(sm.DeGrooteFregly2016AxialMuscle), 0.3),
}
CASES = sorted(STATELESS)
METHODS = ("compute_f", "compute_dfdl", "compute_dfdldot")


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("position", range(4), ids=["l", "ldot", "l0", "excitation"])
def test_a_nan_argument_gives_nan_everywhere(case, position):
    make, length = STATELESS[case]
    material = make()
    args = [length, 0.01, 0.0, 0.5]
    assert all(math.isfinite(getattr(material, m)(*args)) for m in METHODS)
    args[position] = NAN
    for method in METHODS:
        assert math.isnan(getattr(material, method)(*args)), method
    assert all(math.isnan(float(v)) for v in material.function()(*args))
    symbols = [ca.SX.sym(n) for n in ("l", "ldot", "l0", "a")]
    expression = material.compute_f(*symbols)
    assert math.isnan(float(ca.Function("f", symbols, [expression])(*args)))
    mixed = list(args)
    mixed[(position + 1) % 4] = ca.MX.sym("x")
    assert isinstance(material.compute_f(*mixed), ca.MX)


@pytest.mark.parametrize("case", CASES)
def test_arrays_are_nan_exactly_where_an_input_is(case):
    make, length = STATELESS[case]
    material = make()
    l = np.full(5, length)
    a = np.full(5, 0.5)
    l[1], a[3] = NAN, NAN
    for method in METHODS:
        out = getattr(material, method)(l, 0.0, 0.0, a)
        np.testing.assert_array_equal(np.isnan(out), [False, True, False, True, False])
    dm = material.compute_f(ca.DM(l), 0.0, 0.0, ca.DM(a))
    np.testing.assert_array_equal(np.isnan(np.asarray(dm).ravel()), np.isnan(l + a))


@settings(max_examples=60, deadline=None)
@given(case=st.sampled_from(CASES), scale=st.floats(0.0, 3.0), ldot=st.floats(-1.0, 1.0),
       a=st.floats(0.0, 1.0), nan_mask=st.lists(st.booleans(), min_size=4, max_size=4))
def test_numbers_and_symbols_agree_with_or_without_nan(case, scale, ldot, a, nan_mask):
    make, length = STATELESS[case]
    material = make()
    args = [v if not bad else NAN for v, bad in zip([scale * length, ldot, 0.0, a], nan_mask)]
    symbols = [ca.SX.sym(n) for n in ("l", "ldot", "l0", "a")]
    f = ca.Function("f", symbols, [getattr(material, m)(*symbols) for m in METHODS])
    numeric = [getattr(material, m)(*args) for m in METHODS]
    symbolic = [float(v) for v in f(*args)]
    if any(nan_mask):
        assert all(math.isnan(v) for v in numeric + symbolic)
    else:
        assert numeric == symbolic and all(math.isfinite(v) for v in numeric)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("excitation", [-1.0, -1e-9, 1.0 + 1e-9, 2.0, math.inf])
def test_excitations_outside_the_unit_interval_are_refused(case, excitation):
    make, length = STATELESS[case]
    material = make()
    for method in METHODS:
        with pytest.raises(ValueError, match=r"excitation must be in \[0, 1\]"):
            getattr(material, method)(length, 0.0, 0.0, excitation)
    with pytest.raises(ValueError, match="excitation must be in"):
        material.compute_f(np.array([length, length]), 0.0, 0.0, np.array([0.5, excitation]))
    with pytest.raises(ValueError, match="excitation must be in"):
        material.compute_f(ca.SX.sym("l"), 0.0, 0.0, excitation)
    assert math.isfinite(material.compute_f(length, 0.0, 0.0, 1.0))


def test_rigid_tendon_millard_no_longer_pushes_at_negative_excitation():
    m = _rigid(sm.Millard2012AxialMuscle)
    with pytest.raises(ValueError, match="excitation"):
        m.compute_f(0.3, 0.0, 0.0, -1.0)
    assert m.compute_f(0.3, 0.0, 0.0, 0.0) >= 0.0


def test_the_issue_examples_give_nan():
    assert math.isnan(sm.PeckAxialMuscle.create(1, 1, 2, 0, 1).compute_f(NAN))
    assert math.isnan(sm.Millard2012AxialTendon().compute_f(NAN))


def test_compliant_equilibrium_muscles_raise_for_nan():
    m = sm.Millard2012AxialMuscle()
    for args in [(NAN, 0.0, 0.0, 0.5), (0.3, NAN, 0.0, 0.5), (0.3, 0.0, 0.0, NAN),
                 (0.3, 0.0, 0.0, 1.5)]:
        with pytest.raises(ValueError, match="must be a finite number"):
            m.compute_f(*args)


def test_equilibrium_laws_propagate_nan():
    m = sm.Thelen2003AxialMuscle()
    assert math.isnan(m.tendon_force(0.31, NAN))
    assert math.isnan(m.equilibrium_residual(0.31, 0.1, 0.0, NAN))
    assert math.isnan(m.muscle_force(NAN, 0.1, 0.0, 0.5))
    out = m.equilibrium_residual(np.array([0.31, NAN]), 0.1, 0.0, 0.5)
    assert math.isfinite(out[0]) and math.isnan(out[1])
    lm = ca.SX.sym("lm")
    g = ca.Function("g", [lm], [m.equilibrium_residual(0.31, lm, 0.0, 0.5)])
    assert math.isnan(float(g(NAN))) and math.isfinite(float(g(0.1)))
    with pytest.raises(ValueError, match="excitation must be in"):
        m.normalized_fibre_force(0.1, 0.0, 1.5)


@pytest.mark.parametrize("bad", [(3, 1), (1, 3)], ids=str)
def test_mismatched_shapes_are_refused(bad):
    m = sm.PeckAxialMuscle.create(1, 1, 2, 0, 1)
    with pytest.raises(ValueError, match="would broadcast to a grid"):
        m.compute_f(np.ones(bad), 0.0, 0.0, np.full(3, 0.5))
    with pytest.raises(ValueError, match="cannot be broadcast"):
        m.compute_f(np.ones(3), 0.0, 0.0, np.full(4, 0.5))
    with pytest.raises(ValueError, match="incompatible shapes"):
        m.compute_f(ca.SX.sym("l", 3), 0.0, 0.0, ca.SX.sym("a", 2))
    # an explicit grid (a column and a row of different lengths) is still broadcast
    assert m.compute_f(np.ones((2, 1)), 0.0, 0.0, np.full(7, 0.5)).shape == (2, 7)


@pytest.mark.parametrize("bad", ["1.2", None, [1.0, "x"], object()], ids=repr)
def test_non_numbers_are_refused_naming_the_argument(bad):
    with pytest.raises(ValueError, match="l must be a number or an array of numbers"):
        sm.LinearAxialMaterial(1, 0).compute_f(bad)


# -- the symbolic step functions -------------------------------------------------------
@pytest.fixture(scope="module")
def millard_step():
    return sm.Millard2012AxialMuscle().step_function()


@settings(max_examples=40, deadline=None)
@given(h=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(NAN)),
       l=st.floats(0.25, 0.35), a=st.floats(0.0, 1.0))
def test_step_function_gives_nan_for_h_not_positive(millard_step, h, l, a):
    assert all(math.isnan(float(v)) for v in millard_step(l, 0.1, h, a))


@pytest.mark.parametrize("args", [(NAN, 0.1, 0.01, 0.5), (0.3, NAN, 0.01, 0.5),
                                  (0.3, 0.1, 0.01, NAN), (0.3, 0.1, 0.01, 1.5),
                                  (0.3, 0.1, 0.01, -0.5), (-0.3, 0.1, 0.01, 0.5),
                                  (0.3, -0.1, 0.01, 0.5)], ids=str)
def test_step_function_gives_nan_for_bad_inputs(millard_step, args):
    assert all(math.isnan(float(v)) for v in millard_step(*args))


def test_step_and_static_solve_still_solve_valid_inputs(millard_step):
    lm, force, g = (float(v) for v in millard_step(0.3, 0.1, 0.01, 0.5))
    assert 0 < lm < 0.1 and force > 0 and abs(g) < 1e-9
    m = sm.Thelen2003AxialMuscle()
    lm, force, g = (float(v) for v in m.static_solve_function()(0.3, 0.0, 0.5))
    assert force > 0 and abs(g) < 1e-9
    assert all(math.isnan(float(v)) for v in m.static_solve_function()(0.3, 0.0, 2.0))


def test_backward_euler_step_gives_nan_for_h_not_positive():
    dae = build_model("demo").dae()
    step = backward_euler_step(dae)
    u, p = dae.read_inputs(), dae.read_parameters()
    x1, norm = step(dae.x0, 0.0, 0.01, u, p, p)
    assert np.all(np.isfinite(np.asarray(x1))) and float(norm) < 1e-9
    for h in (0.0, -0.01, NAN):
        x1, norm = step(dae.x0, 0.0, h, u, p, p)
        assert np.all(np.isnan(np.asarray(x1))) and math.isnan(float(norm))
    bad_x = np.array(dae.x0, dtype=float)
    bad_x[0] = NAN
    assert np.all(np.isnan(np.asarray(step(bad_x, 0.0, 0.01, u, p, p)[0])))


def test_nan_guarded_keeps_names_and_values():
    x, y = ca.SX.sym("x"), ca.SX.sym("y", 2)
    f = ca.Function("f", [x, y], [ca.fmax(x, 0) + ca.sum1(y)], ["x", "y"], ["out"])
    g = nan_guarded(f, valid=lambda inputs: inputs[0] < 10)
    assert g.name() == "f" and g.name_in() == ["x", "y"] and g.name_out() == ["out"]
    assert float(g(1.0, [1.0, 2.0])) == 4.0
    assert math.isnan(float(g(NAN, [1.0, 2.0]))) and float(f(NAN, [1.0, 2.0])) == 3.0
    assert math.isnan(float(g(1.0, [NAN, 2.0]))) and math.isnan(float(g(11.0, [1.0, 2.0])))


# -- controllers and components -------------------------------------------------------
@pytest.mark.parametrize("option, value", [("h", True), ("h", 0.0), ("h", NAN), ("h", "0.01"),
                                           ("horizon", True), ("horizon", 0),
                                           ("iterations", 2.5)])
def test_controller_options_are_checked(option, value):
    kind = "inverse" if option == "h" else "mpc"
    options = {"h": value} if option == "h" else {option: value}
    with pytest.raises(ValueError, match=f"{option} must be"):
        make_controller(kind, "demo", **options)


def test_controllers_refuse_nan_states_times_and_forces():
    controller = make_controller("inverse", "demo", 0.01)
    with pytest.raises(ValueError, match="t0 and t1 must be finite"):
        controller.apply(NAN, 0.01)
    controller.state = lambda: np.full(controller.dae.states.size, NAN)
    with pytest.raises(ValueError, match="model state at t0"):
        controller.apply(0.0, 0.01)
    with pytest.raises(ValueError, match="forces"):
        make_controller("inverse", "demo", 0.01, forces={controller.muscle_names[0]: NAN})
    nan_force = make_controller("inverse", "demo", 0.01,
                                forces={controller.muscle_names[0]: lambda t: NAN})
    with pytest.raises(ValueError, match="desired forces"):
        nan_force.apply(0.0, 0.01)


def test_muscle_excitation_is_clamped_but_nan_is_refused():
    muscle = Muscle("m")
    muscle.set_excitation(2.0)
    assert muscle.get_excitation() == 1.0
    muscle.set_excitation(-1.0)
    assert muscle.get_excitation() == 0.0
    for bad in (NAN, "0.5", None):
        with pytest.raises(ValueError, match="excitation must be a number"):
            muscle.set_excitation(bad)
    assert muscle.get_excitation() == 0.0
    with pytest.raises(ValueError, match="activation must be a number"):
        muscle.set_activation(NAN)


@pytest.mark.parametrize("bad", [NAN, math.inf, "0.1", None])
def test_rest_lengths_must_be_finite_numbers(bad):
    spring = Muscle("m", rest_length=0.25)
    with pytest.raises(ValueError, match="rest_length must be"):
        spring.set_rest_length(bad)
    assert spring.get_rest_length() == 0.25
    with pytest.raises(ValueError, match="rest_length must be"):
        Muscle("m", rest_length=bad)


def test_inverse_force_gives_nan_for_nan_input_not_a_clamped_excitation():
    from symmuscle.controllers import InverseForce

    rigid = InverseForce(_rigid(sm.Millard2012AxialMuscle))
    assert all(math.isfinite(v) for v in rigid(0.3, 0.0, 0.0, 300.0))
    for args in [(0.3, 0.0, 0.0, NAN), (NAN, 0.0, 0.0, 300.0), (0.3, NAN, 0.0, 300.0)]:
        assert all(math.isnan(v) for v in rigid(*args))
    compliant = InverseForce(sm.Millard2012AxialMuscle())
    assert all(math.isfinite(v) for v in compliant(0.3, 0.1, 0.01, 300.0))
    for args in [(0.3, 0.1, 0.0, 300.0), (0.3, 0.1, -0.01, 300.0), (0.3, 0.1, 0.01, NAN)]:
        assert all(math.isnan(v) for v in compliant(*args))


@pytest.mark.parametrize("kind", ["inverse", "tracking", "mpc"])
def test_controller_functions_give_nan_for_a_nan_state(kind):
    controller = make_controller(kind, "demo", 0.01)
    inputs = controller.example_inputs()
    good = controller.evaluate(*inputs)
    assert np.all(np.isfinite(good[0])) and np.all((good[0] >= 0) & (good[0] <= 1))
    x = np.array(inputs[0], dtype=float)
    x[0] = NAN
    try:
        bad = controller.evaluate(x, *inputs[1:])
    except RuntimeError as error:       # the MPC's SQP solver stops on NaN itself
        assert kind == "mpc" and "failed" in str(error)
        return
    assert all(np.all(np.isnan(out)) for out in bad)
