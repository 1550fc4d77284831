"""Tabulated functions of time and the ExternalForce component (model DAE rows)."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from symmuscle.model import ExternalForce, HingeJoint, MechModel, RigidBody
from symmuscle.model.tabulated import TabulatedFunction


def _table(seed, rows, columns=3):
    rng = np.random.default_rng(seed)
    time = np.cumsum(rng.uniform(0.01, 0.2, rows))
    return time, rng.normal(size=(rows, columns))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 40))
def test_natural_cubic_matches_scipys_natural_spline(seed, rows):
    time, values = _table(seed, rows)
    table = TabulatedFunction(time, values)
    reference = CubicSpline(time, values, bc_type="natural")
    query = np.linspace(time[0], time[-1], 97)
    scale = 1 + np.max(np.abs(values))
    for k in range(3):
        h = np.min(np.diff(time))
        assert np.max(np.abs(table.evaluate(query, k) - reference(query, k))) < \
            1e-9 * scale / h ** k
    assert table.kind == "natural cubic"


@pytest.mark.parametrize("rows, kind", [(1, "constant"), (2, "linear"), (3, "linear")])
def test_short_tables_are_constant_or_piecewise_linear(rows, kind):
    time, values = _table(3, rows)
    table = TabulatedFunction(time, values)
    assert table.kind == kind
    np.testing.assert_allclose(table.evaluate(time), values, rtol=0, atol=1e-14)
    if rows > 1:
        middle = (time[0] + time[1]) / 2
        np.testing.assert_allclose(table.evaluate([middle])[0], (values[0] + values[1]) / 2,
                                   atol=1e-14)


def test_symbolic_values_and_derivatives_match_the_numeric_ones():
    time, values = _table(7, 30)
    table = TabulatedFunction(time, values)
    t = ca.SX.sym("t")
    expression = table.symbolic(t)
    function = ca.Function("f", [t], [expression, ca.jacobian(expression, t),
                                      ca.jacobian(ca.jacobian(expression, t), t)])
    for when in np.linspace(time[0], time[-1], 23):
        value, first, second = (np.asarray(v).ravel() for v in function(when))
        np.testing.assert_allclose(value, table.evaluate([when])[0], atol=1e-12)
        np.testing.assert_allclose(first, table.evaluate([when], 1)[0], atol=1e-9)
        np.testing.assert_allclose(second, table.evaluate([when], 2)[0], atol=1e-7)
        # the derivative against central differences of the values
        step = 1e-6
        difference = (np.asarray(function(when + step)[0]).ravel()
                      - np.asarray(function(when - step)[0]).ravel()) / (2 * step)
        np.testing.assert_allclose(first, difference, atol=1e-5 * (1 + np.abs(first).max()))


def test_beyond_the_table_the_symbolic_function_continues_straight():
    time, values = _table(11, 8)
    table = TabulatedFunction(time, values)
    ends = [(time[0], -0.7), (time[-1], 0.9)]
    for end, offset in ends:
        expected = table.evaluate([end])[0] + offset * table.evaluate([end], 1)[0]
        np.testing.assert_allclose(np.asarray(table.symbolic(end + offset)).ravel(), expected,
                                   atol=1e-12)


def test_times_outside_the_table_are_refused_numerically():
    time, values = _table(1, 6)
    table = TabulatedFunction(time, values, name="grf")
    with pytest.raises(ValueError, match=r"grf: times must lie within the table's time range"):
        table.evaluate([time[-1] + 0.01])
    with pytest.raises(ValueError, match="strictly increasing"):
        TabulatedFunction(time[::-1], values)
    with pytest.raises(ValueError, match="finite"):
        TabulatedFunction(time, np.where(values > 1, np.nan, values))


def _pendulum(load_arguments, gravity=(0, 0, 0)):
    """A rod on a hinge at 0.5 m from its mass centre; ``load_arguments(body)``
    gives the ExternalForce's arguments."""
    model = MechModel("pendulum")
    model.set_gravity(gravity)
    body = model.add_rigid_body(RigidBody("rod", 2.0, np.diag([0.1, 0.2, 0.3])))
    model.add_joint(HingeJoint("hinge", None, body, coordinates=["angle"],
                               location_in_child=[-0.5, 0, 0]))
    load = model.add_external_force(ExternalForce(body, name="push",
                                                            **load_arguments(body)))
    return model, body, load


