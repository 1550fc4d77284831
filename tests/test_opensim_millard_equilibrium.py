"""Millard2012AxialMuscle(curves="opensim") against OpenSim 4.6's
``equilibrateMuscles`` (tests/data/opensim_millard2012_bezier_equilibrium.json
and opensim_equilibrium.json, written by tools/opensim_reference.py): static
tendon force within 1e-6 Fo for default and customised curves, damped and
undamped models, pennated fibres at OpenSim's minimum fibre length."""

import json
import math
import os

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.verification import load_reference

DATA = os.path.join(os.path.dirname(__file__), "data")

# OpenSim names -> material properties (written out here, independently of the importer).
MUSCLE = {"max_isometric_force": "max_iso_force", "optimal_fiber_length": "opt_fibre_length",
          "tendon_slack_length": "tendon_slack_length",
          "pennation_angle_at_optimal": "opt_pennation_angle",
          "fiber_damping": "fibre_damping", "minimum_activation": "minimum_activation",
          "maximum_pennation_angle": "maximum_pennation_angle"}
CURVES = {
    "ActiveForceLengthCurve": {
        "min_norm_active_fiber_length": "active_min_norm_fibre_length",
        "transition_norm_fiber_length": "active_transition_norm_fibre_length",
        "max_norm_active_fiber_length": "active_max_norm_fibre_length",
        "shallow_ascending_slope": "active_shallow_ascending_slope",
        "minimum_value": "active_minimum_value"},
    "FiberForceLengthCurve": {
        "strain_at_zero_force": "passive_strain_at_zero_force",
        "strain_at_one_norm_force": "passive_strain_at_one_norm_force",
        "stiffness_at_low_force": "passive_stiffness_at_low_force",
        "stiffness_at_one_norm_force": "passive_stiffness_at_one_norm_force",
        "curviness": "passive_curviness"},
    "TendonForceLengthCurve": {
        "strain_at_one_norm_force": "tendon_strain_at_one_norm_force",
        "stiffness_at_one_norm_force": "tendon_stiffness_at_one_norm_force",
        "norm_force_at_toe_end": "tendon_norm_force_at_toe_end",
        "curviness": "tendon_curviness"},
}


def load(name):
    with open(os.path.join(DATA, name)) as f:
        return json.load(f)["cases"]


BEZIER_CASES = load("opensim_millard2012_bezier_equilibrium.json")


def material_of(case):
    values = {MUSCLE[k]: v for k, v in {**case["parameters"], **case["settings"]}.items()}
    for opensim_class, parameters in case["curves"].items():
        values.update({CURVES[opensim_class][k]: v for k, v in parameters.items()})
    m = sm.Millard2012AxialMuscle(curves="opensim")
    m.set_properties(**values)
    return m


def static_tendon_force(material, l, activation):
    lm = material.compute_lm_with_constant_vm(l, 0.0, activation)
    return lm, material.tendon_force(l, lm)


@pytest.mark.parametrize("index", range(len(BEZIER_CASES)),
                         ids=[c["name"] for c in BEZIER_CASES])
def test_static_tendon_force_equals_equilibrate_muscles(index):
    case = BEZIER_CASES[index]
    material = material_of(case)
    fo = material.max_iso_force
    assert material.minimum_fibre_length() == pytest.approx(
        case["opensim_settings"]["minimum_fiber_length"], rel=1e-14)
    assert material.curve_parameters_in_use()["active_force_length"]["minimum_value"] == \
        case["opensim_settings"]["active_force_length_minimum_value"]
    converged = [r for r in case["records"] if r["converged"]]
    assert len(converged) == len(case["records"])
    for r in converged:
        lm, force = static_tendon_force(material, r["l"], r["activation"])
        assert abs(force - r["tendon_force"]) <= 1e-7 * fo, r    # README: 9.8e-9 Fo
        if r["tendon_force"] > 1e-4 * fo:   # a unique fibre length
            assert lm == pytest.approx(r["lm"], abs=1e-6 * material.opt_fibre_length), r


def test_cases_reach_the_minimum_fibre_length_and_both_models():
    at_bound = sum(r["fiber_at_lower_bound"] for c in BEZIER_CASES for r in c["records"])
    assert at_bound > 10
    damped = {c["opensim_settings"]["use_fiber_damping"] for c in BEZIER_CASES}
    assert damped == {True, False}


@pytest.mark.parametrize("case", [c for c in load_reference("opensim_equilibrium.json")["cases"]
                                  if c["muscle"] == "Millard2012EquilibriumMuscle"],
                         ids=lambda c: c["variant"])
