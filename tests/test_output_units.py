"""Output for people: CSV headers and plot axes carry units."""

import numpy as np
import pytest

from symmuscle.demos import build_rigid_body_spring
from symmuscle.simulation import read_csv, simulate
from symmuscle.simulation.results import plot_columns, unit_of, with_unit


@pytest.mark.parametrize("name, unit", [
    ("t", "s"), ("mass.position.x", "m"), ("box.velocity.z", "m/s"),
    ("box.angular_velocity.y", "rad/s"), ("box.orientation.w", "-"),
    ("mus1.force_norm", "N"), ("left.force", "N"), ("left.length_rate", "m/s"),
    ("left.muscle_length", "m"), ("mus.excitation", "-"), ("mech.energy", "J"),
    ("mus.normalized_tendon_force", "F/Fo"), ("fv.mus1.force_norm", "N"),
])
def test_units_of_quantities(name, unit):
    assert unit_of(name) == unit
    assert with_unit(name) == f"{name} ({unit})"


def test_unknown_quantities_have_no_unit():
    assert unit_of("controller.gain") is None and with_unit("x[3]") == "x[3]"


@pytest.fixture(scope="module")
def result():
    return simulate(build_rigid_body_spring(), 0.2, 0.01)


def test_csv_headers_carry_units_and_read_back(result, tmp_path):
    path = result.to_csv(tmp_path / "r.csv", ["spr.force", "box.position", "mech.energy"])
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["t (s)", "spr.force (N)", "box.position.x (m)", "box.position.y (m)",
                      "box.position.z (m)", "mech.energy (J)"]
    table = read_csv(path)
    assert list(table) == ["t", "spr.force", "box.position.x", "box.position.y",
                           "box.position.z", "mech.energy"]
    np.testing.assert_array_equal(table["spr.force"], result["spr.force"])   # exact digits


def test_plot_axes_are_labelled_with_units(result):
    fig = result.plot(None, [["spr.force"], ["box.position"], ["spr.force", "box.position"]])
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["force (N)", "position (m)", ""]          # no common unit: no label
    assert fig.axes[-1].get_xlabel() == "time (s)"
    fig = plot_columns(None, result.t, {"a": result["spr.force"]}, ylabel="tension (N)")
    assert fig.axes[0].get_ylabel() == "tension (N)"


def test_jointed_outputs_and_ocp_columns_have_units():
    assert unit_of("BIClong.moment_arm.r_elbow_flex") == "m"
    assert unit_of("BIClong.lengthening_speed") == "m/s"
    assert unit_of("push.control") == "-"
    assert unit_of("elbow.reaction_torque.z") == "N m"
    assert unit_of("r_elbow_flex.value") is None        # rad or m: depends on the joint
