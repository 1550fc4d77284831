"""A built problem solves again with new numbers without rebuilding; batches
of solves on executors (a process pool, Dask) give the serial results, and a
failed solve stays in its slot."""

import pickle

import casadi as ca
import numpy as np
import pytest

import ocp
from symmuscle.dae import ImplicitDAE


def double_integrator():
    x, xdot, u = ca.SX.sym("x", 2), ca.SX.sym("xdot", 2), ca.SX.sym("u")
    k = ca.SX.sym("stiffness")
    return ImplicitDAE(x=x, xdot=xdot, u=u, p=k,
                       residual=ca.vertcat(xdot[0] - x[1], xdot[1] + k * x[0] - u),
                       state_names=["q", "v"], input_names=["f"],
                       parameter_names=["stiffness"], p0=[0.0])


TIMES = np.linspace(0, 1, 21)


def tracking_problem(amplitude=1.0, stiffness=0.0, intervals=10):
    """Track q = amplitude sin(pi t) with a small effort term (a module-level
    recipe: what a batch sends to its workers)."""
    problem = ocp.OptimalControlProblem(double_integrator(), 1.0, intervals)
    problem.set_parameter("stiffness", stiffness)
    problem.track("q", TIMES, amplitude * np.sin(np.pi * TIMES), weight=100.0)
    problem.minimize_effort(weight=1e-4)
    problem.set_initial("q", 0.0).set_initial("v", amplitude * np.pi)
    return problem


def retarget(problem, amplitude=1.0, stiffness=0.0, intervals=None):
    """Numbers only: reference, parameter, initial state."""
    problem.set_reference("q", amplitude * np.sin(np.pi * TIMES))
    problem.set_parameter("stiffness", stiffness)
    problem.set_initial("v", amplitude * np.pi)


def test_a_new_reference_parameter_and_initial_state_reuse_the_solver():
    problem = tracking_problem()
    first = problem.solve(quiet=True, tolerance=1e-10)
    assert first.stats["build_time"] > 0
    nlp = problem.build()["nlp"]
    retarget(problem, amplitude=2.0, stiffness=3.0)
    again = problem.solve(quiet=True, tolerance=1e-10)
    assert problem.build()["nlp"] is nlp               # nothing was rebuilt
    assert again.stats["build_time"] < 0.2 * first.stats["build_time"]
    fresh = tracking_problem(amplitude=2.0, stiffness=3.0).solve(quiet=True, tolerance=1e-10)
    assert again.objective == pytest.approx(fresh.objective, rel=1e-9)
    assert again["q"] == pytest.approx(fresh["q"], abs=1e-9)
    assert again["q"] == pytest.approx(2 * first["q"], abs=1e-3)   # really retargeted


def test_bounds_and_final_time_bounds_are_numbers_too():
    problem = ocp.OptimalControlProblem(double_integrator(), ocp.FreeTime(0.5, 5.0), 20)
    problem.set_initial("q", 0).set_initial("v", 0).set_final("q", 1).set_final("v", 0)
    problem.set_bounds("f", -1, 1)
    problem.minimize_final_time()
    assert problem.solve(quiet=True).t_final == pytest.approx(2.0, rel=2e-3)
    nlp = problem.build()["nlp"]
    problem.set_bounds("f", -4, 4)                      # bang-bang: t_f = 2 / sqrt(4)
    assert problem.solve(quiet=True).t_final == pytest.approx(1.0, rel=2e-3)
    problem.set_final("q", 4.0)                         # t_f = 2 sqrt(4 / 4)
    assert problem.solve(quiet=True).t_final == pytest.approx(2.0, rel=2e-3)
    assert problem.build()["nlp"] is nlp


def test_structural_changes_rebuild():
    problem = tracking_problem()
    problem.solve(quiet=True)
    nlp = problem.build()["nlp"]
    problem.set_reference("q", np.zeros(5), times=np.linspace(0, 1, 5))   # other sample times
    assert problem.build()["nlp"] is not nlp
    nlp = problem.build()["nlp"]
    problem.add_path_constraint(lambda v: v["v"], -10, 10)
    assert problem.build()["nlp"] is not nlp
    with pytest.raises(ValueError, match="0 tracking goals of 'v'"):
        problem.set_reference("v", np.zeros(21))


def test_a_detached_solution_pickles_and_reads_like_the_original():
    solution = tracking_problem().solve(quiet=True)
    copy = pickle.loads(pickle.dumps(solution))
    assert copy.problem is None
    assert copy["q"] == pytest.approx(solution["q"])
    assert list(copy.time_of("f")) == list(solution.time_of("f"))
    assert copy.goals == solution.goals and copy.success


ARGUMENTS = [{"amplitude": a, "stiffness": k} for a in (0.5, 1.0, 2.0) for k in (0.0, 4.0)]


def failing_recipe(amplitude=1.0, stiffness=0.0):
    if stiffness > 0 and amplitude > 1:
        raise ValueError("a recipe that fails for one slot")
    return tracking_problem(amplitude, stiffness)


def kept_problem():
    return tracking_problem()


def check_batch(results, expected):
    assert [r.index for r in results] == list(range(len(expected)))
    for result, reference in zip(results, expected):
        assert result.success, result.error
        assert result.solution.objective == reference.objective
        assert np.array_equal(result.solution["f"], reference["f"])


@pytest.fixture(scope="module")
def serial():
    return [tracking_problem(**item).solve(quiet=True) for item in ARGUMENTS]


def test_process_pool_gives_the_serial_results(serial):
    check_batch(ocp.solve_many(tracking_problem, ARGUMENTS, max_workers=2), serial)


def test_kept_problems_give_the_serial_results(serial):
    check_batch(ocp.solve_many(kept_problem, ARGUMENTS, update=retarget, max_workers=2), serial)
    check_batch(ocp.solve_many(kept_problem, ARGUMENTS, executor="serial", update=retarget),
                serial)


def test_a_failed_solve_stays_in_its_slot(serial):
    results = ocp.solve_many(failing_recipe, ARGUMENTS, executor="serial")
    failed = [r.index for r in results if not r.success]
    assert failed == [5]
    assert results[5].error == "ValueError: a recipe that fails for one slot"
    assert "failing_recipe" in results[5].details
    check_batch([r for r in results if r.success], serial[:5])
    # an unsolvable slot: the iterate is handed back with the status
    results = ocp.solve_many(tracking_problem, [{"amplitude": 1.0}],
                             executor="serial", solve_options={"max_iterations": 0})
    assert results[0].error.startswith("SolveError") and "Maximum_Iterations" in results[0].error
    assert results[0].solution is not None and not results[0].success


def test_bad_executor_is_refused():
    with pytest.raises(ValueError, match="executor must be"):
        ocp.solve_many(tracking_problem, ARGUMENTS, executor=42)


def test_dask_local_cluster_gives_the_serial_results(serial):
    distributed = pytest.importorskip("distributed")
    import sys

    import cloudpickle

    # Dask's worker processes cannot import this test module: send the recipes by value
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        check_batch(ocp.solve_many(tracking_problem, ARGUMENTS, executor=client), serial)
        check_batch(ocp.solve_many(kept_problem, ARGUMENTS, executor=client, update=retarget),
                    serial)
