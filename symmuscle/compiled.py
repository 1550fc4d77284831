"""CasADi functions as compiled C, cached on disk: the machinery shared by
the simulator (``Simulator(..., compiled=True)``) and the optimal control
problems' per-point derivatives (:mod:`ocp.compiled`).

CasADi generates one straight-line C function per SX function, with one
local variable per work register.  For a residual of 50 000 operations
the Jacobian and Hessian have several 100 000, and a C compiler takes
minutes and gigabytes of memory on one function of that size (gcc 12: 99 s
and 13 GB at -O0 for the squat model's Jacobian).  The source is therefore
rewritten before compiling: the registers of every SX function become one
array and its statements are split into functions of
:data:`STATEMENTS_PER_PART` lines, which compile quickly, in translation
units of :data:`PARTS_PER_FILE` parts compiled in parallel (one per core).
SX functions that call other functions (call nodes, e.g. a wrap surface's
solve) are split the same way, the calls kept inside the parts; functions
with other local variables (MX functions, solvers) are left as generated.

:func:`compiled_functions` loads the functions from a library in
:func:`default_cache_dir` (or ``cache_dir``), named by a hash of what
determines it: the functions (CasADi's serialization), the caller's key,
the compiler, its flags and this module's :data:`FORMAT`.  A second call
with the same functions, in any process, loads the library without
generating or compiling anything.  Building needs a C compiler: ``$CC`` or
``gcc``.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Sequence

import casadi as ca
import numpy as np

#: Statements per generated C function: large enough for the compiler to
#: optimize across, small enough to compile quickly.
STATEMENTS_PER_PART = 2000

#: Parts per translation unit: the units compile in parallel.
PARTS_PER_FILE = 24

#: Version of the generated source's layout (part of the cache key).
FORMAT = 3

_SIGNATURE = ("const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, "
              "int mem")
_REGISTER = re.compile(r"\ba(\d+)\b")
_BODY_NAME = re.compile(r"^static int (casadi_f\d+)\(", re.MULTILINE)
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


def _splittable(lines):
    """Whether a generated body is straight-line code: every line a one-line
    statement, the only local variables its registers (a part gets the
    function's ``arg``, ``res``, ``iw`` and ``w``, not ``mem``)."""
    for line in lines:
        if line.startswith("  casadi_real a"):
            continue
        stripped = line.strip()
        if not stripped.endswith(";") or re.search(r"\bmem\b", stripped) \
                or re.match(r"(const|casadi_\w+|int|double|struct)\b", stripped):
            return False
    return True


def _split_function(prefix, name, body):
    """One generated SX function body rewritten: registers in an array,
    statements in parts (see the module); returns ``(parts, function)``:
    the parts' C definitions and the function that calls them, or ``None``
    for a body that is not straight-line code."""
    lines = body.splitlines()
    if not _splittable(lines):
        return None
    declarations = [line for line in lines if line.startswith("  casadi_real a")]
    statements = [line for line in lines if not line.startswith("  casadi_real a")]
    registers = 1 + max((int(index) for line in declarations
                         for index in _REGISTER.findall(line)), default=0)
    # parts of a body that calls other generated functions (call nodes) pass
    # on the work arrays and their failures
    calling = any(re.search(r"\b(iw|w)\b", line) for line in statements)
    parts, calls = [], []
    for start in range(0, len(statements), STATEMENTS_PER_PART):
        chunk = "\n".join(_REGISTER.sub(lambda match: f"a[{int(match.group(1))}]", line)
                          for line in statements[start:start + STATEMENTS_PER_PART])
        part = f"{prefix}_{name}_part{len(parts)}"
        if calling:
            signature = (f"int {part}(const casadi_real** arg, casadi_real** res, "
                         f"casadi_int* iw, casadi_real* w, casadi_real* restrict a)")
            parts.append((signature, f"{signature} {{\n{chunk}\n  return 0;\n}}\n"))
            calls.append(f"  if ({part}(arg, res, iw, w, a)) {{ free(a); return 1; }}")
        else:
            signature = (f"void {part}(const casadi_real** arg, casadi_real** res, "
                         f"casadi_real* restrict a)")
            parts.append((signature, f"{signature} {{\n{chunk}\n}}\n"))
            calls.append(f"  {part}(arg, res, a);")
    calls = "\n".join(calls)
    function = (f"int {name}({_SIGNATURE}) {{\n"
                f"  casadi_real* a = (casadi_real*) malloc({registers} * sizeof(casadi_real));\n"
                f"  if (!a) return 1;\n{calls}\n  free(a);\n  return 0;\n}}\n")
    return parts, function


def split_source(source: str, prefix: str = "point",
                 parts_per_file: int = PARTS_PER_FILE) -> tuple[str, list[str]]:
    """CasADi's generated C with every straight-line SX function split (see
    the module): ``(main source, [sources of the parts])``, each part source
    a translation unit of its own with the helpers and the declarations of
    the generated functions it needs."""
    prelude = source[:source.index("/* Configuration this file was compiled with */")]
    prelude = re.sub(r"^(casadi_real|casadi_int|void|int) (casadi_\w+)\(", r"static \1 \2(",
                     prelude, flags=re.MULTILINE)
    functions = sorted(set(_BODY_NAME.findall(source)))
    declarations = "".join(f"int {name}({_SIGNATURE});\n" for name in functions)
    parts = []

    def rewrite(match):
        split = _split_function(prefix, match.group(1), match.group(2))
        if split is None:                      # left as generated, callable from the parts
            return match.group(0)[len("static "):]
        pieces, function = split
        parts.extend(pieces)
        return "".join(f"{signature};\n" for signature, _ in pieces) + function

    main = _BODY.sub(rewrite, source)
    main = re.sub(r"^static int (casadi_f\d+)\(", r"int \1(", main, flags=re.MULTILINE)
    if "#include <stdlib.h>" not in main:
        main = "#include <stdlib.h>\n" + main
    files = ["".join(definition for _, definition in parts[k:k + parts_per_file])
             for k in range(0, len(parts), parts_per_file)]
    return main, [prelude + declarations + text for text in files]



def cache_key(key: str, flags: Sequence[str], compiler_path: str) -> str:
    """The hash naming a library: the caller's ``key`` (what determines the
    functions, e.g. their serialization), the compiler and ``flags``,
    CasADi's version and :data:`FORMAT`."""
    digest = hashlib.sha256()
    for part in (key, repr(tuple(flags)), _compiler_version(compiler_path), ca.__version__,
                 str(FORMAT)):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:24]


