"""Count the public functions of a package that are fully annotated and documented.

Public: module-level functions and methods of public classes whose names do
not start with ``_`` (in modules of any name).  Fully annotated: every
parameter except ``self``/``cls`` and the return value carry an annotation.
Documented: the function has a docstring (an override without one inherits
its base's, so the documented count is a lower bound).

Usage: ``python tools/annotation_count.py [ROOT ...]`` (default: symmuscle);
prints ``annotated of public`` (and ``documented``) per package directory and
in total, and with ``--missing`` the functions that are not fully annotated.
"""

from __future__ import annotations

import argparse
import ast
from collections import defaultdict
from pathlib import Path


def _fully_annotated(node: ast.FunctionDef | ast.AsyncFunctionDef, is_method: bool) -> bool:
    args = node.args
    parameters = args.posonlyargs + args.args + args.kwonlyargs
    if is_method and parameters and parameters[0].arg in ("self", "cls") \
            and not any(isinstance(d, ast.Name) and d.id == "staticmethod"
                        for d in node.decorator_list):
        parameters = parameters[1:]
    parameters += [a for a in (args.vararg, args.kwarg) if a is not None]
    return node.returns is not None and all(p.annotation is not None for p in parameters)


def public_functions(path: Path):
    """``(qualified name, fully annotated, has a docstring)`` of the public
    functions of a module."""
    tree = ast.parse(path.read_text(), filename=str(path))
    functions = (ast.FunctionDef, ast.AsyncFunctionDef)
    for node in tree.body:
        if isinstance(node, functions) and not node.name.startswith("_"):
            yield node.name, _fully_annotated(node, False), ast.get_docstring(node) is not None
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, functions) and not item.name.startswith("_"):
                    yield (f"{node.name}.{item.name}", _fully_annotated(item, True),
                           ast.get_docstring(item) is not None)


def count(roots: list[Path]) -> dict[str, list]:
    """``package -> [(module, name, annotated, documented), ...]`` (a package
    per directory)."""
    found = defaultdict(list)
    for root in roots:
        for path in sorted(root.rglob("*.py")):
            package = str(path.parent) if path.parent != root else f"{root}/*.py"
            for name, annotated, documented in public_functions(path):
                found[package].append((path.name, name, annotated, documented))
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("roots", nargs="*", default=["symmuscle"])
    parser.add_argument("--missing", action="store_true",
                        help="list the functions that are not fully annotated")
    args = parser.parse_args(argv)
    found = count([Path(r) for r in args.roots])
    total = done = described = 0
    for package, rows in sorted(found.items()):
        annotated = sum(a for _, _, a, _ in rows)
        documented = sum(d for _, _, _, d in rows)
        total, done, described = total + len(rows), done + annotated, described + documented
        print(f"{package:32s} {annotated:4d} of {len(rows):4d} annotated, "
              f"{documented:4d} documented")
        if args.missing:
            for module, name, a, d in rows:
                if not (a and d):
                    print(f"    {module}: {name}" + ("" if a else " (annotations)")
                          + ("" if d else " (docstring)"))
    print(f"{'total':32s} {done:4d} of {total:4d} annotated, {described:4d} documented")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
