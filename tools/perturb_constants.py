"""Which tests notice a small change of a law's constant?

For every numeric literal of each curve module (knot tables, curve constants,
default parameters, the numbers inside the formulas), this script writes a
copy of the package in which that one literal is multiplied by 1 + 1e-5,
runs the module's targeted tests against the copy (``pytest -x``) and reports
whether some test failed ("caught") or all passed ("SURVIVED").  Zero
literals have no relative perturbation and are listed as skipped; so are
literals that are indices or sizes rather than constants of a law.

Run from the repository root (about 10 minutes for all modules)::

    python tools/perturb_constants.py                     # every module
    python tools/perturb_constants.py curves/thelen2003.py --jobs 2
    python tools/perturb_constants.py --json perturbations.json

A perturbed copy that cannot even run its tests (pytest exit status other
than 0 or 1, e.g. an import error) is reported as ERROR, not as caught.
Exit status 1 if any perturbation survived or errored.
"""

from __future__ import annotations

import argparse
import ast
import concurrent.futures
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RELATIVE = 1e-5

#: Module (relative to symmuscle/) -> the tests that must notice its constants,
#: fastest first (pytest stops at the first failure).
TARGETS = {
    "curves/hermite.py": ["tests/test_perturbation.py", "tests/test_curves.py",
                          "tests/test_equilibrium_demo.py::test_table_of_forces"],
    "curves/millard2012.py": ["tests/test_perturbation.py", "tests/test_curves.py",
                              "tests/test_equilibrium_demo.py::test_table_of_forces",
                              "tests/test_verification.py"],
    "curves/thelen2003.py": ["tests/test_perturbation.py", "tests/test_curves.py",
                             "tests/test_verification.py::"
                             "test_thelen_static_equilibria_match_opensim_to_the_readme_figure"],
    "curves/degroote2016.py": ["tests/test_degroote2016.py"],
    "curves/blemker.py": ["tests/test_perturbation.py", "tests/test_curves.py",
                          "tests/test_materials.py"],
    "activation.py": ["tests/test_degroote2016.py", "tests/test_model_internal_states.py"],
}


@dataclass
class Perturbation:
    module: str
    line: int
    column: int
    text: str            # the literal as written
    context: str         # the source line, stripped
    outcome: str = ""    # "caught", "SURVIVED" or "skipped: ..."
    failing_test: str = ""


def _parents(tree):
    parents = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            parents[child] = node
    return parents


def _skip_reason(node, parents):
    """Why a numeric literal is not a constant of a law, or ''."""
    if node.value == 0:
        return "zero"
    child, parent = node, parents.get(node)
    while isinstance(parent, ast.UnaryOp):          # -1 in knots[-1]
        child, parent = parent, parents.get(parent)
    if isinstance(parent, ast.Subscript) and parent.slice is child or \
            isinstance(parent, ast.Slice):
        return "index"
    if isinstance(parent, ast.Compare) and any(
            isinstance(side, ast.Call) and getattr(side.func, "id", "") == "len"
            for side in [parent.left, *parent.comparators]):
        return "size check"
    if isinstance(parent, ast.Call) and getattr(parent.func, "id", "") in ("range", "len"):
        return "size"
    return ""


