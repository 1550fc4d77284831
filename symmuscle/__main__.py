"""symmuscle's command line: excitation tracking, curve figures, demos, verification, C code.

Usage: ``python -m symmuscle COMMAND ...`` (``--help`` after a command for its options).

Commands are registered in :data:`COMMANDS` as ``name -> (help, add_arguments, run)``.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from .cli_arguments import count, number_in, output_directory, positive_number


def _add_curves_arguments(parser):
    parser.add_argument("--out", default="curves", type=output_directory,
                        help="output directory for the PNG files")


def _run_curves(args):
    from .plots import write_curve_figures

    for path in write_curve_figures(args.out):
        print(f"wrote {path}")
    return 0


#: The demos of ``python -m symmuscle demo NAME`` (see :data:`symmuscle.demos.DEMOS`).
DEMO_NAMES = ("rigid_body_spring", "simple_muscle", "equilibrium_muscle", "double_pendulum",
              "arm")


def _excitation(text: str):
    """``ramp`` or a number in [0, 1]."""
    if text == "ramp":
        return text
    try:
        return number_in(0.0, 1.0)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1] or 'ramp', "
                                         f"got {text!r}") from None


def _add_demo_arguments(parser):
    parser.add_argument("name", choices=DEMO_NAMES, help="which demo to run")
    parser.add_argument("--out", default="demo_output", type=output_directory,
                        help="output directory (CSV, PNG)")
    parser.add_argument("--t-final", type=positive_number, default=None,
                        help="simulated time in s (default: 5, or 2 for equilibrium_muscle, "
                             "1.5 for arm)")
    parser.add_argument("--h", type=positive_number, default=None,
                        help="time step in s (default 0.01, 0.005 for arm)")
    parser.add_argument("--integrator", default=None,
                        choices=("backward_euler", "radau_iia"),
                        help="implicit integrator (default backward_euler, radau_iia for the "
                             "jointed demos)")
    parser.add_argument("--excitation", default="ramp", type=_excitation,
                        help="simple_muscle: a constant in [0, 1], or 'ramp' (0 -> 0.6 over 1-2 s)")
    parser.add_argument("--progress", action="store_true", help="print progress to stderr")


def _run_demo(args):
    from . import demos

    options = {"out_dir": args.out, "progress": args.progress}
    for name in ("t_final", "h", "integrator"):
        if getattr(args, name) is not None:
            options[name] = getattr(args, name)
    if args.name == "simple_muscle":
        options["excitation"] = demos.ramp_excitation if args.excitation == "ramp" \
            else args.excitation
    outcome = demos.DEMOS[args.name][1](**options)
    for path in outcome["files"]:
        print(f"wrote {path}")
    for label, value in outcome.get("max_difference", {}).items():
        print(f"{label}: largest |muscle/tendon - equilibrium| force difference {value:.3g} N")
    return 0


def _add_track_arguments(parser):
    parser.add_argument("--out", default="tracking", type=output_directory,
                        help="output directory (PNG, CSV)")
    parser.add_argument("--noise", type=number_in(0.0, 1.0), default=0.01,
                        help="relative measurement noise of the second run, in [0, 1] "
                             "(default 0.01)")
    parser.add_argument("--intervals", type=count(1), default=100, help="mesh intervals")
    parser.add_argument("--verbose", action="store_true", help="show Ipopt's iterations")


def _run_track(args):
    from ocp import excitation_tracking

    print("simulating two antagonist muscles with known excitations, then recovering the "
          "excitations from the motion and tendon forces ...")
    report = excitation_tracking.run(args.out, args.noise, args.intervals, quiet=not args.verbose)
    for label, entry in report.items():
        errors = ", ".join(f"{name} {value:.2e}" for name, value in entry["rms_error"].items())
        print(f"{label}: RMS excitation error {errors} ({entry['iterations']} Ipopt iterations, "
              f"{entry['wall_time']:.2f} s); wrote {entry['plot']}")
    return 0


def _add_verify_arguments(parser):
    parser.add_argument("--report", metavar="DIR", default=None,
                        help="also write a Markdown report with one figure per comparison "
                             "into DIR")


def _run_verify(args):
    from .verification import comparisons, report, write_report

    results = comparisons()
    print(report(results))
    if args.report is not None:
        print(f"wrote {write_report(args.report, results)}")
    failed = [c.title for c in results if not c.passed]
    if failed:
        print(f"{len(failed)} comparison(s) failed: {'; '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _add_codegen_arguments(parser):
    from .codegen import add_cli_arguments

    add_cli_arguments(parser)


def _run_codegen(args):
    from .codegen import run_cli

    return run_cli(args)


COMMANDS = {
    "verify": ("compare with ArtiSynth's demo trace and OpenSim's curves and equilibria; "
               "exit status 1 if a comparison fails", _add_verify_arguments, _run_verify),
    "track": ("excitation tracking: recover muscle excitations from simulated motion and "
              "forces; write plots", _add_track_arguments, _run_track),
    "curves": ("plot every material's curves (manual Figures 4.5, 4.6, 4.9-4.12) to PNG",
               _add_curves_arguments, _run_curves),
    "demo": (f"run a demo model ({', '.join(DEMO_NAMES)}); write CSV and PNG",
             _add_demo_arguments, _run_demo),
    "codegen": ("generate C (.c, .h, Makefile, example main.c) for a material, a demo "
                "model's residual or step, or a controller", _add_codegen_arguments,
                _run_codegen),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``symmuscle`` command line with ``argv`` (default ``sys.argv[1:]``);
    returns the exit status."""
    parser = argparse.ArgumentParser(prog="symmuscle", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add_arguments, _) in COMMANDS.items():
        add_arguments(sub.add_parser(name, help=help_text))
    args = parser.parse_args(argv)
    return COMMANDS[args.command][2](args)


if __name__ == "__main__":
    sys.exit(main())
