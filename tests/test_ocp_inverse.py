"""ocp.inverse: MocoInverse's muscle-redundancy problem with prescribed
kinematics, on the project's arm (tests/data/osim/arm.osim)."""

import json
import os
import warnings

import numpy as np
import pytest

from ocp.inverse import (MuscleRedundancyProblem, PrescribedKinematics, QuinticSpline,
                         lowpass_filter, reserve_name)
from ocp.inverse.problem import DEFAULT_IPOPT_OPTIONS
from symmuscle.opensim_io import read_osim_model, write_storage

DATA = os.path.join(os.path.dirname(__file__), "data")
ARM = os.path.join(DATA, "osim", "arm.osim")
REFERENCE = os.path.join(DATA, "opensim_prescribed_kinematics.json")
COORDINATES = ("r_shoulder_elev", "r_elbow_flex")


def _reference_cases():
    with open(REFERENCE) as f:
        return json.load(f)["cases"]


@pytest.mark.parametrize("case", _reference_cases(), ids=lambda c: f"{len(c['time'])}")
def test_quintic_spline_is_opensims_gcvspline(case):
    """Values and two derivatives of PositionMotion's GCVSpline (degree 5,
    zero variance); GCVSPL's own smoothing residue bounds the agreement."""
    spline = QuinticSpline(case["time"], case["values"])
    points = np.array(case["points"])
    for derivative, key, tolerance in ((0, "values", 1e-8), (1, "first", 1e-6),
                                       (2, "second", 1e-4)):
        reference = np.array(case["spline"][key])
        scale = np.max(np.abs(reference))
        assert np.max(np.abs(spline(points, derivative) - reference)) < tolerance * scale


@pytest.mark.parametrize("case", [c for c in _reference_cases() if "filtered" in c],
                         ids=lambda c: f"{len(c['time'])}")
def test_lowpass_filter_is_opensims(case):
    filtered = lowpass_filter(case["time"], case["values"], 6.0)
    assert np.allclose(case["filtered_time"], case["time"])
    assert np.max(np.abs(filtered - np.array(case["filtered"]))) < 1e-12


def test_spline_interpolates_and_derivatives_match_differences():
    time = np.linspace(0, 1, 21)
    values = np.sin(3 * time) + time ** 2
    spline = QuinticSpline(time, values)
    assert np.max(np.abs(spline(time) - values)) < 1e-12
    t, h = np.linspace(0.05, 0.95, 37), 1e-5
    assert np.allclose(spline(t, 1), (spline(t + h) - spline(t - h)) / (2 * h), atol=1e-6)
    assert np.allclose(spline(t, 2), (spline(t + h, 1) - spline(t - h, 1)) / (2 * h),
                       atol=1e-5)


def arm_model():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = read_osim_model(ARM)
    for muscle in model.axial_springs():
        muscle.activation_dynamics = True
        muscle.material.rigid_tendon = False
        muscle.material.tendon_force_state = True
    return model


def motion_table(path, coordinates=COORDINATES, final=0.6):
    time = np.linspace(0.0, final, 31)
    columns = {"/jointset/r_shoulder/r_shoulder_elev/value": 0.3 + 0.2 * np.sin(4 * time),
               "/jointset/r_elbow/r_elbow_flex/value": 1.0 - 0.5 * np.cos(5 * time),
               "/forceset/BIClong/activation": 0.1 + 0 * time}
    keep = {k: v for k, v in columns.items()
            if not k.endswith("/value") or k.split("/")[-2] in coordinates}
    write_storage(path, time, keep)
    return path


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    path = motion_table(tmp_path_factory.mktemp("inverse") / "motion.sto")
    problem = MuscleRedundancyProblem(arm_model(), path, reserves=1.0, mesh_interval=0.05,
                                      tolerance=1e-6, minimize_sum_squared_activations=True)
    return problem, problem.solve()


