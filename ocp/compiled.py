"""The per-point derivative functions of :mod:`ocp.pointwise` as compiled C
(``solve(derivatives='pointwise', compiled=True)``), cached on disk.

CasADi generates one straight-line C function per SX function, with one
local variable per work register.  For a residual of 50 000 operations
the Jacobian and Hessian have several 100 000, and a C compiler takes
minutes and gigabytes of memory on one function of that size (gcc 12: 99 s
and 13 GB at -O0 for the squat model's Jacobian).  The source is therefore
rewritten before compiling: the registers become one array and the
statements are split into functions of :data:`STATEMENTS_PER_PART` lines,
which compile quickly, in translation units of :data:`PARTS_PER_FILE`
parts compiled in parallel (one per core).

The library is cached in :func:`default_cache_dir` (or ``cache_dir``),
named by a hash of what determines it: the residual function (CasADi's
serialization), which derivatives, the compiler, its flags and this
module's :data:`FORMAT`.  A second solve of the same model, in any process,
loads it without generating or compiling anything.  Building needs a C
compiler: ``$CC`` or ``gcc``.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile

import casadi as ca
import numpy as np

from .pointwise import PointFunctions, point_functions

#: Statements per generated C function: large enough for the compiler to
#: optimize across, small enough to compile quickly.
STATEMENTS_PER_PART = 2000

#: Parts per translation unit: the units compile in parallel.
PARTS_PER_FILE = 24

#: Version of the generated source's layout (part of the cache key).
FORMAT = 2

_NAMES = ("point_jacobian", "point_hessian")
_REGISTER = re.compile(r"\ba(\d+)\b")
_BODY = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
                   r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n(.*?)^  return 0;\n\}\n",
                   re.MULTILINE | re.DOTALL)


def default_cache_dir() -> str:
    """``$SYMMUSCLE_CACHE_DIR``, else ``$XDG_CACHE_HOME/symmuscle``, else
    ``~/.cache/symmuscle``."""
    if os.environ.get("SYMMUSCLE_CACHE_DIR"):
        return os.environ["SYMMUSCLE_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "symmuscle")


def compiler() -> str:
    """The C compiler: ``$CC`` or ``gcc``; ``RuntimeError`` when there is none."""
    name = os.environ.get("CC", "gcc")
    path = shutil.which(name)
    if path is None:
        raise RuntimeError(f"compiled=True needs a C compiler: {name!r} was not found "
                           "(install gcc or set CC)")
    return path


def _compiler_version(path):
    result = subprocess.run([path, "--version"], capture_output=True, text=True)
    return result.stdout.splitlines()[0] if result.stdout else path


def _split_function(prefix, name, body):
    """One generated SX function body rewritten: registers in an array,
    statements in parts (see the module); returns ``(parts, function)``:
    the parts' C definitions and the function that calls them."""
    lines = body.splitlines()
    declarations = [line for line in lines if line.startswith("  casadi_real a")]
    statements = [line for line in lines if not line.startswith("  casadi_real a")]
    registers = 1 + max((int(index) for line in declarations
                         for index in _REGISTER.findall(line)), default=0)
    for line in statements:
        if not line.rstrip().endswith(";") or re.search(r"\b(iw|w|mem)\b", line):
            raise RuntimeError(f"unexpected generated statement in {name}: {line.strip()!r}")
    parts, calls = [], []
    for start in range(0, len(statements), STATEMENTS_PER_PART):
        chunk = "\n".join(_REGISTER.sub(lambda match: f"a[{int(match.group(1))}]", line)
                          for line in statements[start:start + STATEMENTS_PER_PART])
        part = f"{prefix}_{name}_part{len(parts)}"
        signature = (f"void {part}(const casadi_real** arg, casadi_real** res, "
                     f"casadi_real* restrict a)")
        parts.append((signature, f"{signature} {{\n{chunk}\n}}\n"))
        calls.append(f"  {part}(arg, res, a);")
    calls = "\n".join(calls)
    function = (f"static int {name}(const casadi_real** arg, casadi_real** res, "
                f"casadi_int* iw, casadi_real* w, int mem) {{\n"
                f"  casadi_real* a = (casadi_real*) malloc({registers} * sizeof(casadi_real));\n"
                f"  if (!a) return 1;\n{calls}\n  free(a);\n  return 0;\n}}\n")
    return parts, function


