"""The simulator's options for heavy models: simplified Newton (the residual's
Jacobian kept over iterations and steps) and compiled C step functions give
the default's trajectory, within the tolerance's reach; bad values are refused."""

import math
import shutil

import casadi as ca
import numpy as np
import pytest

from symmuscle.compiled import compiled_functions, split_source
from symmuscle.materials import SimpleAxialMuscle
from symmuscle.model import HingeJoint, MechModel, MultiPointMuscle, PathPoint, RigidBody
from symmuscle.model.wrapping import RigidCylinder
from symmuscle.simulation import SimulationError, Simulator, simulate

needs_compiler = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")

ORIGIN, INSERTION = np.array([0.4, 0.2]), np.array([0.05, -0.8])   # the latter from the pin


def wrapped_hinge(drum_at=0.3):
    """A rod on a hinge pulled up by a muscle over a ground cylinder at x =
    ``drum_at``, which the path wraps over at the start and leaves as the rod
    rises (at 0.35 its straight line first crosses the cylinder's axis, where
    the path changes sides)."""
    model = MechModel("wrapped_hinge")
    model.set_gravity(0, -9.81, 0)
    rod = model.add_rigid_body(RigidBody("rod", 2.0, (0.1, 0.01, 0.2)))
    model.add_joint(HingeJoint("pin", None, rod, location_in_child=(0, 0.5, 0)))
    drum = RigidCylinder("drum", 0.08, 1.0, translation=(drum_at, 0.0, 0.0))
    muscle = MultiPointMuscle("mus", material=SimpleAxialMuscle(0.0, 0.0, 100.0), points=[
        PathPoint(None, (*ORIGIN, 0.0)), PathPoint(rod, (0.05, -0.3, 0))], wraps=[drum])
    model.add_axial_spring(muscle)
    muscle.set_excitation(0.2)
    return model


def straight_length(theta):
    c, s = math.cos(theta), math.sin(theta)
    end = np.array([c * INSERTION[0] - s * INSERTION[1], s * INSERTION[0] + c * INSERTION[1]])
    return float(np.linalg.norm(end - ORIGIN))


@pytest.fixture(scope="module")
def exact():
    return simulate(wrapped_hinge(), 1.0, 0.01, "radau_iia")