def test_solution_meets_the_models_own_equations_of_motion(solved):
    """The model's full DAE residual (not the precomputed gains) at the
    solution: speed rows = reserve forces, tendon-force rows = 0, at every
    point."""
    problem, solution = solved
    assert solution.success, solution.status
    dae = problem.dae
    n = len(solution.time)
    x, xdot = np.zeros((dae.nx, n)), np.zeros((dae.nx, n))
    for i, name in enumerate(dae.state_names):
        owner, _, kind = name.rpartition(".")
        x[i] = solution[name]
        xdot[i] = solution[f"{owner}.speed"] if kind == "value" else \
            solution[f"{owner}.acceleration"] if kind == "speed" else \
            solution[f"{owner}.tendon_force_rate"] if kind == "normalized_tendon_force" else 0
    u = np.array([solution[name] for name in dae.input_names])
    rows = np.asarray(dae.residual_function().map(n)(
        xdot, x, np.zeros((0, n)), u, np.tile(dae.p0[:, None], n),
        solution.time))
    for coordinate in problem.coordinates:
        row = rows[dae.state_names.index(f"{coordinate}.speed")]
        reserve = problem.reserves[coordinate] * solution[
            f"{reserve_name(problem.model, coordinate)}.control"]
        assert np.max(np.abs(row - reserve)) < 1e-6 * max(1.0, np.max(np.abs(reserve)))
    for muscle in problem.muscles:
        row = rows[dae.state_names.index(f"{muscle.name}.normalized_tendon_force")]
        assert np.max(np.abs(row)) < 1e-6
    assert solution.motion_residual < 1e-6
    assert np.allclose(solution[f"{problem.muscles[0].name}.activation"][0],
                       solution[f"{problem.muscles[0].name}.excitation"][0], atol=1e-6)


def test_assembled_derivatives_are_casadis_of_the_nlp(solved):
    """The pointwise jac_g and hess_lag the solver is given equal CasADi's own
    derivatives of the NLP, at random points and multipliers."""
    import casadi as ca

    problem, _ = solved
    built = problem.build()
    nlp = built["nlp"]
    jac_g = built["solver"].get_function("nlp_jac_g")
    hess_lag = built["solver"].get_function("nlp_hess_l")
    sigma, lam = ca.MX.sym("sigma"), ca.MX.sym("lam", nlp["g"].numel())
    lagrangian = sigma * nlp["f"] + ca.dot(lam, nlp["g"])
    reference = ca.Function("reference", [nlp["x"], sigma, lam],
                            [nlp["g"], ca.jacobian(nlp["g"], nlp["x"]),
                             ca.triu(ca.hessian(lagrangian, nlp["x"])[0])])
    rng = np.random.default_rng(3)
    for _ in range(3):
        w = built["w0"] + 0.05 * rng.standard_normal(built["w0"].size)
        multipliers = rng.standard_normal(nlp["g"].numel())
        g, jac, hess = (np.asarray(ca.densify(m)) for m in reference(w, 0.7, multipliers))
        ours_g, ours_jac = (np.asarray(ca.densify(m)) for m in jac_g(w, []))
        ours_hess = np.asarray(ca.densify(hess_lag(w, [], 0.7, multipliers)))
        assert np.max(np.abs(ours_g - g)) <= 1e-12 * max(1.0, np.max(np.abs(g)))
        assert np.max(np.abs(ours_jac - jac)) <= 1e-12 * max(1.0, np.max(np.abs(jac)))
        assert np.max(np.abs(ours_hess - hess)) <= 1e-12 * max(1.0, np.max(np.abs(hess)))
        assert np.max(np.abs(hess)) > 0


def test_default_barrier_update_converges_in_few_iterations(solved):
    """README: the predictor-corrector barrier update solves this arm in 19
    iterations (probing 33, adaptive 28-31); held within a factor of 3."""
    problem, solution = solved
    assert problem.settings.barrier_update == "predictor-corrector"
    assert solution.success and solution.iterations <= 60


def test_mumps_without_permuting_scaling_by_default_and_overridable(solved, tmp_path):
    """The default Ipopt options (DEFAULT_IPOPT_OPTIONS) switch MUMPS's
    permuting scaling off; the caller's options win and are kept; solved
    with MUMPS's automatic choice instead, the arm reaches the same optimum."""
    problem, solution = solved
    ipopt = problem.settings.nlpsol_options()["ipopt"]
    assert ipopt["mumps_permuting_scaling"] == 0 == DEFAULT_IPOPT_OPTIONS[
        "mumps_permuting_scaling"]
    path = motion_table(tmp_path / "motion.sto")
    automatic = MuscleRedundancyProblem(
        arm_model(), path, reserves=1.0, mesh_interval=0.05, tolerance=1e-6,
        minimize_sum_squared_activations=True,
        options={"ipopt": {"mumps_permuting_scaling": 7, "mumps_pivtol": 1e-5}})
    ipopt = automatic.settings.nlpsol_options()["ipopt"]
    assert ipopt["mumps_permuting_scaling"] == 7 and ipopt["mumps_pivtol"] == 1e-5
    other = automatic.solve()
    assert other.success, other.status
    assert abs(other.objective - solution.objective) <= 1e-7 * solution.objective