def test_polished_default_equilibria(case):
    """The polished references (|residual| <= 1e-13 Fo): agreement to 1e-12 Fo
    (README: 9.7e-14 Fo)."""
    p, settings = case["parameters"], case["opensim_settings"]
    material = sm.Millard2012AxialMuscle(p["max_isometric_force"], p["optimal_fiber_length"],
                                         p["tendon_slack_length"],
                                         p["pennation_angle_at_optimal"], curves="opensim")
    material.set_properties(fibre_damping=settings["fiber_damping"],
                            minimum_activation=settings["minimum_activation"])
    for r in case["records"]:
        if r["converged"]:
            _, force = static_tendon_force(material, r["l"], r["activation"])
            assert abs(force - r["tendon_force"]) <= 1e-12 * p["max_isometric_force"], r


def test_symbolic_static_solve_agrees_with_the_numeric_one():
    case = next(c for c in BEZIER_CASES if c["name"] == "custom_tendon_and_large_pennation")
    material = material_of(case)
    solve = material.static_solve_function()
    for r in case["records"][::7]:
        lm, force, _ = solve(r["l"], 0.0, r["activation"])
        assert abs(float(force) - r["tendon_force"]) <= 1e-6 * material.max_iso_force, r


def test_opensim_rules_in_force():
    m = sm.Millard2012AxialMuscle(curves="opensim")
    assert (m.minimum_activation, m.fibre_damping) == (0.01, 0.1)
    assert m.maximum_pennation_angle == pytest.approx(math.acos(0.1), rel=1e-15)
    assert m.is_damped()
    used = m.curve_parameters_in_use()
    assert used["active_force_length"]["minimum_value"] == 0.0
    assert used["force_velocity"]["concentric_slope_at_vmax"] == 0.0
    m.fibre_damping = 0.0009                       # OpenSim's undamped model
    used = m.curve_parameters_in_use()
    assert used["active_force_length"]["minimum_value"] == 0.1
    assert (used["force_velocity"]["concentric_slope_at_vmax"],
            used["force_velocity"]["eccentric_slope_at_vmax"]) == (0.125, 0.075)
    assert float(m.normalized_fibre_force(0.1, 0.5, 0.5)) == pytest.approx(
        0.5 * float(m.curves_in_use()["force_velocity"](0.5)), rel=1e-12)  # no damping
    m.minimum_activation = 0.005
    with pytest.raises(ValueError, match=r"minimum_activation must be in \[0.01, 1\]"):
        m.check_properties()
    # the activation floor: a = 0 acts as 0.01
    m = sm.Millard2012AxialMuscle(curves="opensim")
    assert m.normalized_fibre_force(0.1, 0.0, 0.0) == pytest.approx(0.01, rel=1e-12)


def test_artisynth_curves_stay_the_default():
    m = sm.Millard2012AxialMuscle()
    assert not m.opensim_curves and m.minimum_activation == 0 and m.fibre_damping == 0
    assert m.active_force_length(0.5) == sm.curves.millard2012.active_force_length(0.5)
    assert m.minimum_fibre_length() == 0.0


def test_rigid_tendon_with_opensim_rules():
    m = sm.Millard2012AxialMuscle(100, 0.1, 0.2, 0.4, curves="opensim")
    m.rigid_tendon = True
    low = math.sqrt(m.minimum_fibre_length() ** 2 - m.fibre_height ** 2)
    assert m.compute_f(0.2 + 0.999 * low, -0.1, 0, 1.0) == 0.0    # below lmin: no force
    assert m.compute_f(0.2 + 0.1 * math.cos(0.4), -5.0, 0, 0.0) == 0.0   # never pushes
    lf = 0.1
    expected = 100 * 0.5 * math.cos(0.4)           # a fL(1) fV(0) cos(phi) at lf = lopt
    assert m.compute_f(0.2 + lf * math.cos(0.4), 0.0, 0, 0.5) == pytest.approx(expected,
                                                                              rel=1e-12)


def test_invalid_curve_parameters_name_the_property():
    m = sm.Millard2012AxialMuscle(curves="opensim")
    m.active_transition_norm_fibre_length = 0.3
    with pytest.raises(ValueError, match="active_.*transition_norm_fiber_length"):
        m.check_properties()
    with pytest.raises(ValueError, match="curves must be 'artisynth' or 'opensim'"):
        sm.Millard2012AxialMuscle(curves="bezier")
    m = sm.Millard2012AxialMuscle(curves="opensim")
    m.fibre_damping = ca.SX.sym("beta")
    with pytest.raises(ValueError, match="needs numeric fibre_damping"):
        m.curves_in_use()


def test_ad_derivatives_of_the_residual_match_finite_differences():
    case = next(c for c in BEZIER_CASES if c["name"] == "rajagopal2023_gasmed")
    material = material_of(case)
    x = ca.SX.sym("x", 4)
    g = material.equilibrium_residual(x[0], x[1], x[2], x[3])
    f = ca.Function("g", [x], [g, ca.jacobian(g, x)])
    point = np.array([0.45, 0.1, 0.05, 0.4])
    value, jac = (np.array(v).ravel() for v in f(point))
    h = 1e-6
    for i in range(4):
        step = np.zeros(4)
        step[i] = h
        fd = (float(f(point + step)[0]) - float(f(point - step)[0])) / (2 * h)
        assert jac[i] == pytest.approx(fd, rel=1e-6, abs=1e-6)


