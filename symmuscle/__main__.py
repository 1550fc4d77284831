"""Command line: ``python -m symmuscle COMMAND ...``.

Commands are registered in :data:`COMMANDS` as ``name -> (help, add_arguments, run)``.
"""

from __future__ import annotations

import argparse
import sys


def _add_curves_arguments(parser):
    parser.add_argument("--out", default="curves", help="output directory for the PNG files")


def _run_curves(args):
    from .plots import write_curve_figures

    for path in write_curve_figures(args.out):
        print(f"wrote {path}")
    return 0


COMMANDS = {
    "curves": ("plot every material's curves (manual Figures 4.5, 4.6, 4.9-4.12) to PNG",
               _add_curves_arguments, _run_curves),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="symmuscle", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add_arguments, _) in COMMANDS.items():
        add_arguments(sub.add_parser(name, help=help_text))
    args = parser.parse_args(argv)
    return COMMANDS[args.command][2](args)


if __name__ == "__main__":
    sys.exit(main())
