"""Threads of the BLAS that Ipopt's linear solver uses.

CasADi's wheels bundle an OpenBLAS (``libcasadi-tp-openblas``) that Ipopt's
MUMPS calls for its dense kernels.  By default it starts a thread per core,
and between calls those threads spin: on the squat-to-stand problem they
kept a second core busy in system time (1.7-2.2 s of a 4-5 s solve) and took
it from the threads that evaluate the per-point derivatives
(``solve(threads=2)``).  The fronts MUMPS factorizes in these problems are
small, so one BLAS thread costs it nothing measurable.

:func:`ensure_default_threads` sets that BLAS to one thread the first time
:mod:`ocp` builds an Ipopt solver, unless one of the variables OpenBLAS
reads (:data:`THREAD_VARIABLES`) is set in the environment or
:func:`set_threads` was called: both are the user's choice and are kept.  Where the library is not found (another CasADi
build), nothing is changed.
"""

from __future__ import annotations

import ctypes
import glob
import os

#: The bundled library's file names, the one the solvers link first (wheels
#: hold copies, not links, under each name: a copy loaded under another name
#: would be a second, separate library).
_LIBRARY_PATTERNS = ("libcasadi-tp-openblas.so.[0-9]", "libcasadi-tp-openblas.so*",
                     "libcasadi-tp-openblas*.dylib", "libcasadi-tp-openblas*.dll")

#: The environment variables OpenBLAS takes its thread count from.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")

#: The default thread count :func:`ensure_default_threads` applies.
DEFAULT_THREADS = 1

_state = {"library": None, "searched": False, "chosen": False}


def _loaded_copies() -> list[str]:
    """Paths of the bundled BLAS already mapped into this process (Linux)."""
    try:
        with open("/proc/self/maps") as maps:
            paths = [line.split()[-1] for line in maps if "libcasadi-tp-openblas" in line]
    except OSError:
        return []
    return sorted(set(p for p in paths if os.path.isfile(p)))


def _candidates() -> list[str]:
    import casadi

    folder = os.path.dirname(casadi.__file__)
    paths = _loaded_copies()
    for pattern in _LIBRARY_PATTERNS:
        paths += [p for p in sorted(glob.glob(os.path.join(folder, pattern))) if p not in paths]
    return paths


def bundled_blas() -> ctypes.CDLL | None:
    """CasADi's bundled OpenBLAS, the copy Ipopt's MUMPS uses, as a ``ctypes``
    library, or ``None``."""
    if not _state["searched"]:
        _state["searched"] = True
        for path in _candidates():
            try:
                library = ctypes.CDLL(path)
                library.openblas_set_num_threads.argtypes = [ctypes.c_int]
                library.openblas_get_num_threads.restype = ctypes.c_int
            except (OSError, AttributeError):
                continue
            _state["library"] = library
            break
    return _state["library"]


def threads() -> int | None:
    """The bundled BLAS's thread count (``None`` without the library)."""
    library = bundled_blas()
    return None if library is None else int(library.openblas_get_num_threads())


def set_threads(count: int) -> bool:
    """Let the bundled BLAS use ``count`` threads (an integer >= 1) from now
    on in this process; ``False`` if there is no such library."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an integer in [1, inf), got {count!r}")
    _state["chosen"] = True
    library = bundled_blas()
    if library is None:
        return False
    library.openblas_set_num_threads(count)
    return True


def ensure_default_threads() -> None:
    """Apply :data:`DEFAULT_THREADS` once, unless the user chose (module)."""
    if _state["chosen"] or any(name in os.environ for name in THREAD_VARIABLES):
        return
    set_threads(DEFAULT_THREADS)
