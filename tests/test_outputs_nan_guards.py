"""The materials' compiled laws and symbolic solves are NaN-guarded by the one
helper, evaluation.guarded_function: NaN (or, for a solve, an input outside
its range) in, NaN out; valid inputs give the law's values."""

import math

import numpy as np
import pytest

import symmuscle as sm
from symmuscle import evaluation
from symmuscle.materials import base, equilibrium


@pytest.fixture
def built(monkeypatch):
    names = []
    for module in (base, equilibrium):
        original = module.guarded_function

        def recording(name, *args, original=original, **kwargs):
            names.append(name)
            return original(name, *args, **kwargs)

        monkeypatch.setattr(module, "guarded_function", recording)
    return names


def test_a_material_law_is_built_guarded(built):
    m = sm.LinearAxialMaterial(20.0, 10.0)
    f = m.function()
    assert built == ["LinearAxialMaterial"]
    assert np.asarray(f(0.5, 0.1, 0.0, 0.0)[0]).item() == pytest.approx(11.0)
    for nan_at in range(4):
        args = [0.5, 0.1, 0.0, 0.0]
        args[nan_at] = math.nan
        assert all(math.isnan(float(out)) for out in f(*args))


def test_an_equilibrium_solve_is_built_guarded(built):
    m = sm.Millard2012AxialMuscle(12.345, 0.5, 0.5, 0.3)     # properties no other test uses:
    step = m.step_function()
    static = m.static_solve_function()     # functions are cached per property set
    assert built == ["Millard2012AxialMuscle_step", "Millard2012AxialMuscle_static_solve"]
    lm, force, residual = (float(v) for v in static(0.75, 0.0, 1.0))
    assert lm == pytest.approx(m.compute_lm_with_constant_vm(0.75, 0.0, 1.0), abs=1e-9)
    assert abs(residual) < 1e-9 and force > 0
    for args in [(0.75, lm, 0.0, 1.0), (0.75, lm, 0.01, 2.0), (math.nan, lm, 0.01, 1.0),
                 (-0.1, lm, 0.01, 1.0)]:             # h = 0, e = 2, NaN, l < 0
        assert all(math.isnan(float(v)) for v in step(*args)), args
    assert all(math.isfinite(float(v)) for v in step(0.75, lm, 0.01, 1.0))


def test_the_helper_is_the_one_in_evaluation():
    assert base.guarded_function is evaluation.guarded_function
    assert equilibrium.guarded_function is evaluation.guarded_function
