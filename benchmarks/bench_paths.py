"""Benchmark of muscle path geometry: the packaged arm's five path lengths and
their moment arms (10 values) per pose, against OpenSim 4.6 on the same model.

    python benchmarks/bench_paths.py [--poses N] [--repeat R]

Ours: one CasADi function q -> (lengths, moment arms -dl/dq) of the arm's
paths (symmuscle/data/arm.json; via points, BRA's conditional point, TRIlat's
moving point, both triceps over the TRI_wrap cylinder), built on hand-made
hinge kinematics; timed called once per pose from Python, mapped over all
poses in one call, and JIT-compiled to C and mapped.  OpenSim: the arm as
OpenSim built it (tests/data/osim/arm.osim), per pose setValue of both
coordinates, realizePosition, GeometryPath.getLength and computeMomentArm for
both coordinates of every muscle; it runs in OpenSim's own environment
(see --opensim-python), started by this script.  Poses are
random over both coordinate ranges (fixed seed).  Medians of ``--repeat``
runs go to benchmarks/results/paths.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OSIM = ROOT / "tests" / "data" / "osim" / "arm.osim"
SEED = 7


def poses(count):
    import random
    rng = random.Random(SEED)
    return [(rng.uniform(-1.5708, 3.14159), rng.uniform(0.0, 2.618)) for _ in range(count)]


def opensim_main(count, repeat):
    """Runs inside OpenSim's environment; prints seconds per pose (median) as JSON."""
    import statistics

    import opensim as osim
    model = osim.Model(str(OSIM))
    state = model.initSystem()
    shoulder = model.getCoordinateSet().get("r_shoulder_elev")
    elbow = model.getCoordinateSet().get("r_elbow_flex")
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    values = poses(count)

    def run():
        total = 0.0
        for a, b in values:
            shoulder.setValue(state, a, False)
            elbow.setValue(state, b, False)
            model.realizePosition(state)
            for m in muscles:
                path = m.getGeometryPath()
                total += path.getLength(state) + path.computeMomentArm(state, shoulder) + \
                    path.computeMomentArm(state, elbow)
        return total

    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / count)
    print(json.dumps({"per_pose": statistics.median(times), "opensim": osim.__version__,
                      "muscles": len(muscles)}))


def ours(count, repeat):
    import casadi as ca
    import numpy as np
    sys.path.insert(0, str(ROOT / "tests"))
    sys.path.insert(0, str(ROOT))
    from common import JIT_OPTIONS, jit_available, median_seconds
    from test_paths_arm import arm_paths
    from symmuscle.model import moment_arms

    start = time.perf_counter()
    chain, paths = arm_paths()
    lengths = ca.vertcat(*(p.path_length(chain) for p in paths.values()))
    f = ca.Function("arm_paths", [chain.q], [lengths, moment_arms(lengths, chain.q)])
    build = time.perf_counter() - start
    Q = np.array(poses(count)).T
    results = {"build_s": build, "nodes": f.n_nodes(), "poses": count}
    results["python_loop_per_pose"] = median_seconds(
        lambda: [f(Q[:, k]) for k in range(count)], repeat, count)
    mapped = f.map(count)
    results["mapped_per_pose"] = median_seconds(lambda: mapped(Q), repeat, count)
    if jit_available():
        start = time.perf_counter()
        compiled = ca.Function("arm_paths_c", [chain.q], f(chain.q), JIT_OPTIONS).map(count)
        compiled(Q)
        results["jit_build_s"] = time.perf_counter() - start
        results["jit_mapped_per_pose"] = median_seconds(lambda: compiled(Q), repeat, count)
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--opensim", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--opensim-python", default="/work/osim-venv/bin/python")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "paths.json"))
    args = parser.parse_args(argv)
    if args.opensim:
        opensim_main(args.poses, args.repeat)
        return
    import casadi
    from common import write_json
    report = {"python": platform.python_version(), "casadi": casadi.__version__,
              "machine": platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat,
              "note": "shared 2-core machine, loaded by other jobs: compare ratios measured "
                      "in the same run",
              "symmuscle": ours(args.poses, args.repeat)}
    if os.path.exists(args.opensim_python):
        out = subprocess.run([args.opensim_python, __file__, "--opensim", "--poses",
                              str(args.poses), "--repeat", str(args.repeat)],
                             capture_output=True, text=True, check=True)
        report["opensim"] = json.loads(out.stdout.strip().splitlines()[-1])
        report["ratio_opensim_to_python_loop"] = \
            report["opensim"]["per_pose"] / report["symmuscle"]["python_loop_per_pose"]
        report["ratio_opensim_to_mapped"] = \
            report["opensim"]["per_pose"] / report["symmuscle"]["mapped_per_pose"]
        if "jit_mapped_per_pose" in report["symmuscle"]:
            report["ratio_opensim_to_jit_mapped"] = \
                report["opensim"]["per_pose"] / report["symmuscle"]["jit_mapped_per_pose"]
    print(json.dumps(report, indent=1))
    write_json(args.out, report)


if __name__ == "__main__":
    main()