def test_a_load_enters_the_residual_as_its_moment_about_the_hinge():
    time = np.linspace(0, 1, 6)
    force = np.column_stack([0 * time, 1 + time ** 2, 0 * time])
    torque = np.column_stack([0 * time, 0 * time, 0.3 * time])
    point = np.tile([1.0, 0.0, 0.0], (6, 1))
    model, body, load = _pendulum(lambda body: dict(time=time, force=force, point=point,
                                                          torque=torque))
    dae = model.dae()
    for when in (0.0, 0.37, 1.0):
        row = dae.residual_function()(np.zeros(2), np.zeros(2), [], [], dae.p0, when)
        f, tau = load.table.evaluate([when])[0][[1, 8]]
        # the body's speed row is minus the generalized force of the load: -(1 m x f_y + tau_z)
        assert float(row[1]) == pytest.approx(-(f + tau), rel=1e-12)


def test_force_and_point_in_a_rotating_body_frame():
    """Force in the body's axes at a point of the body: its moment about the
    hinge does not change with the angle."""
    time = np.linspace(0, 1, 5)
    model, body, _ = _pendulum(lambda body: dict(time=time, force=[0, 3.0, 0],
                                                   point=[0.25, 0, 0], force_frame=body,
                                                   point_frame=body))
    dae = model.dae()
    for angle in (0.0, 0.8, 2.5):
        row = dae.residual_function()(np.zeros(2), [angle, 0], [], [], dae.p0, 0.5)
        assert float(row[1]) == pytest.approx(-3.0 * 0.75, rel=1e-12)


def test_bad_loads_are_refused_with_their_parameter():
    time = np.linspace(0, 1, 5)
    body = RigidBody("b", 1.0, np.eye(3))
    with pytest.raises(ValueError, match="give a force, a torque or both"):
        ExternalForce(body, time)
    with pytest.raises(ValueError, match="a point of application needs a force"):
        ExternalForce(body, time, point=[0, 0, 0], torque=[0, 0, 1])
    with pytest.raises(ValueError, match=r"force must be \(times, 3\) = \(5, 3\)"):
        ExternalForce(body, time, force=np.zeros((4, 3)))
    with pytest.raises(ValueError, match="body must be a rigid body"):
        ExternalForce(None, time, force=[1, 0, 0])
    with pytest.raises(ValueError, match="force_frame must be None"):
        ExternalForce(body, time, force=[1, 0, 0], force_frame="calcn_r")
    model = MechModel("m")
    model.add_rigid_body(RigidBody("other", 1.0, np.eye(3)))
    model.add_external_force(ExternalForce(body, time, force=[1, 0, 0], name="lost"))
    with pytest.raises(ValueError, match="'lost': body 'b' is not a rigid body of model 'm'"):
        model.dae()
    load = ExternalForce(RigidBody("c", 1.0, np.eye(3)), time, force=[1, 0, 0], name="late")
    with pytest.raises(ValueError, match=r"'late': times must lie within .*\[0.0, 1.0\]"):
        load.check_times([0.5, 1.5])


def test_simulation_follows_a_tabulated_torque():
    """A torque 0.4 t about the hinge axis on a rod of inertia 0.3 + 2 x 0.5^2
    about it: angle t^3 / 12 (no gravity)."""
    import symmuscle as sm

    time = np.linspace(0, 1, 11)
    torque = np.column_stack([0 * time, 0 * time, 0.4 * time])
    model, _, _ = _pendulum(lambda body: dict(time=time, torque=torque))
    result = sm.simulate(model, 1.0, h=0.01, integrator="radau_iia")
    angle = result.states[:, result.state_names.index("angle.value")]
    np.testing.assert_allclose(angle, result.t ** 3 / 12, atol=1e-9)
    np.testing.assert_allclose(result.outputs["push.torque"][:, 2], 0.4 * result.t, atol=1e-12)


def test_the_residual_with_a_load_compiles_to_c(tmp_path):
    """The load's never-inlined table function is generated with the residual."""
    import shutil

    from symmuscle import codegen

    if shutil.which("make") is None or shutil.which("gcc") is None:
        pytest.skip("needs make and gcc")
    time, values = _table(5, 25, 9)
    model, _, _ = _pendulum(lambda body: dict(time=time, force=values[:, :3],
                                              point=values[:, 3:6], torque=values[:, 6:]))
    dae = model.dae()
    residual = dae.residual_function()
    code = codegen.generate(residual, tmp_path / "c", "loads").build()
    compiled = code.load()[residual.name()]
    for when in (time[0], 0.5 * (time[3] + time[4]), time[-1]):
        inputs = [np.array([0.1, -0.2]), np.array([0.7, 0.3]), np.zeros(0), np.zeros(0),
                  dae.p0, when]
        np.testing.assert_allclose(np.asarray(compiled(*inputs)).ravel(),
                                   np.asarray(residual(*inputs)).ravel(), rtol=1e-13,
                                   atol=1e-12)
