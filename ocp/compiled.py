"""The per-point derivative functions of :mod:`ocp.pointwise` as compiled C
(``solve(derivatives='pointwise', compiled=True)``), cached on disk.

The generation, splitting, parallel compilation and cache are
:mod:`symmuscle.compiled`'s (shared with the simulator): the library is
named by a hash of the residual function (CasADi's serialization), which
derivatives, the compiler, its flags and the source layout's version.  A
second solve of the same model, in any process, loads it without
generating or compiling anything.  Building needs a C compiler: ``$CC`` or
``gcc``.
"""

from __future__ import annotations

import casadi as ca

from symmuscle.compiled import (FORMAT, PARTS_PER_FILE, STATEMENTS_PER_PART,  # noqa: F401
                                compiled_functions, compiler, default_cache_dir, split_source)

from .pointwise import PointFunctions, point_functions


def compiled_point_functions(residual: ca.Function, hessian: bool = True,
                             flags: tuple = ("-O1",), cache_dir: str | None = None
                             ) -> PointFunctions:
    """:func:`~ocp.pointwise.point_functions` of ``residual`` loaded from
    a compiled library: from the cache when it holds one for the same
    residual, derivatives, compiler and ``flags``; else generated,
    compiled, checked against CasADi's evaluation at a random point and
    stored there."""
    names = ("point_jacobian", "point_hessian")[:1 + hessian]
    loaded = compiled_functions(names, lambda: point_functions(residual, hessian).functions(),
                                f"point derivatives (hessian {hessian!r}) of "
                                f"{residual.serialize()}", flags, cache_dir,
                                prefix="point_derivatives")
    return PointFunctions(*loaded)