def literals(module: str) -> list[tuple[Perturbation, ast.Constant, str]]:
    """Every int/float literal of ``module`` with the reason to skip it ('' if none)."""
    path = ROOT / "symmuscle" / module
    source = path.read_text()
    lines = source.splitlines()
    tree = ast.parse(source)
    parents = _parents(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            if node.lineno != node.end_lineno:
                continue
            line = lines[node.lineno - 1]
            text = line[node.col_offset:node.end_col_offset]
            found.append((Perturbation(module, node.lineno, node.col_offset, text,
                                       line.strip()), node, _skip_reason(node, parents)))
    return sorted(found, key=lambda item: (item[0].line, item[0].column))


def perturbed_source(module: str, node: ast.Constant) -> str:
    lines = (ROOT / "symmuscle" / module).read_text().splitlines(keepends=True)
    line = lines[node.lineno - 1]
    value = float(node.value) * (1 + RELATIVE)
    lines[node.lineno - 1] = line[:node.col_offset] + repr(value) + line[node.end_col_offset:]
    return "".join(lines)


def _copy_project(directory: Path):
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for package in ("symmuscle", "ocp", "tests"):
        shutil.copytree(ROOT / package, directory / package, ignore=ignore)
    shutil.copy(ROOT / "pyproject.toml", directory / "pyproject.toml")


def run_one(perturbation: Perturbation, source: str, timeout: float) -> Perturbation:
    with tempfile.TemporaryDirectory(prefix="perturb_") as scratch:
        directory = Path(scratch)
        _copy_project(directory)
        (directory / "symmuscle" / perturbation.module).write_text(source)
        environment = {**os.environ, "CI": "true", "PYTHONDONTWRITEBYTECODE": "1"}
        command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                   "-k", "not perturbation_tool",      # the tool's own test reads the sources
                   *TARGETS[perturbation.module]]
        try:
            result = subprocess.run(command, cwd=directory, env=environment,
                                    capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            perturbation.outcome = "caught"
            perturbation.failing_test = f"timeout after {timeout:.0f} s"
            return perturbation
    if result.returncode == 0:
        perturbation.outcome = "SURVIVED"
    elif result.returncode != 1:      # not a test failure: the copy did not even run
        perturbation.outcome = "ERROR"
        perturbation.failing_test = f"pytest exit status {result.returncode}: " + \
            " ".join(result.stdout.strip().splitlines()[-1:])
    else:
        perturbation.outcome = "caught"
        failed = [line.split(" ", 1)[1].split(" - ")[0] for line in result.stdout.splitlines()
                  if line.startswith(("FAILED ", "ERROR "))]
        perturbation.failing_test = failed[0] if failed else f"exit status {result.returncode}"
    return perturbation


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", default=list(TARGETS),
                        help=f"modules relative to symmuscle/ (default: {', '.join(TARGETS)})")
    parser.add_argument("--jobs", type=int, default=1, help="parallel pytest runs")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per run")
    parser.add_argument("--json", help="write the table as JSON to this file")
    args = parser.parse_args(argv)
    unknown = [m for m in args.modules if m not in TARGETS]
    if unknown:
        parser.error(f"unknown module(s) {unknown}; known: {list(TARGETS)}")
    jobs, results = [], []
    for module in args.modules:
        for perturbation, node, reason in literals(module):
            if reason:
                perturbation.outcome = f"skipped: {reason}"
                results.append(perturbation)
            else:
                jobs.append((perturbation, perturbed_source(module, node)))
    print(f"{len(jobs)} perturbations to run, {len(results)} literals skipped", flush=True)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(run_one, p, source, args.timeout) for p, source in jobs]
        for future in concurrent.futures.as_completed(futures):
            p = future.result()
            results.append(p)
            print(f"{p.outcome:8s} {p.module}:{p.line}:{p.column} {p.text:>22s}  "
                  f"{p.failing_test}", flush=True)
    results.sort(key=lambda p: (p.module, p.line, p.column))
    survivors = [p for p in results if p.outcome in ("SURVIVED", "ERROR")]
    print("\nmodule                    constants  caught  survived  errors  skipped")
    for module in args.modules:
        rows = [p for p in results if p.module == module]
        count = lambda outcome: sum(p.outcome.startswith(outcome) for p in rows)
        print(f"{module:25s} {len(rows):9d} {count('caught'):7d} {count('SURVIVED'):9d} "
              f"{count('ERROR'):7d} {count('skipped'):8d}")
    for p in survivors:
        print(f"{p.outcome.lower()}: {p.module}:{p.line} {p.text} in `{p.context}` "
              f"{p.failing_test}")
    if args.json:
        Path(args.json).write_text(json.dumps([asdict(p) for p in results], indent=1) + "\n")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
