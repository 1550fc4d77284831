"""Muscle replacement on import (symmuscle.opensim_io.replace_muscles) against
OpenSim's DeGrooteFregly2016Muscle.replaceMuscles on the project's models
(reference: tools/opensim_replaced_muscles.py -> tests/data/opensim_replaced_muscles.json)."""

import json
import warnings
from pathlib import Path

import pytest

from symmuscle.materials import DeGrooteFregly2016AxialMuscle
from symmuscle.opensim_io import read_osim_model, replace_muscles

DATA = Path(__file__).parent / "data"
REFERENCE = json.loads((DATA / "opensim_replaced_muscles.json").read_text())["models"]

#: OpenSim property -> (symmuscle material attribute or muscle attribute, where)
MATERIAL = {"max_isometric_force": "max_iso_force", "optimal_fiber_length": "opt_fibre_length",
            "tendon_slack_length": "tendon_slack_length",
            "pennation_angle_at_optimal": "opt_pennation_angle",
            "max_contraction_velocity": "max_contraction_velocity",
            "ignore_tendon_compliance": "rigid_tendon", "fiber_damping": "fibre_damping",
            "tendon_strain_at_one_norm_force": "tendon_strain_at_one_norm_force",
            "passive_fiber_strain_at_one_norm_force": "passive_fibre_strain_at_one_norm_force",
            "active_force_width_scale": "active_force_width_scale",
            "ignore_passive_fiber_force": "ignore_passive_fibre_force",
            "activation_time_constant": "activation_time_constant",
            "deactivation_time_constant": "deactivation_time_constant",
            "activation_dynamics_smoothing": "activation_dynamics_smoothing"}
MUSCLE = {"activation_time_constant": "activation_time_constant",
          "deactivation_time_constant": "deactivation_time_constant",
          "activation_dynamics_smoothing": "activation_smoothing"}


def _replaced(file_name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = read_osim_model(DATA / "osim" / file_name)
    ranges = replace_muscles(model)
    return {m.name: m for m in model.axial_springs()}, ranges


@pytest.mark.parametrize("file_name", sorted(REFERENCE))
def test_replaced_properties_match_opensim(file_name):
    muscles, ranges = _replaced(file_name)
    assert set(muscles) >= set(REFERENCE[file_name])
    for name, expected in REFERENCE[file_name].items():
        muscle = muscles[name]
        assert isinstance(muscle.material, DeGrooteFregly2016AxialMuscle), name
        for prop, attribute in MATERIAL.items():
            assert getattr(muscle.material, attribute) == pytest.approx(expected[prop]), \
                (name, prop)
        for prop, attribute in MUSCLE.items():
            assert getattr(muscle, attribute) == pytest.approx(expected[prop]), (name, prop)
        assert muscle.activation_dynamics == (not expected["ignore_activation_dynamics"])
        assert not muscle.material.tendon_force_state       # 'explicit' mode
        if expected["class_before"] == "DeGrooteFregly2016Muscle":
            assert name not in ranges                       # kept as it was
        else:
            assert not muscle.opensim_activation
            assert ranges[name] == pytest.approx((expected["min_control"],
                                                  expected["max_control"]))


@pytest.mark.parametrize("file_name", sorted(REFERENCE))
def test_replaced_curves_reach_one_at_the_copied_strains(file_name):
    """The copied strains are where the De Groote passive and tendon curves
    give one normalized force: the curves really use them."""
    muscles, _ = _replaced(file_name)
    for name, expected in REFERENCE[file_name].items():
        material = muscles[name].material
        passive = float(material.passive_force_length(
            1 + expected["passive_fiber_strain_at_one_norm_force"]))
        tendon = float(material.tendon_force_length(
            1 + expected["tendon_strain_at_one_norm_force"]))
        assert passive == pytest.approx(1.0, abs=1e-12), name
        assert tendon == pytest.approx(1.0, abs=1e-12), name


def test_unknown_muscle_model_is_refused():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = read_osim_model(DATA / "osim" / "forces.osim")
    with pytest.raises(ValueError, match="muscle_model must be one of"):
        replace_muscles(model, "Thelen2003")