def generate_sources(functions: Sequence[ca.Function], directory: str, name: str) -> list[str]:
    """Write the split sources of ``functions`` in ``directory``; returns their paths."""
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for function in functions:
        generator.add(function)
    main, parts = split_source(generator.dump(), name)
    paths = []
    for k, text in enumerate([main, *parts]):
        paths.append(os.path.join(directory, f"{name}_{k}.c"))
        with open(paths[-1], "w") as fh:
            fh.write(text)
    return paths


def compile_library(sources: Sequence[str], library: str, flags: Sequence[str],
                    compiler_path: str, jobs: int | None = None, what: str = "functions"
                    ) -> None:
    """Compile ``sources`` (``jobs`` at a time, default: one per core) and
    link them into the shared ``library`` (written atomically); ``what``
    names them in errors."""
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
        raise RuntimeError(f"compiling the {what} failed: " + failures[0])
    temporary = f"{library}.{os.getpid()}.tmp"
    command = [compiler_path, "-shared", *objects, "-o", temporary, "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"linking the {what} failed ({' '.join(command)}):"
                           f"\n{result.stderr[-2000:]}")
    os.replace(temporary, library)


def check_against(compiled: Sequence[ca.Function], reference: Sequence[ca.Function],
                  points: Sequence[Sequence] | None = None) -> None:
    """The compiled functions agree with CasADi's evaluation of ``reference``
    at ``points`` (one input list per function), by default at a random
    point (inputs uniform in [0.2, 0.8]); ``RuntimeError`` if not."""
    rng = np.random.default_rng(0)
    for k, (mine, theirs) in enumerate(zip(compiled, reference)):
        args = points[k] if points is not None else [
            rng.uniform(0.2, 0.8, theirs.sparsity_in(i).nnz()) for i in range(theirs.n_in())]
        for a, b in zip(_outputs(mine(*args)), _outputs(theirs(*args))):
            if not np.allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True):
                raise RuntimeError(f"the compiled {theirs.name()} differs from CasADi's "
                                   f"(largest difference {np.nanmax(np.abs(a - b)):.3g})")


def _outputs(values):
    values = values if isinstance(values, (list, tuple)) else [values]
    return [np.asarray(ca.DM(value).nonzeros()) for value in values]


def compiled_functions(names: Sequence[str], build: Callable[[], Sequence[ca.Function]],
                       key: str, flags: Sequence[str] = ("-O1",), cache_dir: str | None = None,
                       prefix: str = "functions",
                       check_points: Sequence[Sequence] | None = None) -> list[ca.Function]:
    """The functions ``names`` loaded from a compiled library: from the cache
    when it holds one for the same ``key`` (a string that determines the
    functions), compiler and ``flags``; else ``build()`` makes them, and they
    are generated, compiled, checked against CasADi's evaluation (at
    ``check_points``, one input list per function, default a random point)
    and stored there as ``lib{prefix}_{hash}.so``.  A library that fails the
    check is removed, and ``RuntimeError`` raised."""
    compiler_path = compiler()
    directory = os.path.abspath(cache_dir or default_cache_dir())
    os.makedirs(directory, exist_ok=True)
    name = f"{prefix}_{cache_key(key, flags, compiler_path)}"
    library = os.path.join(directory, f"lib{name}.so")
    reference = None
    if not os.path.isfile(library):
        reference = list(build())
        with tempfile.TemporaryDirectory(dir=directory) as scratch:
            compile_library(generate_sources(reference, scratch, name), library, flags,
                            compiler_path, what=prefix.replace("_", " "))
    loaded = [ca.external(function, library) for function in names]
    if reference is not None:
        try:
            check_against(loaded, reference, check_points)
        except RuntimeError:
            os.remove(library)                 # never load a wrong library again
            raise
    return loaded
