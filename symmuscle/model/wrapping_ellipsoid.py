"""Wrapping over an ellipsoid: :class:`RigidEllipsoid` (OpenSim's WrapEllipsoid,
ArtiSynth's RigidEllipsoid as a wrappable).

There is no closed form for the shortest path over an ellipsoid, so it is found
by a smooth, fixed-length Newton solve that stays one CasADi expression:

* Scaling by the semi-axes maps the ellipsoid onto the unit sphere; there the
  sphere's closed form (:class:`~symmuscle.model.wrapping.GreatCircleWrap`)
  decides whether the segment wraps (exactly: a segment crosses the ellipsoid iff
  its image crosses the sphere), which way round (the quadrant rule of the sphere,
  unchanged by the scaling) and gives the starting path: a great-circle arc in the
  plane spanned by ``e1``, ``e2`` with normal ``n``.
* The surface part of the path is the curve
  ``x(s) = D u(s) / |u(s)|``, ``u = cos psi(s) e1 + sin psi(s) e2 + w(s) n``,
  ``s`` in [0, 1], with ``psi`` linear between the tangent-point angles
  ``psi1``, ``psi2`` and the out-of-plane offset
  ``w(s) = w0 (1 - s) + w1 s + sum_k c_k sin(k pi s)`` (``modes`` terms).  The
  length ``|p1 - x(0)| + integral |x'(s)| ds + |x(1) - p2|`` (Gauss-Legendre,
  ``nodes`` points) is minimised over (psi1, psi2, w0, w1, c_1..c_modes) by
  ``iterations`` Newton steps, each the better of a full and a half step.

On a sphere the solve starts at the optimum and returns the closed form.  The
default truncation agrees with a much finer solve to 1e-9 m in the tests.  The
solve (about 4.5e5 SX nodes) is one never-inlined CasADi function per surface
(:meth:`RigidEllipsoid.wrap_function`), so a path holds one call node per
segment it tries on the surface: OpenSim's arm26 TRIlong (a cylinder, this
ellipsoid and another cylinder on one segment, 13 Gauss-Seidel sweeps) has
4e4 nodes instead of 2.5e7, and the whole arm26 model's DAE builds in about
15 s.  The result is a *local* shortest path, the one reached from the
scaled great circle: with the end points nearly opposite each other seen from
the centre, a shorter route round another side may exist (4.2 mm shorter in one
of OpenSim's reference poses).

Differences from OpenSim 4.6, whose ellipsoid wrap is a planar cut through a
heuristic surface point with a polyline of 1 mm chords (not reproducible to
better than about a millimetre without porting its iterations): the wrap status
agrees on all reference poses, and where both take the same route our length is
the shorter (by up to 0.4 mm).  The quadrant follows the sphere's rule in the
scaled space, whereas OpenSim's ellipsoid only moves its heuristic surface point
to the active side, so with a quadrant the two can pass on different sides.
OpenSim 4.6 returned NaN for one reference pose.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from ..evaluation import Symbolic
from .wrapping import GreatCircleWrap, SegmentWrap, WrapSurface, safe_norm


@functools.lru_cache(maxsize=None)
def _curve_functions(modes: int, nodes: int):
    """(length, (length, Newton step), point) of the path over the curve as CasADi
    functions of (v, p1, p2, e1, e2, n, D)."""
    v = ca.SX.sym("v", 4 + modes)
    p1, p2, e1, e2, n, D = (ca.SX.sym(name, 3) for name in ("p1", "p2", "e1", "e2", "n", "D"))
    s = ca.SX.sym("s")
    psi = v[0] + (v[1] - v[0]) * s
    # w as a Chebyshev series in t = 2 s - 1 (spectral convergence for smooth w)
    t = 2 * s - 1
    previous, current = 1, t
    w = v[2] + v[3] * t
    for k in range(modes):
        previous, current = current, 2 * t * current - previous
        w += v[4 + k] * current
    u = ca.cos(psi) * e1 + ca.sin(psi) * e2 + w * n
    x = D * u / ca.norm_2(u)
    speed = safe_norm(ca.jacobian(x, s))
    point = ca.Function("point", [v, s, e1, e2, n, D], [x, speed])
    s_nodes, weights = np.polynomial.legendre.leggauss(nodes)
    length = safe_norm(p1 - point(v, 0, e1, e2, n, D)[0]) + \
        safe_norm(point(v, 1, e1, e2, n, D)[0] - p2)
    for node, weight in zip((s_nodes + 1) / 2, weights / 2):
        length += weight * point(v, node, e1, e2, n, D)[1]
    inputs = [v, p1, p2, e1, e2, n, D]
    hessian, gradient = ca.hessian(length, v)
    step = -ca.solve(hessian + 1e-12 * ca.DM.eye(v.numel()), gradient)
    return (ca.Function("length", inputs, [length]),
            ca.Function("newton", inputs, [length, step]),
            point)


class RigidEllipsoid(WrapSurface):
    """An ellipsoid with semi-axes ``dimensions`` = (a, b, c) along the x, y, z axes of
    its frame, centred at its origin.

    ``RigidEllipsoid(name, dimensions, frame=None, translation=..., xyz_body_rotation=...,
    quadrant="all")``.  ``modes``, ``nodes`` and ``iterations`` set the solve (see the
    module docstring).
    """

    modes = 6
    nodes = 16
    iterations = 6

    def __init__(self, name, dimensions, frame=None, translation=(0.0, 0.0, 0.0),
                 xyz_body_rotation=(0.0, 0.0, 0.0), quadrant="all", rotation=None):
        try:
            dims = np.asarray(dimensions, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise ValueError(f"RigidEllipsoid.dimensions must be 3 numbers, got "
                             f"{dimensions!r}") from None
        if not np.all(np.isfinite(dims)) or np.any(dims <= 0):
            raise ValueError(f"RigidEllipsoid.dimensions must be in (0, inf), got "
                             f"{dims.tolist()}")
        super().__init__(name, float(np.min(dims)), frame, translation, xyz_body_rotation,
                         quadrant, rotation)
        self.dimensions = dims

    def wrap_local(self, p1: Symbolic, p2: Symbolic) -> SegmentWrap:
        """The wrap of the segment p1 -> p2 (surface frame), as one call of
        :meth:`wrap_function` (a single node in the path's expression)."""
        return SegmentWrap(*self.wrap_function()(p1, p2))

    def wrap_function(self) -> ca.Function:
        """``wrap(p1, p2) -> (straight, wrapped, mandatory, forced, r1, r2, arc)``
        (see :class:`~symmuscle.model.wrapping.SegmentWrap`), built once per
        surface and solve setting.  It is never inlined: a path that meets the
        surface several times (candidate segments, the Gauss-Seidel sweeps of
        several surfaces on one segment) holds one call node per meeting
        instead of a copy of the solve (about 4.5e5 nodes each), and its
        derivatives are calls of the function's derivatives."""
        key = (tuple(self.dimensions), self.quadrant, self.modes, self.nodes, self.iterations)
        if getattr(self, "_wrap_key", None) != key:
            p1, p2 = ca.SX.sym("p1", 3), ca.SX.sym("p2", 3)
            r = self._solve(p1, p2)
            name = "ellipsoid_wrap_" + "".join(ch if ch.isalnum() else "_" for ch in self.name)
            self._wrap = ca.Function(
                name, [p1, p2], [r.straight, r.wrapped, r.mandatory, r.forced, r.r1, r.r2, r.arc],
                ["p1", "p2"], ["straight", "wrapped", "mandatory", "forced", "r1", "r2", "arc"],
                {"never_inline": True})
            self._wrap_key = key
        return self._wrap

    def _solve(self, p1, p2) -> SegmentWrap:
        D = ca.DM(self.dimensions)
        # on the unit sphere of the scaled points: status, side and the starting path
        sphere = GreatCircleWrap(self, p1 / D, p2 / D, 1.0)
        wraps = ca.logic_or(sphere.mandatory, sphere.forced)
        # where it does not wrap, solve a stand-in problem (finite everywhere): in the
        # scaled space, end points at distance 2 in the xy plane, 2.8 rad apart
        tangent = math.acos(0.5)
        e1 = ca.if_else(wraps, sphere.e1, ca.DM([1, 0, 0]))
        e2 = ca.if_else(wraps, sphere.e2, ca.DM([0, 1, 0]))
        psi1 = ca.if_else(wraps, sphere.psi1, tangent)
        psi2 = ca.if_else(wraps, sphere.psi2, 2.8 - tangent)
        q1 = ca.if_else(wraps, p1, D * ca.DM([2, 0, 0]))
        q2 = ca.if_else(wraps, p2, D * ca.DM([2 * math.cos(2.8), 2 * math.sin(2.8), 0]))
        n = ca.cross(e1, e2)
        length_of, newton, point = _curve_functions(self.modes, self.nodes)
        v = ca.vertcat(psi1, psi2, type(psi1).zeros(2 + self.modes))
        for _ in range(self.iterations):
            length, step = newton(v, q1, q2, e1, e2, n, D)
            full = v + step
            half = v + 0.5 * step
            l_full, l_half = length_of(full, q1, q2, e1, e2, n, D), \
                length_of(half, q1, q2, e1, e2, n, D)
            best = ca.if_else(l_full <= l_half, full, half)
            v = ca.if_else(ca.fmin(l_full, l_half) < length, best, v)
        solved = length_of(v, q1, q2, e1, e2, n, D)
        r1, r2 = point(v, 0, e1, e2, n, D)[0], point(v, 1, e1, e2, n, D)[0]
        arc = solved - safe_norm(q1 - r1) - safe_norm(r2 - q2)
        straight = safe_norm(p2 - p1)
        return SegmentWrap(straight, ca.if_else(wraps, solved, straight),
                           sphere.mandatory, sphere.forced, r1, r2, arc)

    def __repr__(self):
        return f"RigidEllipsoid({self.name!r}, dimensions={self.dimensions.tolist()})"
