"""The simulator: integrators against analytic solutions, energy, errors, results."""

import numpy as np
import pytest

from symmuscle.demos import build_rigid_body_spring, build_simple_muscle
from symmuscle.materials import LinearAxialMaterial
from symmuscle.model import AxialSpring, Controller, MechModel, Particle, RigidBody
from symmuscle.simulation import (OutputProbe, SimulationError, Simulator, radau_iia_tableau,
                                  read_csv, simulate)


@pytest.mark.parametrize("stages", [1, 2, 3, 4])
def test_radau_tableau_order_conditions(stages):
    c, A = radau_iia_tableau(stages)
    assert c[-1] == pytest.approx(1.0)
    for k in range(1, stages + 1):  # stage order s: A c^(k-1) = c^k / k
        np.testing.assert_allclose(A @ c ** (k - 1), c ** k / k, atol=1e-13)
    # B(2s-1): the last row (weights) integrates polynomials up to degree 2s - 2
    for k in range(1, 2 * stages):
        assert A[-1] @ c ** (k - 1) == pytest.approx(1 / k, abs=1e-13)


def _oscillator(k=4.0, m=1.0, l0=1.0, x0=1.5):
    mech = MechModel()
    mech.set_gravity(0, 0, 0)
    anchor = mech.add_particle(Particle("anchor", 1.0, 0, 0, 0))
    anchor.set_dynamic(False)
    mass = mech.add_particle(Particle("mass", m, x0, 0, 0))
    spring = AxialSpring("s", l0)
    spring.set_material(LinearAxialMaterial(k, 0))
    mech.attach_axial_spring(anchor, mass, spring)
    return mech


def _oscillator_error(h, integrator):
    r = simulate(_oscillator(), 2.0, h, integrator)
    exact = 1 + 0.5 * np.cos(2 * r.t)  # omega = sqrt(k/m) = 2
    return np.max(np.abs(r["mass.position"][:, 0] - exact))


def test_spring_oscillator_matches_the_analytic_solution():
    assert _oscillator_error(0.01, "radau_iia") < 1e-9
    be_coarse, be_fine = _oscillator_error(0.002, "backward_euler"), \
        _oscillator_error(0.001, "backward_euler")
    assert be_fine < 5e-3
    assert be_coarse / be_fine == pytest.approx(2.0, rel=0.05)  # first order


def test_radau_iia_convergence_order():
    errors = [_oscillator_error(h, "radau_iia") for h in (0.2, 0.1)]
    assert errors[0] / errors[1] > 2 ** 4.5  # order 5


def test_constant_acceleration_fall_of_a_rigid_body():
    mech = MechModel()
    body = mech.add_rigid_body(RigidBody.create_box("box", 1, 2, 3, 10))
    body.set_velocity((1, 0, 0), (0, 0, 0))
    r = simulate(mech, 1.0, 0.1, "radau_iia")
    np.testing.assert_allclose(r["box.position"][:, 2], -4.9 * r.t ** 2, atol=1e-12)
    np.testing.assert_allclose(r["box.position"][:, 0], r.t, atol=1e-12)
    # backward Euler: v_n = -g t_n exactly, z_n = -g h^2 n (n + 1) / 2
    body.set_pose((0, 0, 0))
    body.set_velocity((0, 0, 0))
    r = simulate(mech, 1.0, 0.1, "backward_euler")
    n = np.arange(len(r.t))
    np.testing.assert_allclose(r["box.position"][:, 2], -9.8 * 0.01 * n * (n + 1) / 2,
                               atol=1e-12)


def test_torque_free_symmetric_top():
    I1, I3, w0, w3 = 1.0, 2.0, 0.3, 5.0
    mech = MechModel()
    mech.set_gravity(0, 0, 0)
    top = mech.add_rigid_body(RigidBody("top", 1.0, (I1, I1, I3)))
    top.set_velocity((0, 0, 0), (w0, 0, w3))
    r = simulate(mech, 2.0, 0.01, "radau_iia")
    omega = r.states[:, [r.state_names.index(f"top.angular_velocity.{a}") for a in "xyz"]]
    rate = (I3 - I1) / I1 * w3  # body-frame precession of omega
    np.testing.assert_allclose(omega[:, 0], w0 * np.cos(rate * r.t), atol=1e-8)
    np.testing.assert_allclose(omega[:, 1], w0 * np.sin(rate * r.t), atol=1e-8)
    np.testing.assert_allclose(omega[:, 2], w3, atol=1e-12)
    # world angular momentum L = R J omega is constant, the quaternion stays unit
    L = [rotation @ (np.diag([I1, I1, I3]) @ w) for rotation, w in
         zip((_rotation(q) for q in r["top.orientation"]), omega)]
    np.testing.assert_allclose(L, np.tile(L[0], (len(L), 1)), atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(r["top.orientation"], axis=1), 1, atol=1e-14)


def _rotation(q):
    from symmuscle.model import rotation_matrix

    return rotation_matrix(q)


