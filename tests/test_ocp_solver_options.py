"""Solver options that cannot mislead: validated tolerances, success only
when the final iterate is feasible, user errors that propagate, control
bounds within the physical range, Moco's spellings, free times from zero."""

import math

import casadi as ca
import numpy as np
import pytest

import ocp
from ocp.reference_problems import hanging_muscle_problem
from ocp.settings import SolverSettings
from symmuscle.dae import ImplicitDAE


def double_integrator(force_range=None):
    x, xdot, u = ca.SX.sym("x", 2), ca.SX.sym("xdot", 2), ca.SX.sym("u")
    bounds = {} if force_range is None else {"f": force_range}
    return ImplicitDAE(x=x, xdot=xdot, u=u, residual=ca.vertcat(xdot[0] - x[1], xdot[1] - u),
                       state_names=["q", "v"], input_names=["f"], input_bounds=bounds)


def rest_to_rest(problem, distance=1.0):
    problem.set_initial("q", 0).set_initial("v", 0).set_final("q", distance).set_final("v", 0)
    return problem


def effort_problem(dae=None, intervals=10):
    problem = rest_to_rest(ocp.OptimalControlProblem(dae or double_integrator(), 1.0, intervals))
    problem.minimize_effort()
    return problem


@pytest.mark.parametrize("name", ["tolerance", "constraint_tolerance"])
@pytest.mark.parametrize("value", [0.0, -1e-6, math.inf, math.nan, "tight"])
def test_tolerances_must_be_positive_and_finite(name, value):
    problem = effort_problem()
    with pytest.raises(ValueError, match=rf"{name} must be .*\(0, inf\)"):
        problem.solve(quiet=True, **{name: value})


def test_other_settings_are_checked():
    with pytest.raises(ValueError, match="max_iterations must be an integer"):
        SolverSettings(max_iterations=-1)
    with pytest.raises(ValueError, match="max_iterations must be an integer"):
        SolverSettings(max_iterations=2.5)
    with pytest.raises(ValueError, match="solver must be an available casadi nlpsol plugin"):
        SolverSettings(solver="no_such_solver")


def test_constraint_tolerance_defaults_to_the_tighter_of_the_two():
    assert SolverSettings(tolerance=1e3).constraint_tolerance == 1e-6
    assert SolverSettings(tolerance=1e-9).constraint_tolerance == 1e-9
    ipopt = SolverSettings(tolerance=1e-3, constraint_tolerance=1e-7).nlpsol_options()["ipopt"]
    assert ipopt["tol"] == 1e-3 and ipopt["dual_inf_tol"] == 1e-3
    assert ipopt["constr_viol_tol"] == 1e-7 and ipopt["acceptable_constr_viol_tol"] == 1e-7


def test_a_loose_optimality_tolerance_still_returns_a_feasible_solution():
    # tolerance 1e3 once returned the initial guess (violation 10) as a success
    solution = effort_problem().solve(quiet=True, tolerance=1e3)
    assert solution.success
    assert solution.stats["constraint_violation"] <= 1e-6
    assert solution["q"][-1] == pytest.approx(1.0, abs=1e-6)


def test_success_requires_the_final_iterate_to_be_feasible():
    # Ipopt is allowed a loose constraint tolerance; the returned iterate is
    # checked against the one asked for, which it misses
    problem = effort_problem()
    options = {"ipopt": {"constr_viol_tol": 10.0, "acceptable_constr_viol_tol": 10.0,
                         "tol": 1e3, "dual_inf_tol": 1e3, "compl_inf_tol": 1e3}}
    with pytest.raises(ocp.SolveError) as info:
        problem.solve(quiet=True, constraint_tolerance=1e-6, options=options)
    error = info.value
    assert error.solution.stats["solver_success"]          # Ipopt itself said success
    assert error.solution.stats["constraint_violation"] > 1e-6
    assert "exceeds constraint_tolerance 1e-06" in error.status
    assert not error.solution.success
    assert len(error.solution["q"]) == 21                  # the iterate is handed back


def test_a_path_constraint_that_raises_propagates():
    problem = effort_problem()
    problem.add_path_constraint(lambda v: v["velocity"], -2, 2)      # no such variable
    with pytest.raises(ValueError, match="unknown variable 'velocity'"):
        problem.solve(quiet=True)


@pytest.mark.parametrize("transcription", ["trapezoidal", "hermite_simpson", "radau"])
def test_path_constraints_hold_at_every_point(transcription):
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), 1.0, 10,
                                                     transcription))
    problem.minimize_effort()
    problem.add_path_constraint(lambda v: v["v"], -1.0, 1.2)      # unconstrained peak: 1.5
    solution = problem.solve(quiet=True, tolerance=1e-8)
    assert solution["v"].max() == pytest.approx(1.2, abs=1e-6)


def test_control_bounds_are_intersected_with_the_physical_range():
    problem = effort_problem(double_integrator(force_range=(-3.0, 3.0)))
    problem.set_bounds("f", -10.0, 1.5)
    assert problem.bounds["f"] == (-3.0, 1.5)
    problem.set_bounds("f", 2.0, None)
    assert problem.bounds["f"] == (2.0, 3.0)
    with pytest.raises(ValueError, match=r"bounds of 'f' \[4.0, 5.0\] lies outside the physical "
                                         r"range \[-3.0, 3.0\]"):
        problem.set_bounds("f", 4.0, 5.0)
    with pytest.raises(ValueError, match="initial value of 'f'"):
        problem.set_initial("f", 3.5)


