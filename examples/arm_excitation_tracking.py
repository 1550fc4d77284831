"""Excitation tracking on the jointed arm: recover five muscle excitations from the
elbow angle and noisy EMG.

The arm (``symmuscle/data/arm.json``: elbow hinge, biceps long and short heads,
brachialis with a conditional via point, two triceps heads over a wrap cylinder,
rigid-tendon DeGrooteFregly2016 muscles) moves with known excitations in the
simulator (shoulder locked, upper arm hanging).  The "measurements" are the elbow
angle (noise 0.01 rad) and EMG: the excitations with 5 % relative noise, smoothed
by a 50 ms moving average (as an EMG envelope is).  An optimal control problem on
the same model DAE tracks the angle and the EMG and finds the excitations; both
use the one residual of ``MechModel.dae()``.

    python examples/arm_excitation_tracking.py [OUT_DIR] [--intervals N]

Writes ``arm_tracking.png`` (excitations, elbow angle, muscle forces) and prints
the RMS excitation errors, the wall time and the Ipopt iterations.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from ocp import OptimalControlProblem  # noqa: E402
from symmuscle.model import ExcitationController, build_model  # noqa: E402
from symmuscle.simulation import simulate  # noqa: E402

MUSCLES = ("BIClong", "BICshort", "BRA", "TRIlong", "TRIlat")
ELBOW = "r_elbow_flex"
DURATION = 1.0


def _bump(t, centre, width):
    return math.exp(-((t - centre) / width) ** 2)


#: Known excitations: flexors, then extensors, over a co-contraction of 0.2.
TRUE_EXCITATIONS = {
    "BIClong": lambda t: 0.2 + 0.12 * _bump(t, 0.3, 0.12),
    "BICshort": lambda t: 0.2 + 0.10 * _bump(t, 0.35, 0.12),
    "BRA": lambda t: 0.2 + 0.15 * _bump(t, 0.3, 0.15),
    "TRIlong": lambda t: 0.2 + 0.15 * _bump(t, 0.7, 0.12),
    "TRIlat": lambda t: 0.2 + 0.12 * _bump(t, 0.75, 0.12),
}


def build_arm(excitations=None):
    """The packaged arm with the shoulder locked; with ``excitations`` (name ->
    function of t) controllers drive the muscles."""
    model = build_model("arm")
    model.coordinate("r_shoulder_elev").set_locked(True)
    for name in MUSCLES:
        muscle = model.axial_spring(name)
        if excitations is not None:
            muscle.set_excitation(excitations[name](0.0))
            model.add_controller(ExcitationController(muscle, excitations[name]))
    return model


def measure(noise_angle=0.01, noise_emg=0.05, h=0.002, seed=0):
    """Simulate with :data:`TRUE_EXCITATIONS` (Radau IIA); returns the sample times,
    the noisy elbow angle and EMG, and the simulation result."""
    result = simulate(build_arm(TRUE_EXCITATIONS), DURATION, h, "radau_iia")
    rng = np.random.default_rng(seed)
    t = result.t
    data = {f"{ELBOW}.value": result[f"{ELBOW}.value"]
            + noise_angle * rng.standard_normal(t.shape)}
    for name in MUSCLES:
        truth = np.array([TRUE_EXCITATIONS[name](s) for s in t])
        data[f"{name}.excitation"] = np.clip(
            truth * (1 + noise_emg * rng.standard_normal(t.shape)), 0, 1)
    return t, data, result


def envelope(times, values, window=0.05):
    """Moving average over ``window`` seconds (shorter at the ends)."""
    n = max(1, int(round(window / np.mean(np.diff(times)))))
    kernel = np.ones(n)
    return np.convolve(values, kernel, "same") / np.convolve(np.ones_like(values), kernel,
                                                             "same")


def recover(times, data, intervals=50, quiet=True, angle_weight=1.0, emg_weight=1.0):
    """Excitations that reproduce the angle and the EMG envelope; returns the OCP
    solution.  The weights go roughly with the inverse noise variances (0.01 rad
    on the angle, about 0.003 on the envelope): more weight on the angle makes the
    excitations fit its noise."""
    model = build_arm()
    problem = OptimalControlProblem(model, t_final=float(times[-1]), intervals=intervals)
    problem.track(f"{ELBOW}.value", times, data[f"{ELBOW}.value"], weight=angle_weight)
    emg = {name: envelope(times, data[f"{name}.excitation"]) for name in MUSCLES}
    for name in MUSCLES:
        problem.track(f"{name}.excitation", times, emg[name], weight=emg_weight)
    problem.set_initial(f"{ELBOW}.value", model.coordinate(ELBOW).default_value)
    problem.set_initial(f"{ELBOW}.speed", 0.0)
    angle = data[f"{ELBOW}.value"]
    problem.set_guess(f"{ELBOW}.value", angle, times)
    problem.set_guess(f"{ELBOW}.speed", np.gradient(angle, times), times)
    for name in MUSCLES:
        problem.set_guess(f"{name}.excitation", emg[name], times)
    return problem.solve(quiet=quiet)


def excitation_errors(solution) -> dict:
    """RMS error of each recovered excitation against the true one."""
    errors = {}
    for name in MUSCLES:
        t = solution.time_of(f"{name}.excitation")
        truth = np.array([TRUE_EXCITATIONS[name](s) for s in t])
        errors[name] = float(np.sqrt(np.mean((solution[f"{name}.excitation"] - truth) ** 2)))
    return errors


def emg_errors(times, data, smoothed=False) -> dict:
    """RMS error of the noisy EMG itself, raw or as the tracked envelope."""
    errors = {}
    for name in MUSCLES:
        emg = data[f"{name}.excitation"]
        emg = envelope(times, emg) if smoothed else emg
        truth = np.array([TRUE_EXCITATIONS[name](s) for s in times])
        errors[name] = float(np.sqrt(np.mean((emg - truth) ** 2)))
    return errors


def run(out_dir="arm_tracking", intervals=50, quiet=True) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times, data, truth = measure()
    solution = recover(times, data, intervals=intervals, quiet=quiet)
    references = {f"{name}.excitation": (times, [TRUE_EXCITATIONS[name](s) for s in times])
                  for name in MUSCLES}
    references[f"{ELBOW}.value"] = (times, data[f"{ELBOW}.value"])
    for name in MUSCLES:
        references[f"{name}.force"] = (truth.t, truth[f"{name}.force"])
    png = out / "arm_tracking.png"
    solution.plot(png, [f"{name}.excitation" for name in MUSCLES]
                  + [f"{ELBOW}.value"] + [f"{name}.force" for name in MUSCLES], references,
                  title=f"Arm: excitations from the elbow angle and 5 % noisy EMG "
                        f"({intervals} intervals)")
    return {"rms_error": excitation_errors(solution), "emg_rms_error": emg_errors(times, data),
            "envelope_rms_error": emg_errors(times, data, smoothed=True),
            "wall_time": solution.stats["wall_time"], "iterations": solution.iterations,
            "plot": png}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="arm_tracking")
    parser.add_argument("--intervals", type=int, default=50)
    args = parser.parse_args(argv)
    report = run(args.out, args.intervals)
    for name in MUSCLES:
        print(f"{name}: RMS excitation error {report['rms_error'][name]:.4f} "
              f"(raw EMG {report['emg_rms_error'][name]:.4f}, its envelope "
              f"{report['envelope_rms_error'][name]:.4f})")
    print(f"{report['iterations']} Ipopt iterations, {report['wall_time']:.2f} s; "
          f"plot {report['plot']}")


if __name__ == "__main__":
    main()
