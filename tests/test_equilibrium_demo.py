"""ArtiSynth's EquilibriumMuscleDemo (facts.md section 5) with the compliant
Millard2012AxialMuscle, driven exactly as ArtiSynth drives it, and the CasADi
step function against the Python (ArtiSynth-compatible) stepping.

Call order that reproduces ArtiSynth's table (found by trying the candidates;
see ``test_forces_need_the_evaluation_at_time_zero``):

1. build: ``lm = compute_lm_with_constant_vm(0.75, 0, 1)``, ``set_muscle_length(lm)``;
2. t = 0: ``F = compute_f(0.75, 0, 0, 1)`` before any ``advance_state`` (h is
   still -1, so lm_prev is re-seeded from the equilibrium at l + ldot = 0.75);
3. each step [t0, t1] of 0.01 s: the controller sets l(t1) = 0.75 + t1 (ldot = +1)
   for t1 <= 0.75, 0.75 + (1.5 - t1) (ldot = -1) for t1 <= 1.5, then holds
   (ArtiSynth's source uses t1; the manual's listing shows t0, which does not
   reproduce the table); ``advance_state(t0, t1)``; ``F = compute_f(l, ldot, 0, 1)``.
"""

import math

import numpy as np
import pytest

import symmuscle as sm
from symmuscle.verification import ARTISYNTH_DEMO_TABLE

STEP = 0.01
N_STEPS = 150

#: t: (F with force-velocity, F ignoring force-velocity), from ArtiSynth (facts.md).
TABLE = {t: (with_fv, without_fv) for t, _, with_fv, without_fv in ARTISYNTH_DEMO_TABLE}
INITIAL_LM = 0.239253058397022


def demo_material(cls=sm.Millard2012AxialMuscle, ignore_force_velocity=False):
    m = cls(10.0, 0.5, 0.5, math.radians(20.0))
    m.ignore_force_velocity = ignore_force_velocity
    return m


def controller(t0, t1, use_t0=False):
    """The demo's LengthController: (l, ldot) at the end of [t0, t1]."""
    if t1 <= 0.75:
        return 0.75 + (t0 if use_t0 else t1), 1.0
    if t1 <= 1.5:
        return 0.75 + (1.5 - t1), -1.0
    return 0.75, 0.0


def step_times(n=N_STEPS):
    """ArtiSynth's step boundaries (integer nanosecond ticks -> seconds)."""
    return [(k / 100, (k + 1) / 100) for k in range(n)]


def run_demo(material, evaluate_at_zero=True, use_t0=False):
    """Drive ``material`` as the demo does; returns {t: force}."""
    material.set_muscle_length(material.compute_lm_with_constant_vm(0.75, 0.0, 1.0))
    forces = {}
    if evaluate_at_zero:
        forces[0.0] = material.compute_f(0.75, 0.0, 0.0, 1.0)
    for t0, t1 in step_times():
        l, ldot = controller(t0, t1, use_t0)
        material.advance_state(t0, t1)
        forces[round(t1, 2)] = material.compute_f(l, ldot, 0.0, 1.0)
    return forces


def test_initial_muscle_length():
    m = demo_material()
    assert m.compute_lm_with_constant_vm(0.75, 0.0, 1.0) == pytest.approx(INITIAL_LM, rel=1e-14)
    assert m.get_step_size() == -1.0


@pytest.mark.parametrize("column, ignore_fv", [(0, False), (1, True)])
def test_table_of_forces(column, ignore_fv):
    forces = run_demo(demo_material(ignore_force_velocity=ignore_fv))
    for t, expected in TABLE.items():
        assert forces[t] == pytest.approx(expected[column], rel=3e-14), t


@pytest.mark.parametrize("column, ignore_fv", [(0, False), (1, True)])
def test_table_through_a_muscle_component(column, ignore_fv):
    """The same through ``Muscle`` (which stores a copy of the material)."""
    muscle = sm.Muscle("mus1")
    material = demo_material(ignore_force_velocity=ignore_fv)
    muscle.set_material(material)
    muscle.set_excitation(1.0)
    stored = muscle.get_material()
    stored.set_muscle_length(stored.compute_lm_with_constant_vm(0.75, 0.0, 1.0))
    forces = {0.0: muscle.get_force_norm(0.75, 0.0)}
    for t0, t1 in step_times():
        l, ldot = controller(t0, t1)
        stored.advance_state(t0, t1)
        forces[round(t1, 2)] = muscle.get_force_norm(l, ldot)
    assert all(forces[t] == pytest.approx(v[column], rel=3e-14) for t, v in TABLE.items())
    assert material.get_step_size() == -1.0  # the caller's material is untouched