def split_source(source: str, prefix: str = "point",
                 parts_per_file: int = PARTS_PER_FILE) -> tuple[str, list[str]]:
    """CasADi's generated C with every SX function split (see the module):
    ``(main source, [sources of the parts])``, each part source a
    translation unit of its own with the helpers it needs."""
    prelude = source[:source.index("/* Configuration this file was compiled with */")]
    prelude = re.sub(r"^casadi_real (casadi_\w+)\(", r"static casadi_real \1(", prelude,
                     flags=re.MULTILINE)
    parts = []

    def rewrite(match):
        pieces, function = _split_function(prefix, match.group(1), match.group(2))
        parts.extend(pieces)
        return "".join(f"{signature};\n" for signature, _ in pieces) + function

    main = _BODY.sub(rewrite, source)
    if "#include <stdlib.h>" not in main:
        main = "#include <stdlib.h>\n" + main
    files = ["".join(definition for _, definition in parts[k:k + parts_per_file])
             for k in range(0, len(parts), parts_per_file)]
    return main, [prelude + text for text in files]


def _cache_key(residual, hessian, flags, compiler_path):
    digest = hashlib.sha256()
    for part in (residual.serialize(), repr(hessian), repr(tuple(flags)),
                 _compiler_version(compiler_path), ca.__version__, str(FORMAT)):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:24]


def _generate(point, directory, name):
    """Write the split sources of ``point`` in ``directory``; returns their paths."""
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for function in point.functions():
        generator.add(function)
    main, parts = split_source(generator.dump(), name)
    paths = []
    for k, text in enumerate([main, *parts]):
        paths.append(os.path.join(directory, f"{name}_{k}.c"))
        with open(paths[-1], "w") as fh:
            fh.write(text)
    return paths


def _compile(sources, library, flags, compiler_path, jobs=None):
    """Compile ``sources`` (``jobs`` at a time, default: one per core) and
    link them into the shared ``library`` (written atomically)."""
    jobs = jobs or os.cpu_count() or 1
    objects, running, failures = [], [], []

    def finish(process, command):
        _, error = process.communicate()
        if process.returncode != 0:
            failures.append(f"{' '.join(command)}:\n{error[-2000:]}")

    for source in sources:
        objects.append(source[:-2] + ".o")
        command = [compiler_path, "-std=c99", *flags, "-fPIC", "-c", source, "-o", objects[-1]]
        running.append((subprocess.Popen(command, stderr=subprocess.PIPE, text=True), command))
        while len(running) >= jobs:
            finish(*running.pop(0))
    for process, command in running:
        finish(process, command)
    if failures:
        raise RuntimeError("compiling the per-point derivatives failed: " + failures[0])
    temporary = f"{library}.{os.getpid()}.tmp"
    command = [compiler_path, "-shared", *objects, "-o", temporary, "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"linking the per-point derivatives failed ({' '.join(command)}):"
                           f"\n{result.stderr[-2000:]}")
    os.replace(temporary, library)


def _check(compiled, reference):
    """The compiled functions agree with the virtual machine at a random point."""
    rng = np.random.default_rng(0)
    for mine, theirs in zip(compiled.functions(), reference.functions()):
        args = [rng.uniform(0.2, 0.8, theirs.sparsity_in(i).nnz()) for i in range(theirs.n_in())]
        a, b = np.asarray(mine(*args)), np.asarray(theirs(*args))
        if not np.allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True):
            raise RuntimeError(f"the compiled {theirs.name()} differs from CasADi's "
                               f"(largest difference {np.nanmax(np.abs(a - b)):.3g})")


def compiled_point_functions(residual: ca.Function, hessian: bool = True,
                             flags: tuple = ("-O1",), cache_dir: str | None = None
                             ) -> PointFunctions:
    """:func:`~ocp.pointwise.point_functions` of ``residual`` loaded from
    a compiled library: from the cache when it holds one for the same
    residual, derivatives, compiler and ``flags``; else generated,
    compiled, checked against CasADi's evaluation at a random point and
    stored there."""
    compiler_path = compiler()
    directory = os.path.abspath(cache_dir or default_cache_dir())
    os.makedirs(directory, exist_ok=True)
    name = f"point_derivatives_{_cache_key(residual, hessian, flags, compiler_path)}"
    library = os.path.join(directory, f"lib{name}.so")
    reference = None
    if not os.path.isfile(library):
        reference = point_functions(residual, hessian)
        with tempfile.TemporaryDirectory(dir=directory) as scratch:
            _compile(_generate(reference, scratch, name), library, flags, compiler_path)
    loaded = [ca.external(function, library) for function in _NAMES[:1 + hessian]]
    compiled = PointFunctions(*loaded)
    if reference is not None:
        try:
            _check(compiled, reference)
        except RuntimeError:
            os.remove(library)                 # never load a wrong library again
            raise
    return compiled