def test_symbolic_properties_and_code_generation():
    m = sm.Millard2012AxialMuscle(curves="opensim")
    lopt = ca.SX.sym("lopt")
    m.opt_fibre_length = lopt
    g = m.equilibrium_residual(0.3, 0.1, 0.0, 0.5)
    assert isinstance(g, ca.SX) and ca.depends_on(g, lopt)
    numeric = sm.Millard2012AxialMuscle(curves="opensim")
    assert float(ca.substitute(g, lopt, 0.1)) == pytest.approx(
        numeric.equilibrium_residual(0.3, 0.1, 0.0, 0.5), rel=1e-14)
    solve = numeric.static_solve_function()
    assert not solve.has_free()
    generator = ca.CodeGenerator("millard_opensim.c")
    generator.add(solve)
    assert "Millard2012AxialMuscle_static_solve" in generator.dump()


# --- imported from a file OpenSim wrote (tools/opensim_models.py) -----------------------

OSIM = os.path.join(DATA, "osim")
with open(os.path.join(OSIM, "expected.json")) as _f:
    EXPECTED = json.load(_f)["models"]["millard_opensim_curves.osim"]


def imported(name):
    from symmuscle.opensim_io import read_osim_muscles
    (muscle,) = read_osim_muscles(os.path.join(OSIM, "millard_opensim_curves.osim"),
                                  names=[name])
    return muscle


@pytest.mark.parametrize("name", [n for n, r in EXPECTED.items()
                                  if r["class"] == "Millard2012EquilibriumMuscle"])
def test_imported_curves_equal_opensims_in_force(name):
    material = imported(name).material
    assert material.opensim_curves
    in_use = material.curve_parameters_in_use()
    ours = {"ActiveForceLengthCurve": in_use["active_force_length"],
            "FiberForceLengthCurve": in_use["passive_force_length"],
            "TendonForceLengthCurve": in_use["tendon_force_length"],
            "ForceVelocityCurve": in_use["force_velocity"]}
    renamed = {"max_eccentric_velocity_force_multiplier":
               "max_eccentric_velocity_force_multiplier"}
    for curve, parameters in EXPECTED[name]["curves"].items():
        for key, value in parameters.items():
            assert ours[curve][renamed.get(key, key)] == value, (curve, key)
    assert material.is_damped() == EXPECTED[name]["use_fiber_damping"]


@pytest.mark.parametrize("name", list(EXPECTED))
def test_imported_static_tendon_force_equals_opensims(name):
    reference = EXPECTED[name]["equilibrium"]
    material = imported(name).material
    lm = material.compute_lm_with_constant_vm(reference["length"], 0.0, reference["activation"])
    force = material.tendon_force(reference["length"], lm)
    assert abs(force - reference["tendon_force"]) <= 1e-6 * material.max_iso_force
    assert lm == pytest.approx(reference["fiber_length_along_tendon"], rel=1e-6)
    properties = EXPECTED[name]["properties"]
    assert material.minimum_activation == properties["minimum_activation"]
    assert material.maximum_pennation_angle == properties["maximum_pennation_angle"]


@settings(max_examples=30, deadline=None)
@given(stretch=st.floats(0.3, 1.8), tendon=st.floats(0.97, 1.06),
       activation=st.floats(0.0, 1.0), pennation=st.floats(0.0, 0.7))
def test_static_solution_is_an_equilibrium_or_at_a_bound(stretch, tendon, activation,
                                                          pennation):
    m = sm.Millard2012AxialMuscle(500, 0.08, 0.2, pennation, curves="opensim")
    m.set_properties(active_min_norm_fibre_length=0.25,
                     active_transition_norm_fibre_length=0.77,
                     active_max_norm_fibre_length=1.9, active_shallow_ascending_slope=0.75)
    l = 0.2 * tendon + stretch * 0.08 * math.cos(pennation)
    lm = m.compute_lm_with_constant_vm(l, 0.0, activation)
    low = math.sqrt(m.minimum_fibre_length() ** 2 - m.fibre_height ** 2)
    assert low - 1e-15 <= lm <= max(l - 0.2, low) + 1e-15   # a short path: fibre at lmin
    g = m.equilibrium_residual(l, lm, 0.0, activation)
    at_bound = lm <= low * (1 + 1e-12) or lm >= (l - 0.2) * (1 - 1e-12)
    assert abs(g) <= 1e-12 or (at_bound and m.tendon_force(l, lm) <= 1e-9 * 500)