def _energy_drift(integrator):
    r = simulate(build_rigid_body_spring(damping=0.0), 2.0, 0.001, integrator)
    energy = r["mech.energy"]
    return np.max(np.abs(energy - energy[0])) / abs(energy[0])


def test_energy_drift_of_the_undamped_rigid_body_spring():
    assert _energy_drift("radau_iia") <= 1e-10   # README: 1.2e-12
    assert _energy_drift("backward_euler") > 1e-2  # backward Euler dissipates


def test_the_box_falls_and_sways():
    r = simulate(build_rigid_body_spring(), 5.0, 0.01)
    z, x = r["box.position"][:, 2], r["box.position"][:, 0]
    assert r["spr.force"][0] == pytest.approx(10.0)
    assert z.min() < -0.5 and x.min() < 0 < x.max()
    np.testing.assert_allclose(r["box.position"][:, 1], 0, atol=1e-12)  # stays in x-z


def test_excitation_changes_the_motion():
    passive = simulate(build_simple_muscle(0.0), 3.0, 0.01)
    ramp = simulate(build_simple_muscle(lambda t: min(t, 0.5)), 3.0, 0.01)
    np.testing.assert_allclose(ramp["mus.excitation"][[0, 30, 100, -1]], [0, 0.3, 0.5, 0.5])
    assert ramp["mus.force"][0] == pytest.approx(10.0)
    # the muscle lifts the box: it hangs higher on average
    assert ramp["box.position"][100:, 2].mean() > passive["box.position"][100:, 2].mean() + 0.1


def test_a_failed_step_raises_with_time_and_state():
    # a constant 10 N pull (a = 1) outweighs the box: the marker is drawn into the
    # fixed point, where the force direction is undefined and no step solves
    with pytest.raises(SimulationError) as failure:
        simulate(build_simple_muscle(1.0), 5.0, 0.01)
    error = failure.value
    assert 0 < error.time < 5
    assert "box.position.x" in error.state and f"t = {error.time:.6g}" in str(error)
    assert error.residual_norm > 1e-10


def test_invalid_arguments():
    model = _oscillator()
    for kwargs, match in (({"t_final": 0}, "t_final"), ({"t_final": 1, "h": -1}, "h"),
                          ({"t_final": 1, "integrator": "rk4"}, "integrator"),
                          ({"t_final": 1, "integrator": "radau_iia", "stages": 0}, "stages"),
                          ({"t_final": 1, "integrator": "backward_euler", "stages": 2},
                           "stages"),
                          ({"t_final": 1, "tol": 0}, "tol")):
        with pytest.raises(ValueError, match=match):
            simulate(model, **kwargs)


class _Recorder(Controller):
    def __init__(self, particle):
        self.particle, self.calls = particle, []

    def apply(self, t0, t1):
        self.calls.append((t0, t1, self.particle.get_position()[0]))


def test_controllers_run_before_each_step_and_see_the_state():
    model = _oscillator()
    recorder = model.add_controller(_Recorder(model.particle("mass")))
    r = simulate(model, 0.05, 0.01)
    assert [(round(a, 12), round(b, 12)) for a, b, _ in recorder.calls] == \
        [(0.0, 0.01), (0.01, 0.02), (0.02, 0.03), (0.03, 0.04), (0.04, 0.05)]
    np.testing.assert_allclose([x for _, _, x in recorder.calls],
                               r["mass.position"][:-1, 0], rtol=1e-15)


def test_last_step_ends_at_t_final_and_state_is_written_back():
    model = _oscillator()
    r = simulate(model, 0.105, 0.01)
    assert len(r.t) == 12 and r.t[-1] == 0.105
    np.testing.assert_allclose(model.particle("mass").get_position(), r["mass.position"][-1])


def test_simulator_reruns_from_its_initial_state():
    simulator = Simulator(_oscillator(), 0.01, "radau_iia")
    first, second = simulator.run(0.5), simulator.run(0.5)
    np.testing.assert_array_equal(first.states, second.states)
    assert first.stats["build_time"] > 0 and first.stats["n_steps"] == 50


def test_probes_csv_and_plot(tmp_path):
    model = _oscillator()
    probe = model.add_output_probe(OutputProbe("force", ["s.force", "mass.position"], 0, 0.5))
    r = simulate(model, 1.0, 0.01)
    assert len(probe.t) == 51 and probe.values["s.force"].shape == (51,)
    np.testing.assert_array_equal(probe.values["s.force"], r["s.force"][:51])
    table = read_csv(r.to_csv(tmp_path / "all.csv"))
    np.testing.assert_array_equal(table["mass.position.x"], r["mass.position"][:, 0])
    np.testing.assert_array_equal(table["t"], r.t)
    probe_table = read_csv(probe.to_csv(tmp_path / "probe.csv"))
    assert list(probe_table) == ["t", "s.force", "mass.position.x", "mass.position.y",
                                 "mass.position.z"]
    png = tmp_path / "plot.png"
    r.plot(png, [["s.force"], ["mass.position"]])
    probe.plot(tmp_path / "probe.png")
    assert png.stat().st_size > 1000 and (tmp_path / "probe.png").exists()
    with pytest.raises(KeyError):
        r["nothing"]
