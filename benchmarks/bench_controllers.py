"""Benchmark of the controllers: microseconds per call in C and in Python.

    python benchmarks/bench_controllers.py [--repeat N] [--t-final T] [--only CASE]

Cases: the inverse-force controller of the demo model (four rigid-tendon
Millard2012 muscles) and of the compliant model (two compliant-tendon
Millard2012 muscles), the tracking controller and the model-predictive
controller (horizon 8, at most 10 SQP iterations) of the demo model, the
latter with its default solver (condensed box QPs) and with
``solver="sqpmethod"`` (CasADi's sqpmethod and qrqp), measured in the same
run as the competitor; the ratios sqpmethod / condensed are reported.

For each case the Python controller first drives the simulator for
``--t-final`` seconds (h = 0.01) and the inputs of every call are recorded
(so the MPC's warm starts are realistic).  Then the controller's function
is evaluated on all recorded inputs

* in Python: the ``casadi.Function`` call (CasADi's virtual machine),
* in C through ctypes (:class:`symmuscle.codegen.CompiledFunction`),
* in C inside the generated example program (``main -r N`` on the
  recorded input in the middle of the run, CPU time),

``--repeat`` times (default 5); the medians of the mean time per call are
written to benchmarks/results/controllers.json, with the largest difference
between the C and Python outputs over the recorded inputs, the C compile
time, for tracking and MPC the closed-loop RMS tracking errors with the
Python and with the C controller, and, when valgrind is installed, the
machine instructions per call of the example program (callgrind: the
difference between 11 calls and 1 call, over 10; unaffected by the load of
the machine, whose load averages are recorded at the start and the end).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import casadi
import numpy as np

from common import write_json
from symmuscle import codegen
from symmuscle.controllers import build_model, make_controller
from symmuscle.controllers.catalog import default_targets
from symmuscle.simulation import Simulator

CASES = {"inverse/demo": ("inverse", "demo", {}),
         "inverse/compliant": ("inverse", "compliant", {}),
         "tracking/demo": ("tracking", "demo", {}), "mpc/demo": ("mpc", "demo", {}),
         "mpc-sqpmethod/demo": ("mpc", "demo", {"solver": "sqpmethod"})}
#: (case, competitor): the ratios competitor / case are reported.
COMPARISONS = [("mpc/demo", "mpc-sqpmethod/demo")]
H = 0.01


class Recorder:
    """An evaluator that records the inputs of every call."""

    def __init__(self, function):
        self.function, self.calls = function, []

    def __call__(self, *inputs):
        self.calls.append([np.array(v, dtype=float, copy=True) for v in inputs])
        return self.function(*inputs)


def closed_loop(kind, model_name, options, t_final, evaluator=None):
    """Run the simulator with the controller; returns (result, controller)."""
    model = build_model(model_name)
    controller = model.add_controller(make_controller(kind, model, H, **options))
    if evaluator is not None:
        controller.use(evaluator(controller))
    return Simulator(model, h=H).run(t_final), controller


def rms_error(result, model_name):
    target = default_targets(model_name)["mass"]
    error = result["mass.position"] - np.array([target(t) for t in result.t])
    return math.sqrt(np.mean(np.sum(error ** 2, axis=1)))


def time_calls(call, calls) -> float:
    """Mean seconds per call of ``call`` over the recorded inputs."""
    start = time.perf_counter()
    for inputs in calls:
        call(*inputs)
    return (time.perf_counter() - start) / len(calls)


def largest_difference(function, compiled, calls) -> float:
    worst = 0.0
    for inputs in calls:
        for want, got in zip(function(*inputs), compiled(*inputs)):
            worst = max(worst, float(np.max(np.abs(np.asarray(want) - np.asarray(got)),
                                            initial=0.0)))
    return worst


def instructions_per_call(code) -> float | None:
    """Machine instructions per call of the example program (callgrind), or
    None without valgrind."""
    if shutil.which("valgrind") is None:
        return None
    counts = []
    for repeats in (1, 11):
        result = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null"]
                                + code.main_command(repeats=repeats), capture_output=True,
                                text=True, check=True)
        counts.append(int(re.search(r"refs:\s+([0-9,]+)", result.stderr).group(1)
                          .replace(",", "")))
    return (counts[1] - counts[0]) / 10


def run_case(kind, model_name, options, args, directory):
    result, controller = closed_loop(kind, model_name, options, args.t_final,
                                     lambda c: Recorder(c.function))
    calls = controller.evaluator.calls
    function = controller.function
    middle = calls[len(calls) // 2]
    code = codegen.generate(function, directory / kind / model_name / "_".join(options.values()),
                            kind, example=middle)
    start = time.perf_counter()
    code.build()
    compile_time = time.perf_counter() - start
    compiled = code.load()[function.name()]
    python = [time_calls(function, calls) for _ in range(args.repeat)]
    ctypes_c = [time_calls(compiled, calls) for _ in range(args.repeat)]
    repeats = max(10, int(0.2 / max(statistics.median(ctypes_c), 1e-6)))
    inside_c = [code.time_main(repeats=repeats) for _ in range(args.repeat)]
    case = {"calls": len(calls), "python_us": 1e6 * statistics.median(python),
            "c_ctypes_us": 1e6 * statistics.median(ctypes_c),
            "c_main_us": statistics.median(inside_c),
            "max_abs_difference_c_python": largest_difference(function, compiled, calls),
            "compile_s": compile_time, "c_source_bytes": (Path(code.directory)
                                                          / f"{kind}.c").stat().st_size}
    case["speedup_c_main"] = case["python_us"] / case["c_main_us"]
    case["instructions_per_call"] = instructions_per_call(code)
    if kind != "inverse":
        c_result, _ = closed_loop(kind, model_name, options, args.t_final,
                                  lambda c: code.load()[c.function.name()])
        case["rms_tracking_error_python"] = rms_error(result, model_name)
        case["rms_tracking_error_c"] = rms_error(c_result, model_name)
    return case


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--t-final", type=float, default=2.0,
                        help="closed-loop run whose inputs are timed (s)")
    parser.add_argument("--only", choices=sorted(CASES), action="append",
                        help="run only this case (repeatable; default: all)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"
                                             / "controllers.json"))
    args = parser.parse_args(argv)
    report = {"python": platform.python_version(), "casadi": casadi.__version__,
              "machine": platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat,
              "h": H, "t_final": args.t_final, "c_flags": codegen.C_FLAGS,
              "load_average_start": os.getloadavg(), "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (kind, model_name, options) in CASES.items():
            if args.only and name not in args.only:
                continue
            case = run_case(kind, model_name, options, args, Path(tmp))
            report["cases"][name] = case
            line = (f"{name:18s} python {case['python_us']:8.1f} us  C/ctypes "
                    f"{case['c_ctypes_us']:8.1f} us  C/main {case['c_main_us']:8.1f} us  "
                    f"(x{case['speedup_c_main']:.1f})  |C - Python| "
                    f"{case['max_abs_difference_c_python']:.1e}")
            if "rms_tracking_error_c" in case:
                line += (f"  RMS error python {case['rms_tracking_error_python']:.3e} m, "
                         f"C {case['rms_tracking_error_c']:.3e} m")
            print(line)
    report["load_average_end"] = os.getloadavg()
    for name, competitor in COMPARISONS:
        cases = report["cases"]
        if name in cases and competitor in cases:
            ratios = {key: cases[competitor][key] / cases[name][key] for key in
                      ("python_us", "c_ctypes_us", "c_main_us", "instructions_per_call")
                      if cases[name].get(key)}
            report.setdefault("ratios", {})[f"{competitor} / {name}"] = ratios
            print(f"{competitor} / {name}: " + ", ".join(f"{k} x{v:.2f}"
                                                         for k, v in ratios.items()))
    print(f"load average {report['load_average_start']} -> {report['load_average_end']} "
          f"on {report['cpus']} CPUs")
    write_json(args.out, report)


if __name__ == "__main__":
    main()
