"""Excitation tracking on the jointed arm (examples/arm_excitation_tracking.py)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

PATH = Path(__file__).resolve().parents[1] / "examples" / "arm_excitation_tracking.py"
SPEC = importlib.util.spec_from_file_location("arm_excitation_tracking", PATH)
example = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(example)


@pytest.fixture(scope="module")
def tracked():
    times, data, truth = example.measure()
    solution = example.recover(times, data, intervals=25)
    return times, data, truth, solution


def test_tracking_recovers_the_excitations_to_the_emg_envelopes_accuracy(tracked):
    times, data, _, solution = tracked
    assert solution.success
    errors = example.excitation_errors(solution)
    raw = example.emg_errors(times, data)
    for name in example.MUSCLES:
        # measured: 0.002-0.004 against 0.011-0.013 for the raw EMG
        assert errors[name] <= 0.005
        assert errors[name] <= 0.5 * raw[name]


def test_tracked_elbow_angle_is_closer_to_the_truth_than_the_measurement(tracked):
    _, _, truth, solution = tracked
    t = solution.time_of("r_elbow_flex.value")
    true_angle = np.interp(t, truth.t, truth["r_elbow_flex.value"])
    error = np.sqrt(np.mean((solution["r_elbow_flex.value"] - true_angle) ** 2))
    assert error <= 0.005            # the measurement noise is 0.01 rad
    # the motion is large: it flexes the elbow over the wrap cylinder's onset
    assert np.ptp(true_angle) > 1.0
