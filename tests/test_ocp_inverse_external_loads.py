"""ocp.inverse with external loads: the required generalized forces include
them (on the project's arm, tests/data/osim/arm.osim)."""

import numpy as np
import pytest

from ocp.inverse import MuscleRedundancyProblem, reserve_name
from symmuscle.model import ExternalForce, FrameMarker
from symmuscle.opensim_io import write_storage

from test_ocp_inverse import arm_model, motion_table

HAND = np.array([0.02, -0.25, 0.03])        # in the forearm's OpenSim frame


def _hand_load(model, time):
    """A force on the hand (point fixed in the forearm), in ground."""
    forearm = model.opensim.frames.resolve("/bodyset/forearm")
    force = np.column_stack([20 * np.sin(3 * time), -30 + 10 * time, 5 * np.cos(2 * time)])
    return ExternalForce(forearm, time, force=force, point=np.tile(HAND, (time.size, 1)),
                         point_frame=forearm, name="hand_load")


def _problem(model, path, **options):
    return MuscleRedundancyProblem(model, path, reserves=1.0, mesh_interval=0.05,
                                   tolerance=1e-6, **options)


def test_required_forces_include_the_load_as_its_virtual_work(tmp_path):
    """With the load the required generalized forces change by minus the
    load's generalized forces ``F . dp/dq`` (p the hand point, its Jacobian
    by central differences of a marker there)."""
    path = motion_table(tmp_path / "motion.sto")
    plain = _problem(arm_model(), path).mechanics()
    model = arm_model()
    forearm = model.opensim.frames.resolve("/bodyset/forearm")
    model.add_frame_marker(FrameMarker("hand", *forearm.location(HAND)), forearm.body)
    table_time = np.linspace(0.0, 0.6, 40)
    load = _hand_load(model, table_time)
    problem = _problem(model, path, external_loads=[load])
    loaded = problem.mechanics()
    dae = problem.dae
    position = dae.output_function(["hand.position"])
    names = dae.state_names
    forces = load.table.evaluate(loaded.times)[:, :3]
    for k, when in enumerate(loaded.times):
        x = np.zeros(dae.nx)
        for j, c in enumerate(problem.coordinates):
            x[names.index(f"{c}.value")] = loaded.q[k, j]
        generalized = []
        for j, c in enumerate(problem.coordinates):
            step = np.zeros(dae.nx)
            step[names.index(f"{c}.value")] = 1e-6
            ends = [np.asarray(position(np.zeros(dae.nx), x + s, [], np.zeros(dae.nu), dae.p0,
                                        when)).ravel() for s in (step, -step)]
            generalized.append(forces[k] @ (ends[0] - ends[1]) / 2e-6)
        np.testing.assert_allclose(loaded.required[k] - plain.required[k],
                                   -np.array(generalized), rtol=1e-6, atol=1e-6)
    assert np.max(np.abs(loaded.required - plain.required)) > 1.0


def test_solution_with_a_load_meets_the_equations_of_motion(tmp_path):
    path = motion_table(tmp_path / "motion.sto")
    model = arm_model()
    problem = _problem(model, path, external_loads=[_hand_load(model, np.linspace(0, 0.6, 40))],
                       minimize_sum_squared_activations=True)
    solution = problem.solve()
    assert solution.success, solution.status
    assert solution.motion_residual < 1e-6
    mech = problem.mechanics()
    tensions = np.array([m.material.max_iso_force * solution[f"{m.name}.normalized_tendon_force"]
                         for m in problem.muscles])
    reserves = np.array([problem.reserves[c] * solution[f"{reserve_name(model, c)}.control"]
                         for c in problem.coordinates])
    for k in range(len(mech.times)):
        balance = mech.required[k] + mech.tension_gains[k] @ tensions[:, k] - reserves[:, k]
        assert np.max(np.abs(balance)) < 1e-6


def test_loads_outside_the_time_range_are_refused_and_not_kept(tmp_path):
    path = motion_table(tmp_path / "motion.sto")
    model = arm_model()
    short = _hand_load(model, np.linspace(0.0, 0.4, 10))
    with pytest.raises(ValueError, match=r"'hand_load': the problem's time range .* must lie "
                                         r"within the table's time range \[0.0, 0.4\]"):
        _problem(model, path, external_loads=[short])
    assert model.external_forces() == []
    problem = _problem(model, path, external_loads=[short], final_time=0.4)
    assert model.external_forces() == [short]
    _problem(model, path, external_loads=[short], final_time=0.3)   # kept once
    assert model.external_forces() == [short]
    assert problem.final_time == 0.4
    with pytest.raises(ValueError, match="external_loads must be an ExternalLoads XML path or "
                                         "ExternalForce objects, got"):
        _problem(arm_model(), path, external_loads=[3.0])


def test_external_loads_from_an_opensim_file(tmp_path):
    """An ExternalLoads XML path: read onto the model."""
    time = np.linspace(0.0, 0.6, 13)
    write_storage(tmp_path / "hand.mot", time, {
        "hand_vx": 0 * time, "hand_vy": -20 + 0 * time, "hand_vz": 0 * time,
        "hand_px": 0.02 + 0 * time, "hand_py": -0.25 + 0 * time, "hand_pz": 0 * time})
    (tmp_path / "hand.xml").write_text(
        "<OpenSimDocument><ExternalLoads name='hand'><objects>"
        "<ExternalForce name='weight'><applied_to_body>forearm</applied_to_body>"
        "<point_expressed_in_body>forearm</point_expressed_in_body>"
        "<force_identifier>hand_v</force_identifier><point_identifier>hand_p</point_identifier>"
        "</ExternalForce></objects><datafile>hand.mot</datafile></ExternalLoads>"
        "</OpenSimDocument>")
    path = motion_table(tmp_path / "motion.sto")
    model = arm_model()
    problem = _problem(model, path, external_loads=tmp_path / "hand.xml")
    assert [load.name for load in model.external_forces()] == ["weight"]
    plain = _problem(arm_model(), path)
    # a constant downward hand load needs more elbow flexion torque
    difference = problem.mechanics().required - plain.mechanics().required
    assert np.all(np.abs(difference) > 0.1)