def test_objective_terms_add_up(solved):
    problem, solution = solved
    terms = solution.objective_terms
    assert set(terms) == {"excitation_effort", "activation_effort", "tendon_force_rates"}
    assert abs(sum(terms.values()) - solution.objective) < 1e-9 * max(1, solution.objective)
    weights = problem.quadrature_weights()
    excitations = sum(solution[f"{m.name}.excitation"] ** 2 for m in problem.muscles)
    reserves = sum(solution[n] ** 2 for n in solution.names() if n.endswith(".control"))
    assert abs(weights @ (excitations + reserves) - terms["excitation_effort"]) < 1e-9
    assert abs(np.sum(weights) - 0.6) < 1e-12


def test_moment_arms_are_minus_dl_dq_and_the_gains_minus_moment_arms(solved):
    problem, _ = solved
    mech = problem.mechanics()
    assert np.max(np.abs(mech.tension_gains + mech.moment_arms)) < 1e-9
    from ocp.inverse import motion_mechanics

    h = 1e-6
    forces = np.array([m.material.max_iso_force for m in problem.muscles])
    names = [m.name for m in problem.muscles]
    for j in range(len(problem.coordinates)):
        step = np.zeros_like(mech.q)
        step[:, j] = h
        plus, minus = (motion_mechanics(problem.dae, names, forces, problem.coordinates, [],
                                        mech.times, mech.q + s, mech.qdot, mech.qddot)
                       for s in (step, -step))
        derivative = (plus.lengths - minus.lengths) / (2 * h)
        assert np.max(np.abs(-derivative - mech.moment_arms[:, j, :])) < 1e-7


def test_moment_arm_gains_are_the_per_muscle_cases(solved, monkeypatch):
    """The tension gains taken as minus the moment arms (checked by one case
    with every tendon force at 1) equal one case per muscle, which a failed
    check falls back to (forced here)."""
    from ocp.inverse import mechanics as module

    problem, _ = solved
    mech = problem.mechanics()
    forces = np.array([m.material.max_iso_force for m in problem.muscles])
    names = [m.name for m in problem.muscles]
    arguments = (problem.dae, names, forces, problem.coordinates, [], mech.times, mech.q,
                 mech.qdot, mech.qddot)
    fast = module.motion_mechanics(*arguments)
    monkeypatch.setattr(module, "GAIN_CHECK_TOLERANCE", -1.0)      # every check fails
    each = module.motion_mechanics(*arguments)
    assert fast.tension_gains_from == "moment_arms" and each.tension_gains_from == "cases"
    assert np.abs(fast.tension_gains).max() > 0.01
    np.testing.assert_allclose(fast.tension_gains, each.tension_gains, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fast.required, each.required)


def test_given_mechanics_replace_the_models(solved):
    """use_mechanics: the same numbers give the same optimum; doubled moment
    arms give another one that meets the doubled equations; wrong shapes are
    refused."""
    import dataclasses

    problem, solution = solved
    mech = problem.mechanics()
    again = MuscleRedundancyProblem(problem.model, problem.kinematics, reserves=1.0,
                                    mesh_interval=0.05, tolerance=1e-6,
                                    minimize_sum_squared_activations=True)
    again.use_mechanics(mech)
    assert abs(again.solve().objective - solution.objective) < 1e-9
    doubled = dataclasses.replace(mech, moment_arms=2 * mech.moment_arms,
                                  tension_gains=2 * mech.tension_gains)
    again.use_mechanics(doubled)
    stronger = again.solve()
    assert stronger.success and stronger.motion_residual < 1e-6
    assert abs(stronger.objective - solution.objective) > 1e-3 * solution.objective
    with pytest.raises(ValueError, match="mechanics.lengths"):
        again.use_mechanics(dataclasses.replace(mech, lengths=mech.lengths[:, :2]))
    with pytest.raises(ValueError, match="mechanics.times"):
        again.use_mechanics(dataclasses.replace(mech, times=mech.times + 0.01))


def test_kinematics_reproduce_the_table(tmp_path):
    path = motion_table(tmp_path / "motion.sto")
    kinematics = PrescribedKinematics.from_table(path, COORDINATES)
    q, qdot, _ = kinematics.evaluate(kinematics.time)
    assert np.max(np.abs(q[:, 1] - (1.0 - 0.5 * np.cos(5 * kinematics.time)))) < 1e-12
    inner = (kinematics.time > 0.1) & (kinematics.time < 0.5)
    assert np.max(np.abs(qdot[inner, 1] - 2.5 * np.sin(5 * kinematics.time[inner]))) < 1e-4


