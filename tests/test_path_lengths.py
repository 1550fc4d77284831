"""Path lengths as functions of the coordinates, and the Gauss-Seidel sweeps
fitted to coordinate bounds (symmuscle.model.path_lengths)."""

import numpy as np
import pytest

from symmuscle.materials import SimpleAxialMuscle
from symmuscle.model import HingeJoint, MechModel, MultiPointMuscle, PathPoint, RigidBody
from symmuscle.model.path_lengths import fit_multi_wrap_sweeps, path_length_function
from symmuscle.model.wrapping import RigidCylinder


def two_drums():
    """A rod on a hinge and a path over a ground cylinder, then one on the rod:
    near theta = -0.25 to 0 both wrap the one segment (sweeps matter), for theta in
    [2, 3] at most one does."""
    model = MechModel("two_drums")
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.1, 0.01, 0.2)))
    model.add_joint(HingeJoint("pin", None, rod, location_in_parent=(0.1, 0, 0)))
    muscle = MultiPointMuscle(
        "mus", material=SimpleAxialMuscle(0.0, 0.0, 100.0),
        points=[PathPoint(None, (-0.2, 0.01, -0.05)), PathPoint(rod, (0.1, 0.015, 0.05))],
        wraps=[RigidCylinder("A", 0.03, 1.0, translation=(-0.1, 0.0, 0.0)),
               RigidCylinder("B", 0.03, 1.0, rod)])
    model.add_axial_spring(muscle)
    return model, muscle


def lengths_at(model, angles):
    function, _ = path_length_function(model)
    return np.asarray(function.map(len(angles))(np.atleast_2d(angles))).ravel()


def test_lengths_and_moment_arms_are_the_models_outputs():
    model, _ = two_drums()
    function, names = path_length_function(model, moment_arms=True)
    assert names == ["pin_theta"]
    dae = model.dae()
    for theta in (-1.0, 0.25, 0.3, 2.5):
        x = dae.x0.copy()
        x[dae.states.slice("pin_theta", "value")] = theta
        outputs = dae.evaluate_outputs(x)
        length, arm = (float(v) for v in function(theta))
        assert length == pytest.approx(outputs["mus.length"], abs=1e-15)
        assert arm == pytest.approx(outputs["mus.moment_arm.pin_theta"], abs=1e-14)


def test_only_path_springs_are_accepted():
    model, muscle = two_drums()
    with pytest.raises(ValueError, match="springs must be path springs"):
        path_length_function(model, [muscle, object()])


def test_fitted_sweeps_reproduce_the_full_count_where_both_surfaces_wrap():
    model, muscle = two_drums()
    angles = np.random.default_rng(7).uniform(-3.0, 3.0, 300)
    reference = lengths_at(model, np.append(angles, [-0.25, 0.0]))
    report = fit_multi_wrap_sweeps(model, {"pin_theta": (-3.0, 3.0)}, tolerance=1e-12)
    entry = report["mus"]
    assert entry["was"] == 12 and entry["needed"] >= 2
    assert muscle.multi_wrap_sweeps == entry["sweeps"] == entry["needed"] + 1
    assert entry["largest_change_m"] <= 1e-12
    # fresh poses, not the fit's samples
    np.testing.assert_allclose(lengths_at(model, np.append(angles, [-0.25, 0.0])), reference,
                               rtol=0, atol=1e-12)
    # and fewer sweeps than fitted do change the length there
    muscle.multi_wrap_sweeps = 0
    assert np.abs(lengths_at(model, [-0.25, 0.0]) - reference[-2:]).max() > 1e-7


def test_bounds_where_the_surfaces_never_wrap_together_need_no_sweep():
    model, muscle = two_drums()
    report = fit_multi_wrap_sweeps(model, {"pin_theta": (2.0, 3.0)}, margin=0)
    assert report["mus"] == {"sweeps": 0, "needed": 0, "was": 12, "largest_change_m": 0.0}
    assert muscle.multi_wrap_sweeps == 0


def test_the_fit_never_raises_the_count():
    model, muscle = two_drums()
    muscle.multi_wrap_sweeps = 1
    report = fit_multi_wrap_sweeps(model, {"pin_theta": (-3.0, 3.0)}, tolerance=1e-15)
    assert report["mus"]["was"] == 1 and muscle.multi_wrap_sweeps == 1


def test_models_without_paths_over_two_surfaces_are_left_alone():
    model = MechModel("one_drum")
    rod = model.add_rigid_body(RigidBody("rod", 1.0, (0.1, 0.01, 0.2)))
    model.add_joint(HingeJoint("pin", None, rod))
    model.add_axial_spring(MultiPointMuscle(
        "mus", material=SimpleAxialMuscle(0.0, 0.0, 100.0),
        points=[PathPoint(None, (-0.2, 0.01, 0)), PathPoint(rod, (0.1, 0.015, 0))],
        wraps=[RigidCylinder("A", 0.03, 1.0)]))
    assert fit_multi_wrap_sweeps(model) == {}


@pytest.mark.parametrize("options, message", [
    (dict(bounds={"knee": (0, 1)}), r"bounds names coordinates .*\['knee'\]"),
    (dict(bounds={"pin_theta": (1, 0)}), r"bounds of 'pin_theta' must be finite with lower"),
    (dict(bounds={"pin_theta": (0, np.inf)}), r"bounds of 'pin_theta' must be finite"),
    (dict(samples=0), r"samples must be at least 1, got 0"),
    (dict(tolerance=0.0), r"tolerance must be positive and finite, got 0.0"),
    (dict(margin=-1), r"margin must be a non-negative integer, got -1"),
])
def test_bad_fit_arguments_are_refused_and_the_count_kept(options, message):
    model, muscle = two_drums()
    options.setdefault("bounds", {"pin_theta": (-1.0, 1.0)})
    with pytest.raises(ValueError, match=message):
        fit_multi_wrap_sweeps(model, **options)
    assert muscle.multi_wrap_sweeps == 12


def test_unbounded_coordinate_without_bounds_is_refused():
    model, _ = two_drums()
    with pytest.raises(ValueError, match=r"bounds of 'pin_theta' must be finite"):
        fit_multi_wrap_sweeps(model)


@pytest.mark.parametrize("value", [-1, 1.5, True, "2"])
def test_bad_sweep_counts_are_refused(value):
    _, muscle = two_drums()
    with pytest.raises(ValueError, match=r"multi_wrap_sweeps of path 'mus' must be a "
                                         r"non-negative integer"):
        muscle.multi_wrap_sweeps = value
    assert muscle.multi_wrap_sweeps == 12