def test_an_excitation_never_leaves_zero_to_one():
    # with bounds [0, 1.5] on the excitation the minimum-time hanging muscle
    # once returned excitation 1.5 as a success
    problem = hanging_muscle_problem()
    problem.set_bounds("muscle.excitation", 0.01, 1.5)
    assert problem.bounds["muscle.excitation"] == (0.01, 1.0)


def test_physical_bounds_of_model_excitations():
    from symmuscle.materials import SimpleAxialMuscle
    from symmuscle.model import MechModel, Muscle, Particle

    mech = MechModel("pull")
    anchor = mech.add_particle(Particle("anchor", 1.0, 0, 0, 0))
    anchor.set_dynamic(False)
    mass = mech.add_particle(Particle("mass", 1.0, 0.1, 0, 0))
    muscle = Muscle("m")
    muscle.set_material(SimpleAxialMuscle(1.0, 0.0, 1.0))
    mech.attach_axial_spring(anchor, mass, muscle)
    problem = ocp.OptimalControlProblem(mech, 1.0, 5)
    problem.set_bounds("m.excitation", -1.0, 2.0)
    assert problem.bounds["m.excitation"] == (0.0, 1.0)
    nlp = problem.build()
    kinds = [kind for kind, _, _ in nlp["blocks"]]
    lower = np.split(nlp["lbw"], np.cumsum([b.numel() for _, b, _ in nlp["blocks"]])[:-1])
    assert all(low.min() == 0.0 for kind, low in zip(kinds, lower) if kind == "u")


def test_free_time_from_zero_means_a_positive_duration():
    problem = rest_to_rest(ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0, 5.0),
                                                     20))
    problem.set_bounds("f", -1, 1)
    problem.minimize_final_time()
    lower, upper = problem.t_final.bounds(0.0)
    assert 0 < lower <= 1e-5 and upper == 5.0
    assert problem.solve(quiet=True).t_final == pytest.approx(2.0, rel=2e-3)
    with pytest.raises(ValueError, match="before t_initial"):
        ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0, 5.0), 20, t_initial=1.0)


@pytest.mark.parametrize("spelling, expected", [
    ("hermite-simpson", ocp.HermiteSimpson), ("Hermite-Simpson", ocp.HermiteSimpson),
    ("trapezoidal", ocp.Trapezoidal), ("legendre-gauss-radau-3", ocp.Radau),
])
def test_moco_spellings_are_aliases(spelling, expected):
    problem = ocp.OptimalControlProblem(double_integrator(), 1.0, 4, spelling)
    assert type(problem.transcription) is expected


def test_moco_radau_degree_and_unknown_spellings():
    assert ocp.OptimalControlProblem(double_integrator(), 1.0, 4,
                                     "legendre-gauss-radau-2").transcription.degree == 2
    with pytest.raises(ValueError, match="unknown transcription 'legendre-gauss-3'.*"
                                         "legendre-gauss-radau-N"):
        ocp.OptimalControlProblem(double_integrator(), 1.0, 4, "legendre-gauss-3")


@pytest.mark.parametrize("value", ["quality-function", "Probing", None, 1, ["probing"]])
def test_bad_barrier_updates_are_refused(value):
    with pytest.raises(ValueError, match=r"barrier_update must be one of \('adaptive', "
                                         r"'probing', 'monotone', 'predictor-corrector'\)"):
        SolverSettings(barrier_update=value)
    with pytest.raises(ValueError, match="barrier_update must be one of"):
        effort_problem().solve(quiet=True, barrier_update=value)


def test_barrier_updates_are_ipopts_options():
    options = {name: SolverSettings(barrier_update=name).nlpsol_options()["ipopt"]
               for name in ("adaptive", "probing", "monotone", "predictor-corrector")}
    assert options["adaptive"]["mu_strategy"] == "adaptive"
    assert "mu_oracle" not in options["adaptive"]              # Ipopt's quality function
    assert (options["probing"]["mu_strategy"], options["probing"]["mu_oracle"]) == \
        ("adaptive", "probing")
    assert options["monotone"]["mu_strategy"] == "monotone"
    corrected = options["predictor-corrector"]
    assert (corrected["mu_strategy"], corrected["mu_oracle"], corrected["corrector_type"]) == \
        ("adaptive", "probing", "affine")
    assert "corrector_type" not in options["probing"]
    explicit = SolverSettings(barrier_update="probing",
                              options={"ipopt": {"mu_oracle": "loqo"}}).nlpsol_options()
    assert explicit["ipopt"]["mu_oracle"] == "loqo"            # options still win


@pytest.mark.parametrize("barrier_update", ["probing", "monotone", "predictor-corrector"])
def test_every_barrier_update_reaches_the_hanging_muscle_optimum(barrier_update):
    """Moco's hanging muscle (0.06619170 s at tolerance 1e-8, README) from
    each barrier strategy; the solver is rebuilt for the new options."""
    problem = hanging_muscle_problem()
    default = problem.solve(quiet=True, tolerance=1e-8)
    other = problem.solve(quiet=True, tolerance=1e-8, barrier_update=barrier_update)
    assert default.success and other.success
    assert other.stats["build_time"] > 0
    assert other.t_final == pytest.approx(0.06619170, rel=2e-7)
    assert other.objective == pytest.approx(default.objective, rel=1e-7)
    assert np.max(np.abs(other["muscle.excitation"] - default["muscle.excitation"])) < 1e-4