def test_the_path_wraps_and_unwraps(exact):
    extra = exact["mus.length"] - np.array([straight_length(q) for q in
                                            exact["pin_theta.value"]])
    assert extra[0] > 1e-3 and extra[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.ptp(exact["pin_theta.value"]) > 1.0


def test_simplified_newton_follows_the_default_trajectory(exact):
    result = simulate(wrapped_hinge(), 1.0, 0.01, "radau_iia", newton="simplified")
    np.testing.assert_allclose(result.states, exact.states, rtol=0, atol=1e-10)
    stats = result.stats
    assert stats["newton"] == "simplified"
    # the Jacobian is kept over steps: far fewer Jacobians than steps
    assert 1 <= stats["jacobians"] < stats["n_steps"] / 5
    assert stats["iterations"] >= stats["n_steps"]


@pytest.mark.parametrize("integrator", ["backward_euler", "radau_iia"])
def test_exact_newton_steps_through_a_wrap_changing_sides(integrator):
    """Where the path changes sides of the cylinder its moment arm jumps (a
    kink of the residual): exact Newton cycles there, and the step is solved
    again by the simplified Newton, to the same trajectory."""
    exact = simulate(wrapped_hinge(0.35), 1.0, 0.01, integrator)
    arm = np.asarray(exact["mus.moment_arm.pin_theta"])
    assert np.abs(np.diff(arm)).max() > 0.1            # the kink: a jump of 0.14 m
    assert exact.stats["rescued_steps"] >= 1
    simplified = simulate(wrapped_hinge(0.35), 1.0, 0.01, integrator, newton="simplified")
    np.testing.assert_allclose(exact.states, simplified.states, rtol=0, atol=1e-10)


def test_simplified_newton_with_backward_euler_and_a_last_shorter_step():
    reference = simulate(wrapped_hinge(), 0.305, 0.01)
    result = simulate(wrapped_hinge(), 0.305, 0.01, newton="simplified")
    assert result.t[-1] == pytest.approx(0.305)
    np.testing.assert_allclose(result.states, reference.states, rtol=0, atol=1e-10)


@needs_compiler
def test_compiled_simplified_newton_follows_the_default_and_is_cached(exact, tmp_path):
    first = Simulator(wrapped_hinge(), 0.01, "radau_iia", newton="simplified", compiled=True,
                      cache_dir=str(tmp_path))
    result = first.run(1.0)
    np.testing.assert_allclose(result.states, exact.states, rtol=0, atol=1e-10)
    libraries = sorted(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    again = Simulator(wrapped_hinge(), 0.01, "radau_iia", newton="simplified", compiled=True,
                      cache_dir=str(tmp_path)).run(1.0)
    np.testing.assert_array_equal(again.states, result.states)
    assert libraries[0].stat().st_mtime_ns == stamp           # loaded, not rebuilt
    # a rerun of the same simulator starts afresh (the kept Jacobian is forgotten)
    np.testing.assert_array_equal(first.run(1.0).states, result.states)


def test_a_step_short_of_iterations_fails_with_the_results_so_far():
    with pytest.raises(SimulationError, match=r"Newton did not converge .* after at most 1 "
                                              r"iterations") as failure:
        simulate(wrapped_hinge(), 0.1, 0.01, "radau_iia", newton="simplified", max_iter=1)
    assert failure.value.time == 0.0 and failure.value.residual_norm > 1e-10
    assert len(failure.value.result.t) == 1


@pytest.mark.parametrize("options, message", [
    (dict(newton="quasi"), r"newton must be one of \['exact', 'simplified'\], got 'quasi'"),
    (dict(newton=None), r"newton must be one of"),
    (dict(compiled="yes"), r"compiled must be True or False, got 'yes'"),
    (dict(compiled=1), r"compiled must be True or False"),
    (dict(compiled=True), r"compiled=True needs newton='simplified'"),
    (dict(newton="simplified", cache_dir=3), r"cache_dir must be a directory path or None"),
])
def test_bad_options_are_refused_naming_the_parameter(options, message):
    model = wrapped_hinge()
    with pytest.raises(ValueError, match=message):
        simulate(model, 0.1, 0.01, **options)


def _calling_function():
    """An SX function with a call node (a never-inlined inner function)."""
    y = ca.SX.sym("y", 2)
    inner = ca.Function("inner", [y], [ca.sin(y[0]) * y[1], y[0] ** 3],
                        {"never_inline": True})
    x = ca.SX.sym("x", 3)
    a, b = inner(ca.vertcat(x[0] * x[1], x[2]))
    return ca.Function("outer", [x], [ca.vertcat(a + b * x[0], ca.exp(a) - x[2])])


def test_split_source_keeps_calls_in_parts_that_pass_on_the_work_arrays():
    generator = ca.CodeGenerator("outer.c")
    generator.add(_calling_function())
    main, parts = split_source(generator.dump(), "lib")
    text = "".join(parts)
    assert "casadi_real a0" not in main
    assert "(arg, res, iw, w, a)) { free(a); return 1; }" in main
    assert "casadi_f1(" in text and "int casadi_f1(" in text    # the call and its declaration


@needs_compiler
def test_compiled_functions_with_call_nodes_agree_and_come_from_the_cache(tmp_path):
    function = _calling_function()
    points = [[np.array([0.3, -1.2, 0.7])]]
    built = []

    def build():
        built.append(True)
        return [function]

    compiled, = compiled_functions(["outer"], build, function.serialize(), cache_dir=str(tmp_path),
                                   prefix="calls", check_points=points)
    again, = compiled_functions(["outer"], build, function.serialize(), cache_dir=str(tmp_path),
                                prefix="calls")
    assert built == [True]
    for x in (points[0][0], np.array([-0.4, 2.0, 0.1])):
        np.testing.assert_allclose(np.asarray(compiled(x)), np.asarray(function(x)),
                                   rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(np.asarray(again(x)), np.asarray(compiled(x)))
