"""SimmSpline, PiecewiseLinearFunction, MultiplierFunction against OpenSim 4.6 and
the values of the spec (opensim-models.md section 9), AD against finite differences."""

import json
from pathlib import Path
import xml.etree.ElementTree as ET

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from symmuscle.model import (Constant, LinearFunction, MultiplierFunction, NaturalCubicSpline,
                             PiecewiseLinearFunction, PolynomialFunction, SimmSpline)
from symmuscle.opensim_io import read_function

DATA = Path(__file__).parent / "data" / "opensim_functions.json"

SQUAT_X = [0, 0.174533, 0.349066, 0.523599, 0.698132, 0.872665, 1.0472, 1.22173, 1.39626,
           1.5708, 1.74533, 1.91986, 2.0944]
SQUAT_Y = [0, .000479, .000835, .001086, .001251, .001346, .001391, .001403, .0014, .0014,
           .001421, .001481, .001599]


def test_squat_knee_spline_matches_opensim():
    f = SimmSpline(SQUAT_X, SQUAT_Y)
    expected = {-1: -3.130863614392361e-3, 0.1: 2.905268874253715e-4,
                0.5: 1.057475673855842e-3, 1: 1.382776448967979e-3, 3: 2.394701366397709e-3}
    for x, value in expected.items():
        assert f(x) == pytest.approx(value, abs=1e-12)
    assert f.derivative(-1.0) == pytest.approx(3.130863614392361e-3, abs=1e-12)
    assert f.derivative(3.0) == pytest.approx(8.786455017642542e-4, abs=1e-12)


def test_spline_reproduces_a_cubic_and_the_five_point_case():
    cubic = SimmSpline([0, 1, 2, 3], [0, 1, 8, 27])
    assert [cubic(0.5), cubic(-1.0), cubic(4.0)] == pytest.approx([0.125, 0.0, 54.0], abs=1e-12)
    five = SimmSpline([-1, -.2, .5, 1.5, 2], [.2, -.1, .4, .1, .3])
    expected = [1.92156910605709, 0.0518161885766086, 0.306206092097862, 1.37909195769526]
    assert [five(x) for x in (-2.0, 0.0, 1.0, 3.0)] == pytest.approx(expected, abs=1e-12)


def _cases():
    return json.loads(DATA.read_text())["cases"]


@pytest.mark.parametrize("case", _cases(), ids=lambda c: f"{c['kind']}-{len(c['x'])}")
def test_random_functions_match_opensim(case):
    """Values and slopes at 40 points over [x0 - 3, xn + 3], the knots and
    1e-13 / 1e-12 from the end knots (OpenSim's end snap)."""
    cls = SimmSpline if case["kind"] == "SimmSpline" else PiecewiseLinearFunction
    f = cls(case["x"], case["y"])
    points = np.array(case["points"])
    scale = max(1.0, float(np.max(np.abs(case["values"]))))
    np.testing.assert_allclose(f(points), case["values"], rtol=0, atol=1e-12 * scale)
    slopes = np.array(case["derivatives"])
    if cls is PiecewiseLinearFunction:
        # at an inner knot the slope jumps; OpenSim's binary search takes either side
        inner = np.isin(points, case["x"][1:-1])
        points, slopes = points[~inner], slopes[~inner]
    np.testing.assert_allclose(f.derivative(points), slopes, rtol=0, atol=1e-10 * scale)


def test_end_snap_only_inside_the_knots():
    f = SimmSpline([0.0, 1.0, 2.0, 3.5], [0.0, 2.0, 1.0, 4.0])
    slope = f.derivative(-1.0)
    assert f(1e-13) == 0.0 and f.derivative(1e-13) == slope
    assert f(-1e-13) == pytest.approx(-1e-13 * slope, abs=1e-20) and f(-1e-13) != 0.0
    assert f(3.5 - 1e-13) == 4.0


def _symbolic(f):
    x = ca.SX.sym("x")
    return ca.Function("f", [x], [f(x), ca.jacobian(f(x), x), f.derivative(x)])


@pytest.mark.parametrize("f", [
    SimmSpline(SQUAT_X, SQUAT_Y), SimmSpline([0, 1], [1, 3]), SimmSpline([0, 1, 3], [1, 3, 2]),
    PiecewiseLinearFunction([0, 1, 3], [1, 3, 2]),
    MultiplierFunction(SimmSpline([-1, -.2, .5, 1.5, 2], [.2, -.1, .4, .1, .3]), -2.5)])
def test_symbolic_value_and_derivative_agree_with_numbers_and_differences(f):
    F = _symbolic(f)
    for x in np.linspace(-1.5, 3.5, 23) + 0.0123:
        value, ad, explicit = (float(v) for v in F(x))
        assert value == pytest.approx(f(x), abs=1e-15)
        assert ad == pytest.approx(explicit, abs=1e-12)
        h = 1e-6
        assert explicit == pytest.approx((f(x + h) - f(x - h)) / (2 * h), abs=1e-6)


