"""Benchmark of the simulator: build vs stepping time, per step and per demo.

    python benchmarks/bench_simulate.py [--repeat N]

Cases: the whole EquilibriumMuscleDemo (2 s at h = 0.01, force-velocity on)
with each integrator, with the symbolic prescribed motion (steps batched in
CasADi) and with ArtiSynth's Python LengthController (one CasADi call per
step); the undamped RigidBodySpring with radau_iia (2 s at h = 0.001, the
energy test).  Each case is built and run ``--repeat`` times (default 7);
the medians are written to benchmarks/results/simulate.json.

"build" is the CasADi construction (model.dae(), the Newton step function,
its batched map); "step" the time stepping; "outputs" the evaluation of all
named outputs; "total" all of these plus the model construction.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import casadi

from common import write_json
from symmuscle.demos import build_equilibrium_muscle_demo, build_rigid_body_spring
from symmuscle.simulation import Simulator

CASES = {
    "equilibrium_muscle/backward_euler/prescribed":
        (lambda: build_equilibrium_muscle_demo(), "backward_euler", 0.01, 2.0),
    "equilibrium_muscle/radau_iia/prescribed":
        (lambda: build_equilibrium_muscle_demo(), "radau_iia", 0.01, 2.0),
    "equilibrium_muscle/backward_euler/python_controller":
        (lambda: build_equilibrium_muscle_demo(controller="python"), "backward_euler", 0.01, 2.0),
    "rigid_body_spring_undamped/radau_iia":
        (lambda: build_rigid_body_spring(damping=0.0), "radau_iia", 0.001, 2.0),
}


def run_case(build, integrator, h, t_final):
    start = time.perf_counter()
    model = build()
    simulator = Simulator(model, h, integrator)
    result = simulator.run(t_final)
    total = time.perf_counter() - start
    stats = result.stats
    return {"build": stats["build_time"], "step": stats["step_time"],
            "outputs": stats["output_time"], "total": total, "n_steps": stats["n_steps"]}


def median_of(runs, key):
    return statistics.median(run[key] for run in runs)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "simulate.json"))
    args = parser.parse_args(argv)
    report = {"python": platform.python_version(), "casadi": casadi.__version__,
              "machine": platform.machine(), "repeat": args.repeat, "cases": {}}
    for name, (build, integrator, h, t_final) in CASES.items():
        runs = [run_case(build, integrator, h, t_final) for _ in range(args.repeat)]
        n = runs[0]["n_steps"]
        case = {key: median_of(runs, key) for key in ("build", "step", "outputs", "total")}
        case.update({"integrator": integrator, "h": h, "t_final": t_final, "n_steps": n,
                     "per_step_us": 1e6 * case["step"] / n,
                     "build_share": case["build"] / case["total"],
                     "step_share": case["step"] / case["total"]})
        report["cases"][name] = case
        print(f"{name:55s} total {1e3 * case['total']:7.1f} ms  "
              f"build {1e3 * case['build']:6.1f} ms "
              f"({100 * case['build_share']:4.1f} %)  step {1e3 * case['step']:6.1f} ms "
              f"({case['per_step_us']:6.1f} us/step, {n} steps)  outputs "
              f"{1e3 * case['outputs']:5.1f} ms")
    write_json(args.out, report)


if __name__ == "__main__":
    main()