def test_solution_writes_opensim_paths(solved, tmp_path):
    _, solution = solved
    from symmuscle.opensim_io import read_storage

    table = read_storage(solution.write_sto(tmp_path / "inverse.sto"))
    assert "/forceset/BIClong/normalized_tendon_force" in table
    assert "/jointset/elbow/r_elbow_flex/value" in table
    assert "/forceset/reserve_jointset_elbow_r_elbow_flex" in table
    assert np.allclose(table["/forceset/BIClong"], solution["BIClong.excitation"])


def test_bad_input_names_the_parameter(tmp_path):
    model = arm_model()
    partial = motion_table(tmp_path / "partial.sto", coordinates=("r_elbow_flex",))
    with pytest.raises(ValueError, match="r_shoulder_elev"):
        MuscleRedundancyProblem(model, partial)
    full = motion_table(tmp_path / "full.sto")
    with pytest.raises(ValueError, match="final_time"):
        MuscleRedundancyProblem(model, full, final_time=0.7)
    with pytest.raises(ValueError, match="initial_time"):
        MuscleRedundancyProblem(model, full, initial_time=-0.1)
    with pytest.raises(ValueError, match=r"reserves.*\(0.0, inf\)"):
        MuscleRedundancyProblem(model, full, reserves=-2.0)
    with pytest.raises(ValueError, match="reserves.*not prescribed"):
        MuscleRedundancyProblem(model, full, reserves={"knee": 1.0})
    with pytest.raises(ValueError, match="mesh_interval"):
        MuscleRedundancyProblem(model, full, mesh_interval=0)
    with pytest.raises(ValueError, match="barrier_update must be one of"):
        MuscleRedundancyProblem(model, full, barrier_update="fast")
    with pytest.raises(ValueError, match="options must be a mapping"):
        MuscleRedundancyProblem(model, full, options="mumps_permuting_scaling=0")
    with pytest.raises(ValueError, match=r"options\['ipopt'\] must be a mapping"):
        MuscleRedundancyProblem(model, full, options={"ipopt": 0})
    rigid = arm_model()
    rigid.axial_springs()[0].material.tendon_force_state = False
    with pytest.raises(ValueError, match="BIClong"):
        MuscleRedundancyProblem(rigid, full)
    with pytest.raises(ValueError, match="cutoff"):
        lowpass_filter([0, 1, 2, 3], [1, 2, 3, 4], -6.0)


def test_affine_parts_refuse_a_nonlinear_nlp():
    """The assembled derivatives assume linearity outside the muscle laws; a
    nonlinear constraint or stacking is refused, naming which part."""
    import casadi as ca

    from ocp.inverse.derivatives import AffineParts

    w, Y = ca.MX.sym("w", 3), ca.MX.sym("Y", 2, 1)
    linear = AffineParts(w, Y, ca.vertcat(w[0] + 2 * Y[0], w[1] - Y[1]),
                         ca.vertcat(w[2], 1.0), ca.sumsqr(w))
    assert np.array_equal(np.asarray(ca.densify(linear.G_y)), [[2, 0], [0, -1]])
    assert np.array_equal(np.asarray(linear.V0).ravel(), [0, 1])
    assert np.array_equal(np.asarray(ca.densify(linear.d2f)), 2 * np.eye(3))
    with pytest.raises(ValueError, match="dg/dw is not constant"):
        AffineParts(w, Y, ca.vertcat(w[0] ** 2, Y[1]), ca.vertcat(w[2], 1.0), ca.sumsqr(w))
    with pytest.raises(ValueError, match="dg/dY is not constant"):
        AffineParts(w, Y, ca.vertcat(w[0], Y[1] ** 2), ca.vertcat(w[2], 1.0), ca.sumsqr(w))
    with pytest.raises(ValueError, match="dV/dw is not constant"):
        AffineParts(w, Y, ca.vertcat(w[0], Y[1]), ca.vertcat(ca.sin(w[2]), 1.0), ca.sumsqr(w))
    with pytest.raises(ValueError, match="objective's Hessian is not constant"):
        AffineParts(w, Y, ca.vertcat(w[0], Y[1]), ca.vertcat(w[2], 1.0), ca.sum1(w ** 3))
