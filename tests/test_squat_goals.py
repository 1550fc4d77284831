"""The goals of the squat-to-stand race: StateRateEffort (Moco's
implicit-dynamics penalties) against Simpson quadrature by hand, the
recomputation of Moco's terms, and (with the third-party model, named by
SYMMUSCLE_SQUAT_MODEL) our goal expressions on Moco's recorded solution."""

import json
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ocp.goals import StateRateEffort
from ocp.reference_problems import hanging_muscle_problem
from ocp.squat_to_stand import (_simpson_weights, moco_objective_terms, our_names_of_moco,
                                residual_on_trajectory, squat_to_stand_problem,
                                terms_on_trajectory)

ROOT = Path(__file__).resolve().parents[1]
MOCO_RESULT = ROOT / "benchmarks" / "results" / "moco_squat_to_stand.json"
SQUAT_MODEL = os.environ.get("SYMMUSCLE_SQUAT_MODEL", "")


def test_state_rate_effort_is_simpson_of_weighted_squared_rates():
    intervals = 4
    problem = hanging_muscle_problem(intervals=intervals)
    goal = problem.add_goal(StateRateEffort(
        {"height.speed": 2.0, "muscle.normalized_tendon_force": 1.0}, weight=0.5, name="rates"))
    built = problem.build()
    nlp = built["nlp"]
    value = ca.Function("v", [nlp.w, nlp.P], [nlp.goal_values[problem.goals.index(goal)]])
    rng = np.random.default_rng(3)
    w = rng.uniform(-2, 2, nlp.w.numel())
    tf = 0.37
    w[-1] = tf                                       # the free final time is last
    offset, rates = 0, []
    for kind, symbol, tau in nlp.blocks:
        if kind == "xdot":
            rates.append((tau, w[offset:offset + symbol.numel()]))
        offset += symbol.numel()
    rates.sort(key=lambda item: item[0])
    speed, force = (problem.dae.state_names.index(n)
                    for n in ("height.speed", "muscle.normalized_tendon_force"))
    integrand = np.array([2.0 * r[speed] ** 2 + r[force] ** 2 for _, r in rates])
    weights = _simpson_weights(np.linspace(0, tf, 2 * intervals + 1))
    assert len(rates) == 2 * intervals + 1
    assert float(value(w, built["p"])) == pytest.approx(float(weights @ integrand), rel=1e-12)


def test_simpson_weights_integrate_cubics_exactly():
    times = np.linspace(0.2, 1.7, 11)
    assert _simpson_weights(times) @ (times ** 3 - times) == pytest.approx(
        (1.7 ** 4 - 0.2 ** 4) / 4 - (1.7 ** 2 - 0.2 ** 2) / 2, rel=1e-13)


def test_state_rate_effort_refuses_a_negative_factor():
    with pytest.raises(ValueError, match="factor of 'height.speed' must be in"):
        StateRateEffort({"height.speed": -1.0})


def _recorded_moco():
    result = json.loads(MOCO_RESULT.read_text())
    if not result["solution"].get("derivatives"):
        pytest.skip("the recorded Moco solve has no derivatives")
    return result


def test_moco_terms_recomputed_from_its_solution_sum_to_its_objective():
    moco = _recorded_moco()
    terms = moco_objective_terms(moco)
    assert terms["objective"] == pytest.approx(moco["objective"], rel=1e-9)
    assert terms["effort"] == moco["objective_terms"]["effort"]
    assert 0 < terms["tendon_force_rates"] < terms["accelerations"] < terms["effort"]


def test_moco_names_map_onto_ours_without_the_patella():
    names = our_names_of_moco(_recorded_moco()["solution"], ["vas_int_r.excitation"])
    assert names["states"]["/jointset/knee_r/knee_extension_r/value"] == "knee_extension_r.value"
    assert names["states"]["/forceset/med_gas_r/normalized_tendon_force"] == \
        "med_gas_r.normalized_tendon_force"
    assert names["controls"]["/forceset/vas_int_r"] == "vas_int_r.excitation"
    assert names["controls"]["/forceset/lumbar_extension"] == "lumbar_extension.control"
    assert names["rates"]["/jointset/hip_r/hip_extension_r/accel"] == "hip_extension_r.speed"
    assert not any("beta" in name for table in names.values() for name in table.values())
    assert len(names["states"]) == 23 and len(names["rates"]) == 4 + 6


@pytest.mark.skipif(not os.path.isfile(SQUAT_MODEL),
                    reason="needs squat_to_stand_4dof9musc.osim (stanfordnmbl/mocopaper) "
                           "named by SYMMUSCLE_SQUAT_MODEL")
def test_our_goals_on_moco_solution_give_moco_objective():
    moco = _recorded_moco()
    ours = terms_on_trajectory(squat_to_stand_problem(SQUAT_MODEL), moco["solution"])
    expected = moco_objective_terms(moco)
    for name, value in expected.items():
        assert ours[name] == pytest.approx(value, rel=1e-9), name


@pytest.mark.skipif(not os.path.isfile(SQUAT_MODEL),
                    reason="needs squat_to_stand_4dof9musc.osim (stanfordnmbl/mocopaper) "
                           "named by SYMMUSCLE_SQUAT_MODEL")
def test_our_skeleton_follows_moco_solution():
    """The lumbar coordinate has no muscle: its row is the skeletons' agreement."""
    residual = residual_on_trajectory(squat_to_stand_problem(SQUAT_MODEL),
                                      _recorded_moco()["solution"])
    assert residual["lumbar_extension.speed"] < 1e-5                # N m
    assert all(value == 0 for name, value in residual.items()
               if name.endswith((".value", ".activation")))
    assert residual["knee_extension_r.speed"] < 2.0               # the wrapped paths