def test_symbolic_derivatives_go_through_one_piece():
    """The pieces' coefficients are constants selected by the argument, so the
    second AD derivative of a 40-knot spline costs less than its value (a
    selection, not a polynomial per piece, which cost 2.2 times the value);
    and it is the cubic's second derivative."""
    knots = np.linspace(0.0, 3.0, 40)
    f = SimmSpline(knots, np.sin(3 * knots))
    x = ca.SX.sym("x")
    value = ca.Function("v", [x], [f(x)])
    second = ca.Function("dd", [x], [ca.hessian(f(x), x)[0]])
    assert second.n_instructions() < value.n_instructions()
    h = 1e-4
    for point in (0.3, 1.55, 2.9):
        expected = (f.derivative(point + h) - f.derivative(point - h)) / (2 * h)
        assert float(second(point)) == pytest.approx(expected, abs=1e-6)


def test_symbolic_derivative_at_an_end_knot_is_the_end_slope():
    """The knee splines of the public models start at the default value 0."""
    f = SimmSpline(SQUAT_X, SQUAT_Y)
    _, ad, _ = (float(v) for v in _symbolic(f)(0.0))
    assert ad == pytest.approx(f.derivative(0.0), abs=1e-15) and ad != 0.0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=12),
       st.lists(st.floats(-3, 3), min_size=13, max_size=13), st.floats(-5, 5))
def test_spline_interpolates_its_knots_and_is_c1(gaps, ys, x0):
    x = x0 + np.concatenate([[0.0], np.cumsum(gaps)])
    y = np.array(ys[:x.size])
    f = SimmSpline(x, y)
    np.testing.assert_allclose(f(x), y, atol=1e-9)
    h = 1e-9
    curvature = 2 * np.max(np.abs(f.c)) + 6 * np.max(np.abs(f.d))   # bounds |f''| near knots
    for knot in x[1:-1]:
        assert f.derivative(knot - h) == pytest.approx(f.derivative(knot + h),
                                                       abs=2 * h * curvature + 1e-9)


@pytest.mark.parametrize("cls", [SimmSpline, PiecewiseLinearFunction])
def test_knot_errors_name_the_parameter(cls):
    name = cls.__name__
    with pytest.raises(ValueError, match=f"{name}.x must be strictly increasing"):
        cls([0, 1, 1, 2], [0, 1, 2, 3])
    with pytest.raises(ValueError, match="same length"):
        cls([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match="at least 2 knots"):
        cls([0], [1])
    with pytest.raises(ValueError, match="finite"):
        cls([0, np.nan], [1, 2])
    with pytest.raises(ValueError, match="MultiplierFunction.function"):
        MultiplierFunction(3.0)


def _element(xml):
    return ET.fromstring(xml)


def test_read_function_elements():
    spline = read_function(_element("<SimmSpline name='function'><x>0 1 2 3</x><y>0 1 8 27</y>"
                                    "</SimmSpline>"), "here")
    assert isinstance(spline, SimmSpline) and spline(0.5) == pytest.approx(0.125, abs=1e-12)
    natural = read_function(_element("<NaturalCubicSpline><x>0 1 2 3</x><y>0 1 8 27</y>"
                                     "</NaturalCubicSpline>"), "here")
    assert NaturalCubicSpline is SimmSpline and natural(4.0) == pytest.approx(54.0)
    assert read_function(_element("<Constant><value>2.5</value></Constant>"), "h")(7.0) == 2.5
    assert read_function(_element("<Constant/>"), "h")(7.0) == 0.0
    linear = read_function(_element("<LinearFunction><coefficients>-1 0.5</coefficients>"
                                    "</LinearFunction>"), "h")
    assert isinstance(linear, LinearFunction) and linear(2.0) == -1.5
    poly = read_function(_element("<PolynomialFunction><coefficients>1 2 3</coefficients>"
                                  "</PolynomialFunction>"), "h")
    assert isinstance(poly, PolynomialFunction) and poly(2.0) == 11.0
    piecewise = read_function(_element("<PiecewiseLinearFunction><x>0 1</x><y>0 2</y>"
                                       "</PiecewiseLinearFunction>"), "h")
    assert piecewise(3.0) == 6.0
    nested = read_function(_element(
        "<MultiplierFunction><function><MultiplierFunction><function><Constant><value>2"
        "</value></Constant></function><scale>3</scale></MultiplierFunction></function>"
        "<scale>-0.5</scale></MultiplierFunction>"), "h")
    assert nested(1.0) == -3.0 and nested.derivative(1.0) == 0.0
    assert isinstance(read_function(_element("<Constant/>"), "h"), Constant)


@pytest.mark.parametrize("xml, message", [
    ("<StepFunction/>", "file.osim: knee: StepFunction '' is not a supported function"),
    ("<SimmSpline><x>0 1 2</x><y>0 1</y></SimmSpline>", "file.osim: knee: SimmSpline: "
     "SimmSpline.x and SimmSpline.y must have the same length"),
    ("<SimmSpline><y>0 1</y></SimmSpline>", "knee: SimmSpline: <SimmSpline> has no <x>"),
    ("<LinearFunction><coefficients>1 a</coefficients></LinearFunction>", "must hold numbers"),
    ("<MultiplierFunction><function/></MultiplierFunction>", "exactly one function element"),
    ("<MultiplierFunction><function><Sine/></function></MultiplierFunction>",
     r"knee \(multiplied\): Sine"),
])
def test_read_function_errors_name_the_element_and_where(xml, message):
    with pytest.raises(ValueError, match=message):
        read_function(_element(xml), "file.osim: knee")
