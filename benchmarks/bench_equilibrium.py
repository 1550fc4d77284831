"""Cost of the compliant-tendon equilibrium solve of Millard2012AxialMuscle and
Thelen2003AxialMuscle (EquilibriumMuscleDemo parameters: Fo 10, lo 0.5, T 0.5,
phi_o 20 deg, excitation 1).

Measured, in microseconds per call (median over ``--repeat`` runs):

* ``compute_lm_with_constant_vm``: Python Brent on a compiled residual
  (ArtiSynth's solve), at the demo's lengths;
* one Python step, ``advance_state`` + ``compute_f``, along the demo trajectory;
* one call of the CasADi step function ``(l, lm_prev, h, a) -> (lm, F, residual)``
  from Python: plain call, through CasADi's preallocated buffers, and its
  SX-expanded form through buffers; plus the cost per step inside CasADi when
  mapped over many independent steps (no Python in the loop), in the virtual
  machine and, where a C compiler is available, JIT-compiled;
* the Brent solve's number of residual evaluations.

Usage: ``python benchmarks/bench_equilibrium.py [--repeat 7] [--calls 2000]``.
Prints a table and writes ``benchmarks/results/equilibrium.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import tempfile

import casadi as ca
import numpy as np

import symmuscle as sm
from common import JIT_OPTIONS, jit_available, median_seconds, write_json
from symmuscle.materials.equilibrium_solve import CompiledFunction



def demo_material(cls):
    return cls(10.0, 0.5, 0.5, math.radians(20.0))


def demo_trajectory():
    """(t0, t1, l, ldot) of the demo's 150 steps (l(t1) as ArtiSynth's controller)."""
    steps = []
    for k in range(150):
        t0, t1 = k / 100, (k + 1) / 100
        if t1 <= 0.75:
            l, ldot = 0.75 + t1, 1.0
        else:
            l, ldot = 0.75 + (1.5 - t1), -1.0
        steps.append((t0, t1, l, ldot))
    return steps


def median_us(run, calls, repeat):
    """Median over ``repeat`` runs of the time per call of ``run`` (which makes
    ``calls`` calls), in microseconds."""
    return median_seconds(run, repeat, calls) * 1e6


def stepping_inputs(m):
    """(l, lm_prev, h) of each demo step, recorded from the Python stepping."""
    m.set_muscle_length(m.compute_lm_with_constant_vm(0.75, 0.0, 1.0))
    m.compute_f(0.75, 0.0, 0.0, 1.0)
    rows = []
    for t0, t1, l, ldot in demo_trajectory():
        m.advance_state(t0, t1)
        rows.append((l, m.get_muscle_length_prev(), t1 - t0))
        m.compute_f(l, ldot, 0.0, 1.0)
    return rows


def count_residual_evaluations(m, lengths):
    """Mean number of G evaluations per ``compute_lm_with_constant_vm``."""
    counter = {"n": 0}
    original = m._residual_of_lm

    def counting(l, vm, a):
        g = original(l, vm, a)

        def counted(lm):
            counter["n"] += 1
            return g(lm)
        return counted

    m._residual_of_lm = counting
    for l in lengths:
        m.compute_lm_with_constant_vm(l, 0.0, 1.0)
    del m._residual_of_lm
    return counter["n"] / len(lengths)


def bench(cls, calls, repeat, use_jit):
    m = demo_material(cls)
    row = {"material": cls.__name__}
    lengths = [l for _, _, l, _ in demo_trajectory()]
    picks = [lengths[i % len(lengths)] for i in range(calls)]

    row["static_solve_us"] = median_us(
        lambda: [m.compute_lm_with_constant_vm(l, 0.0, 1.0) for l in picks], calls, repeat)
    row["residual_evaluations_per_solve"] = count_residual_evaluations(m, lengths)

    trajectory = demo_trajectory()

    def python_demo():
        m.set_muscle_length(m.compute_lm_with_constant_vm(0.75, 0.0, 1.0))
        m.compute_f(0.75, 0.0, 0.0, 1.0)
        for t0, t1, l, ldot in trajectory:
            m.advance_state(t0, t1)
            m.compute_f(l, ldot, 0.0, 1.0)
    python_demo()
    row["python_step_us"] = median_us(python_demo, len(trajectory), repeat)

    inputs = stepping_inputs(demo_material(cls))
    step = m.step_function()
    row["casadi_step_call_us"] = median_us(
        lambda: [step(l, lm_prev, h, 1.0) for l, lm_prev, h in inputs], len(inputs), repeat)
    x = ca.MX.sym("x", 4)
    vector_step = ca.Function("vector_step", [x], [ca.vertcat(*step(*ca.vertsplit(x)))])
    for key, function in (("casadi_step_buffer_us", vector_step),
                          ("casadi_step_sx_buffer_us", vector_step.expand())):
        fast = CompiledFunction(function)
        row[key] = median_us(lambda: [fast(l, lm_prev, h, 1.0) for l, lm_prev, h in inputs],
                             len(inputs), repeat)

    n = 10_000
    pick = np.array([inputs[i % len(inputs)] for i in range(n)]).T
    args = [pick[0:1], pick[1:2], pick[2:3], 1.0]
    mapped = step.map(n, "serial")
    row["casadi_step_mapped_us"] = median_us(lambda: mapped(*args), n, repeat)
    if use_jit:
        expanded = step.expand().map(n)
        symbols = expanded.mx_in()
        jitted = ca.Function("step_jit", symbols, expanded.call(symbols), JIT_OPTIONS)
        assert np.allclose(np.asarray(jitted(*args)[1]), np.asarray(mapped(*args)[1]),
                           rtol=1e-12, atol=1e-12)
        row["casadi_step_mapped_jit_us"] = median_us(lambda: jitted(*args), n, repeat)
    return row


COLUMNS = [
    ("static_solve_us", "compute_lm_with_constant_vm (Python Brent)"),
    ("python_step_us", "advance_state + compute_f (Python Brent)"),
    ("casadi_step_call_us", "CasADi step_function(), plain call"),
    ("casadi_step_buffer_us", "CasADi step_function(), buffered call"),
    ("casadi_step_sx_buffer_us", "CasADi step_function().expand(), buffered call"),
    ("casadi_step_mapped_us", "CasADi step, mapped over 1e4 steps (VM)"),
    ("casadi_step_mapped_jit_us", "CasADi step, mapped over 1e4 steps (JIT C)"),
    ("residual_evaluations_per_solve", "G evaluations per Brent solve (count)"),
]


def time_opensim(python):
    """OpenSim's equilibrateMuscles timings, run now in OpenSim's environment."""
    tool = os.path.join(os.path.dirname(__file__), os.pardir, "tools", "opensim_reference.py")
    with tempfile.TemporaryDirectory() as scratch:
        subprocess.run([python, tool, "--time", "--out", scratch], check=True,
                       stdout=subprocess.DEVNULL)
        with open(os.path.join(scratch, "opensim_timing.json")) as fh:
            return json.load(fh)["results"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--no-jit", action="store_true")
    parser.add_argument("--opensim-python",
                        help="python of a virtual environment with opensim: time OpenSim's "
                             "equilibrateMuscles in the same run (tools/opensim_reference.py)")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "equilibrium.json"))
    args = parser.parse_args()
    use_jit = not args.no_jit and jit_available()
    rows = [bench(cls, args.calls, args.repeat, use_jit)
            for cls in (sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle)]
    print(f"microseconds per call, median of {args.repeat} runs; JIT: {use_jit}")
    print(f"{'':50s}" + "".join(f"{r['material']:>24s}" for r in rows))
    for key, label in COLUMNS:
        if any(key in r for r in rows):
            print(f"{label:50s}" + "".join(
                f"{r[key]:24.2f}" if key in r else " " * 24 for r in rows))
    opensim = time_opensim(args.opensim_python) if args.opensim_python else None
    if opensim:
        print("OpenSim equilibrateMuscles, same run (median microseconds per call):")
        for name, entry in opensim.items():
            print(f"  {name:40s} {entry['median_us']:8.2f}")
    write_json(args.out, {"machine": platform.platform(), "processor": platform.processor(),
                          "python": platform.python_version(), "casadi": ca.__version__,
                          "numpy": np.__version__, "repeat": args.repeat,
                          "unit": "microseconds", "rows": rows,
                          "opensim_equilibrate_muscles": opensim})


if __name__ == "__main__":
    main()
