"""What depends only on a material's properties is computed once per property
set: OpenSim's curves of a Millard muscle, the minimum muscle length of
OpenSim's rules; a property change rebuilds them."""

import math

import pytest

import symmuscle as sm


def counting(monkeypatch, cls, name):
    calls = []
    original = getattr(cls, name)

    def counted(self, *args, **kwargs):
        calls.append(name)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cls, name, counted)
    return calls


def test_millard_curves_are_built_once_per_property_set(monkeypatch):
    m = sm.Millard2012AxialMuscle(curves="opensim")
    calls = counting(monkeypatch, sm.Millard2012AxialMuscle, "curve_parameters_in_use")
    values = [m.active_force_length(0.6) for _ in range(5)]
    assert len(calls) == 1 and len(set(values)) == 1
    m.active_min_norm_fibre_length = 0.5            # a curve property: rebuilt
    changed = m.active_force_length(0.6)
    assert len(calls) == 2 and changed != values[0]
    fresh = sm.Millard2012AxialMuscle(curves="opensim")
    fresh.active_min_norm_fibre_length = 0.5
    assert changed == fresh.active_force_length(0.6)
    copy = m.copy()
    copy.active_min_norm_fibre_length = 0.4         # the copy's change leaves m alone
    assert m.active_force_length(0.6) == changed != copy.active_force_length(0.6)


def test_refused_curve_parameters_raise_every_time():
    m = sm.Millard2012AxialMuscle(curves="opensim")
    m.active_transition_norm_fibre_length = 0.95   # beyond the shoulder: OpenSim refuses
    for _ in range(2):
        with pytest.raises(ValueError, match="active_force_length curve"):
            m.curves_in_use()


def test_minimum_muscle_length_is_computed_once_per_property_set(monkeypatch):
    m = sm.Millard2012AxialMuscle(1000.0, 0.1, 0.2, 0.3, curves="opensim")
    calls = counting(monkeypatch, sm.Millard2012AxialMuscle, "minimum_fibre_length")
    lengths = [m.compute_lm_with_constant_vm(0.28 + 0.002 * i, 0.0, 0.5) for i in range(5)]
    assert len(calls) == 1 and len(set(lengths)) == 5
    m.maximum_pennation_angle = 0.5                 # raises the minimum fibre length
    low = m._minimum_muscle_length()
    lmin = 0.1 * math.sin(0.3) / math.sin(0.5)
    assert low == pytest.approx(math.sqrt(lmin ** 2 - (0.1 * math.sin(0.3)) ** 2), rel=1e-15)
    assert len(calls) == 2


def test_the_solve_evaluates_the_residual_once_per_length(monkeypatch):
    m = sm.Millard2012AxialMuscle(1000.0, 0.1, 0.2, 0.2, curves="opensim")
    lengths = []
    original = sm.Millard2012AxialMuscle._residual_of_lm

    def recording(self, *args):
        g = original(self, *args)
        return lambda lm: (lengths.append(lm), g(lm))[1]

    monkeypatch.setattr(sm.Millard2012AxialMuscle, "_residual_of_lm", recording)
    for i in range(20):
        lengths.clear()
        lm = m.compute_lm_with_constant_vm(0.28 + 1e-3 * i, 0.0, 0.5)
        assert len(lengths) == len(set(lengths)) and lm in lengths
        assert abs(m.equilibrium_residual(0.28 + 1e-3 * i, lm, 0.0, 0.5)) < 1e-9
