"""Excitation tracking round trip: simulate two antagonist compliant-tendon
Millard muscles moving a mass with known excitations, recover the excitations
from the simulated motion and tendon forces alone."""

import numpy as np
import pytest

from ocp import excitation_tracking as et


@pytest.fixture(scope="module")
def noise_free():
    times, data, result = et.measure()
    return times, data, result, et.recover(times, data)


def test_simulated_motion_is_driven_by_the_excitations(noise_free):
    times, data, result, _ = noise_free
    x = data["mass.position.x"]
    assert np.ptp(x) > 0.005                        # the mass really moves
    assert result["left.excitation"][-1] == pytest.approx(et.TRUE_EXCITATIONS["left"](1.0))
    assert data["left.force"].min() > 1.0 and data["right.force"].min() > 1.0


def test_noise_free_excitations_are_recovered_within_1e_3_rms(noise_free):
    *_, solution = noise_free
    assert solution.success and solution.iterations < 60     # README: 6
    errors = et.excitation_error(solution)
    assert errors["left"] < 1e-3 and errors["right"] < 1e-3, errors
    # the recovered trajectory reproduces the measurements
    assert solution.goals["track_left.force"] < 1e-4
    assert solution.goals["track_mass.position.x"] < 1e-9


def test_one_percent_noise_stays_within_the_stated_bound():
    times, data, _ = et.measure(noise=0.01, seed=1)
    solution = et.recover(times, data)
    errors = et.excitation_error(solution)
    assert errors["left"] < 0.02 and errors["right"] < 0.02, errors
    # scaled variables: tens of iterations (unscaled: more than 500, same optimum)
    assert solution.iterations < 100


def test_the_scaled_solve_reaches_the_unscaled_optimum():
    times, data, _ = et.measure(noise=0.01)
    scaled = et.recover(times, data, intervals=30)
    unscaled = et.recover(times, data, intervals=30, scaling="none")
    assert scaled.objective == pytest.approx(unscaled.objective, rel=1e-6)
    for name in ("left.excitation", "right.excitation"):
        np.testing.assert_allclose(scaled[name], unscaled[name], atol=1e-4)


def test_run_writes_plots(tmp_path):
    report = et.run(tmp_path, intervals=40)
    for label in ("noise_free", "noise_0.01"):
        png = tmp_path / f"excitation_tracking_{label}.png"
        assert png.read_bytes()[:4] == b"\x89PNG"
        assert (tmp_path / f"excitation_tracking_{label}.csv").exists()
    assert report["noise_free"]["rms_error"]["left"] < 0.01
