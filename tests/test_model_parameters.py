"""Material properties as CasADi symbols: entries of the model DAE's parameter
vector ``p``, with values from ``MechModel.set_parameter``."""

import casadi as ca
import numpy as np
import pytest

from ocp import excitation_tracking as et
from symmuscle.materials import LinearAxialMaterial
from symmuscle.model import AxialSpring, MechModel, Particle
from symmuscle.simulation import simulate


def antagonists(symbolic, excitations=et.TRUE_EXCITATIONS):
    """The excitation-tracking model; with ``symbolic`` the left Fo (100 N) and the
    right tendon slack length (0.2 m) are symbols.  Muscle lengths start at
    the equilibrium the DAE builder computes (not set by hand)."""
    model = et.build_model(excitations)
    for name in ("left", "right"):
        model.find(name).set_muscle_length(None)
    if symbolic:
        model.find("left").material.max_iso_force = ca.SX.sym("Fo_left")
        model.find("right").material.tendon_slack_length = ca.SX.sym("T_right")
        model.set_parameter("Fo_left", 100.0)
        model.set_parameter("T_right", 0.2)
    return model


def test_symbolic_properties_simulate_like_numeric_ones():
    numeric = simulate(antagonists(False), 0.3, 0.001, "radau_iia")
    symbolic = simulate(antagonists(True), 0.3, 0.001, "radau_iia")
    assert np.ptp(numeric["mass.position"][:, 0]) > 1e-3          # it moves
    for name in ("mass.position", "left.force", "right.force", "left.muscle_length",
                 "right.muscle_length"):
        assert np.max(np.abs(symbolic[name] - numeric[name])) < 1e-12, name


def test_parameter_layout_names_and_values():
    dae = antagonists(True).dae()
    fixed = antagonists(False).dae()
    assert dae.parameter_names == fixed.parameter_names + ["Fo_left", "T_right"]
    assert len(fixed.parameter_names) == 12          # two anchors: position, velocity
    np.testing.assert_array_equal(dae.p0, np.concatenate([fixed.p0, [100.0, 0.2]]))
    np.testing.assert_array_equal(dae.x0, fixed.x0)  # same initial equilibrium
    assert dae.parameter_names[-2:] == ["Fo_left", "T_right"]
    assert dae.p0[-2:].tolist() == [100.0, 0.2]
    # the left tendon force is Fo * f_T(...): doubling p's Fo doubles it at the same state
    p = dae.p0.copy()
    p[-2] = 200.0
    base, doubled = dae.evaluate_outputs(dae.x0), dae.evaluate_outputs(dae.x0, p=p)
    assert base["left.force"] > 1.0
    assert doubled["left.force"] == pytest.approx(2 * base["left.force"], rel=1e-14)
    assert doubled["right.force"] == base["right.force"]


def test_a_shared_symbol_is_one_parameter():
    model = antagonists(False)
    fo = ca.SX.sym("Fo")
    for name in ("left", "right"):
        model.find(name).material.max_iso_force = fo
    model.set_parameter("Fo", 100.0)
    dae = model.dae()
    assert dae.parameter_names[-1] == "Fo" and dae.parameters.size == 13


def spring_model(stiffness):
    model = MechModel("mech")
    model.set_gravity(0, 0, 0)
    anchor = model.add_particle(Particle("anchor", 1.0, 0, 0, 0))
    anchor.set_dynamic(False)
    model.add_particle(Particle("mass", 2.0, 0.3, 0, 0))
    spring = AxialSpring("spring", rest_length=0.1, material=LinearAxialMaterial(1.0, 0.0))
    spring.material.stiffness = stiffness
    model.attach_axial_spring(anchor, model.particle("mass"), spring)
    return model


def test_elastic_energy_uses_the_parameter_value():
    model = spring_model(ca.SX.sym("k"))
    model.set_parameter("k", 40.0)
    dae = model.dae()
    energy = dae.evaluate_outputs(dae.x0)["mech.potential_energy"]
    assert energy == pytest.approx(0.5 * 40.0 * 0.2 ** 2, rel=1e-13)
    p = dae.p0.copy()
    p[-1] = 10.0
    assert dae.evaluate_outputs(dae.x0, p=p)["mech.potential_energy"] == \
        pytest.approx(0.5 * 10.0 * 0.2 ** 2, rel=1e-13)


def test_missing_value_is_a_clear_error():
    model = antagonists(False)
    model.find("left").material.max_iso_force = ca.SX.sym("Fo_left")
    with pytest.raises(ValueError, match="no value for parameter 'Fo_left'"):
        model.dae()
    with pytest.raises(ValueError, match="'Fo_left'"):
        model.get_parameter("Fo_left")


def test_two_symbols_with_one_name_are_rejected():
    model = antagonists(False)
    model.find("left").material.max_iso_force = ca.SX.sym("Fo")
    model.find("right").material.max_iso_force = ca.SX.sym("Fo")
    model.set_parameter("Fo", 100.0)
    with pytest.raises(ValueError, match="two different symbols are named 'Fo'"):
        model.dae()
    model = antagonists(False)
    model.find("left").material.max_iso_force = ca.SX.sym("left_anchor.position.x")
    model.set_parameter("left_anchor.position.x", 100.0)
    with pytest.raises(ValueError, match="'left_anchor.position.x' is already a parameter"):
        model.dae()


def test_expressions_and_out_of_range_values_are_rejected():
    model = antagonists(False)
    model.find("left").material.max_iso_force = 2 * ca.SX.sym("Fo")
    with pytest.raises(ValueError, match="'max_iso_force' must be a number or a plain"):
        model.dae()
    model = antagonists(False)
    model.find("left").material.max_iso_force = ca.SX.sym("Fo_left")
    model.set_parameter("Fo_left", -5.0)
    with pytest.raises(ValueError, match=r"parameter 'Fo_left'.*max_iso_force must be in"):
        model.dae()
    with pytest.raises(ValueError, match="'Fo_left' must be a finite number"):
        model.set_parameter("Fo_left", float("nan"))