def test_forces_need_the_evaluation_at_time_zero():
    """Without the t = 0 evaluation the first step re-seeds lm_prev from ldot = 1
    and the force at t = 0.01 differs from ArtiSynth's by about 0.6 %."""
    forces = run_demo(demo_material(), evaluate_at_zero=False)
    assert abs(forces[0.01] / TABLE[0.01][0] - 1) > 1e-3


def test_manual_listing_controller_does_not_reproduce_the_table():
    forces = run_demo(demo_material(), use_t0=True)
    assert abs(forces[0.25] / TABLE[0.25][0] - 1) > 1e-3


# --- the CasADi step function on the demo -----------------------------------------

@pytest.mark.parametrize("cls", [sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle])
@pytest.mark.parametrize("ignore_fv", [False, True])
def test_casadi_step_agrees_with_python_stepping(cls, ignore_fv):
    """Each step from the same lm_prev: lm agrees to the Brent length tolerance
    1e-8 (T + lo) and F to 1e-6; the CasADi residual is at machine precision."""
    m = demo_material(cls, ignore_fv)
    step = m.step_function()
    tol = 1e-8 * (m.tendon_slack_length + m.opt_fibre_length)
    m.set_muscle_length(m.compute_lm_with_constant_vm(0.75, 0.0, 1.0))
    m.compute_f(0.75, 0.0, 0.0, 1.0)
    lm_errors, f_errors = [], []
    for t0, t1 in step_times():
        l, ldot = controller(t0, t1)
        m.advance_state(t0, t1)
        force = m.compute_f(l, ldot, 0.0, 1.0)
        lm, f, residual = (float(v) for v in step(l, m.get_muscle_length_prev(), t1 - t0, 1.0))
        lm_errors.append(abs(lm - m.get_muscle_length()))
        f_errors.append(abs(f / force - 1))
        assert abs(residual) < 1e-12
    assert max(lm_errors) < tol
    assert max(f_errors) < 1e-6


@pytest.mark.parametrize("column, ignore_fv", [(0, False), (1, True)])
def test_casadi_step_trajectory_reproduces_the_table(column, ignore_fv):
    """The whole demo with the CasADi solves alone (first call: the static
    equilibrium, which is what ArtiSynth's first computeF with h = -1 from the
    static equilibrium returns; the step function gives NaN for h <= 0)."""
    m = demo_material(ignore_force_velocity=ignore_fv)
    step = m.step_function()
    lm, f, _ = (float(v) for v in m.static_solve_function()(0.75, 0.0, 1.0))
    forces = {0.0: f}
    for t0, t1 in step_times():
        l, _ = controller(t0, t1)
        lm, f, _ = (float(v) for v in step(l, lm, t1 - t0, 1.0))
        forces[round(t1, 2)] = f
    errors = [abs(forces[t] / v[column] - 1) for t, v in TABLE.items()]
    assert max(errors) < 1e-6


def test_step_function_is_cached_and_maps():
    m = demo_material()
    f = m.step_function()
    assert m.step_function() is f
    assert f.name_in() == ["l", "lm_prev", "h", "excitation"]
    assert f.name_out() == ["lm", "F", "residual"]
    lengths = [0.8, 0.9, 1.0, 1.1]
    out = f.map(4)(np.array([lengths]), 0.3, 0.01, 1.0)
    assert np.asarray(out[0]).shape == (1, 4)
    one_by_one = [float(f(l, 0.3, 0.01, 1.0)[1]) for l in lengths]
    assert np.asarray(out[1]).ravel().tolist() == one_by_one


def test_step_function_generates_c(tmp_path, monkeypatch):
    import shutil
    import subprocess

    import casadi as ca

    m = demo_material()
    step = m.step_function()
    monkeypatch.chdir(tmp_path)
    step.generate("step.c")
    source = tmp_path / "step.c"
    assert "Millard2012AxialMuscle_step" in source.read_text()
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler to build the generated code")
    library = tmp_path / "step.so"
    subprocess.run([compiler, "-O1", "-shared", "-fPIC", str(source), "-o", str(library)],
                   check=True)
    compiled = ca.external(step.name(), str(library))
    for args in [(1.0, 0.5, 0.01, 1.0), (0.76, INITIAL_LM, 0.01, 1.0), (0.4, 0.2, 0.01, 0.5)]:
        assert [float(v) for v in compiled(*args)] == pytest.approx(
            [float(v) for v in step(*args)], rel=1e-13, abs=1e-13)
