"""Wrapping over an ellipsoid: :class:`RigidEllipsoid` (OpenSim's WrapEllipsoid,
ArtiSynth's RigidEllipsoid as a wrappable).

There is no closed form for the shortest path over an ellipsoid; it is found as
the stationary point of a smooth, regular problem:

* Scaling by the semi-axes maps the ellipsoid onto the unit sphere; there the
  sphere's closed form (:class:`~symmuscle.model.wrapping.GreatCircleWrap`)
  decides whether the segment wraps (exactly: a segment crosses the ellipsoid iff
  its image crosses the sphere), which way round (the quadrant rule of the sphere,
  unchanged by the scaling) and gives the starting path: a great-circle arc in the
  plane spanned by ``e1``, ``e2`` with normal ``n``, from angle ``psi1`` to ``psi2``.
* A straight part is tangent to the ellipsoid iff its image is tangent to the
  sphere: the tangent points seen from the scaled end point ``q`` lie on a circle
  (centre ``q / |q|^2``, radius ``sqrt(1 - 1/|q|^2)``, in the plane normal to
  ``q``).  Each tangent point is one angle ``beta`` on its circle (0 at the
  sphere's tangent point), so tangency holds by construction.
* Between the tangent points the path is the surface curve
  ``x(s) = D u(s) / |u(s)|``, ``u = cos psi(s) e1 + sin psi(s) e2 + w(s) n``,
  ``s`` in [0, 1], with ``psi`` linear and ``w`` linear between the tangent
  points' values plus ``modes`` polynomial terms ``c_k (T_{k+1} - T_{(k+1) mod 2})
  (2 s - 1)`` (Chebyshev differences, zero at both ends).
* The unknowns ``v = (beta1, beta2, c_1..c_modes)`` make the length
  ``|r1 - p1| + integral |x'(s)| ds + |p2 - r2|`` (Gauss-Legendre, ``nodes``
  points) stationary: ``dL/dv = 0``.  This system is regular at a geodesic (the
  tangency conditions, degenerate as conditions of stationarity, are built in),
  so Newton converges quadratically and the implicit-function theorem gives the
  derivatives: ``dv/dp = -(d2L/dv2)^-1 d2L/dv dp``.  A penalty of
  ``1e-10 mean(D) sum c_k^2`` keeps it regular where the arc vanishes (at the
  wrap onset), changing a wrapped length by less than rounding.

The solve: ``iterations`` descent steps from the sphere's path, each the best
of Levenberg-Marquardt steps ``(H + mu I) d = -dL/dv`` over a range of ``mu``,
scaled down so no unknown changes by more than ``max_step`` and refused where
the quadrature would be under-resolved (shorter than an inscribed polyline);
forced the long way round, where the geodesic is a saddle, they are plain
Newton steps limited in the same way; then
CasADi's ``fast_newton`` rootfinder (``newton_iterations`` at most, to
``tolerance`` on ``|dL/dv| / mean(D)``).  Where Newton ends above
``retry_residual`` (the descent stopped outside its basin, as it can where
the end points are nearly symmetric about an axis), the descent goes on from
where it stopped for another ``iterations`` steps and Newton starts again;
only that branch is evaluated.  A wrapping segment whose solve still ends
above ``failure_residual`` is an error (an assertion in the function, raised
where its length is evaluated, and a failed status in generated C code), never
a silent wrong length.  Converged, the residual is about 1e-16, rising to about
1e-9 right at the wrap onset (a vanishing arc); failed solves were seen to end
at 6e-7 (5 cm off) or more.  Derivatives are the rootfinder's, implicit; none is taken through the
iterations (their result enters as a start only).  The surface's function
(:meth:`RigidEllipsoid.wrap_function`) is
never inlined: a path holds one call node per segment it tries on the
surface, and its derivatives are calls of the function's derivatives.  Its
``residual`` output reports the solve's final ``max |dL/dv| / mean(D)``.

Resolution: the default six polynomial terms (``modes``) represent the geodesic
to about 1e-10 m in most poses, but only to 4e-9 to 7e-7 m where the end
points are nearly opposite each other over an ellipsoid with one axis about
half the others; there the error is the truncation's (more quadrature nodes
do not reduce it, more terms do: 12 terms and 24 nodes give 1e-13 to 6e-9 m on
those poses), but more terms make the descent harder and cost about 2.5 times
as much per evaluation, and with them some of those poses no longer converge,
so the defaults stay.  Robustness: over random poses the solve is checked for
axis ratios up to 1.5 (arm26's ellipsoids: 1.25); with flatter ellipsoids
(ratio 2 and more) and nearly opposite end points the descent can end
outside Newton's basin, and the wrap then fails with an error naming the
surface rather than returning a wrong length.

The result is the geodesic reached from the scaled great circle (a local
minimum of the length; with the end points nearly opposite each other seen
from the centre, a shorter route round another side may exist).

Differences from OpenSim 4.6, whose ellipsoid wrap is a planar cut through a
heuristic surface point with a polyline of 1 mm chords (not reproducible to
better than about a millimetre without porting its iterations): the wrap status
agrees on all reference poses, and where both take the same route our length is
the shorter (by up to 0.13 mm) or longer by at most 1.6e-7 m (OpenSim's chords
cut inside the surface).  The quadrant follows the sphere's rule in the scaled
space, whereas OpenSim's ellipsoid only moves its heuristic surface point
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

#: layout of the solve's parameter vector: p1, p2, e1, e2, n, D (3 each), psi1, psi2,
#: forced the long way round (1) or not (0)
_PARAMETERS = 21
_SHAPE_PENALTY = 1e-10


def _tangent_point(beta, q, psi_start, e1, e2, n):
    """The tangent point seen from the scaled end point ``q`` at angle ``beta`` on
    its tangent circle (0: the start's point at ``psi_start`` in the e1, e2
    plane), and its curve coordinates (psi, w)."""
    q2 = ca.dot(q, q)
    centre = q / q2
    radius = ca.sqrt(1 - 1 / q2)
    along = ca.cos(psi_start) * e1 + ca.sin(psi_start) * e2
    a = (along - centre) / radius
    b = ca.cross(q / ca.sqrt(q2), a)
    y = centre + radius * (ca.cos(beta) * a + ca.sin(beta) * b)
    across = -ca.sin(psi_start) * e1 + ca.cos(psi_start) * e2
    psi = psi_start + ca.atan2(ca.dot(y, across), ca.dot(y, along))
    in_plane = ca.sqrt(ca.dot(y, e1) ** 2 + ca.dot(y, e2) ** 2)
    return y, psi, ca.dot(y, n) / in_plane


@functools.lru_cache(maxsize=None)
def _geodesic_functions(modes: int, nodes: int, max_step: float):
    """(equations, step, finish) as CasADi functions of (v, parameters):
    dL/dv / mean(D); the step of the descent iterations (module docstring);
    (length, r1, r2, arc, max |equations|)."""
    v = ca.SX.sym("v", 2 + modes)
    parameters = ca.SX.sym("parameters", _PARAMETERS)
    p1, p2, e1, e2, n, D = (parameters[3 * k:3 * k + 3] for k in range(6))
    y1, psi1, w1 = _tangent_point(v[0], p1 / D, parameters[18], e1, e2, n)
    y2, psi2, w2 = _tangent_point(v[1], p2 / D, parameters[19], e1, e2, n)
    s = ca.SX.sym("s")
    t = 2 * s - 1
    chebyshev = [1, t]
    for _ in range(modes):
        chebyshev.append(2 * t * chebyshev[-1] - chebyshev[-2])
    w = w1 * (1 - s) + w2 * s
    for k in range(1, modes + 1):
        w += v[1 + k] * (chebyshev[k + 1] - chebyshev[(k + 1) % 2])
    psi = psi1 + (psi2 - psi1) * s
    u = ca.cos(psi) * e1 + ca.sin(psi) * e2 + w * n
    x = D * u / ca.norm_2(u)
    speed = ca.Function("speed", [v, s, parameters], [safe_norm(ca.jacobian(x, s))])
    point = ca.Function("point", [v, s, parameters], [x])
    s_nodes, weights = np.polynomial.legendre.leggauss(nodes)
    arc = 0
    for node, weight in zip((s_nodes + 1) / 2, weights / 2):
        arc += weight * speed(v, node, parameters)
    # a curve is never shorter than a polyline inscribed in it: where the
    # quadrature says otherwise, the curve is under-resolved (a descent step
    # there would exploit the quadrature's error), and the step is refused
    samples = [point(v, node, parameters) for node in np.linspace(0, 1, 2 * nodes + 1)]
    inscribed = sum(safe_norm(b - a) for a, b in zip(samples[:-1], samples[1:]))
    resolved = arc >= inscribed * (1 - 1e-9)
    r1, r2 = D * y1, D * y2
    length = safe_norm(r1 - p1) + arc + safe_norm(p2 - r2)
    scale = (D[0] + D[1] + D[2]) / 3
    # a vanishing arc leaves the shape undetermined: a tiny penalty on it keeps the
    # system regular there (its effect on a wrapped length is below rounding)
    objective = length + _SHAPE_PENALTY * scale * ca.sumsqr(v[2:])
    hessian, gradient = ca.hessian(objective, v)
    inputs = [v, parameters]
    objective_of = ca.Function("geodesic_objective", inputs, [objective, resolved])

    def limited(direction):
        return direction * max_step / ca.fmax(ca.mmax(ca.fabs(direction)), max_step)

    # candidates: Levenberg-Marquardt steps (H + mu I) d = -g for mu from 0 to the
    # largest diagonal entry of H, each limited to max_step; the step taken is
    # the one that lowers the length most (none if none does: a descent method,
    # so it heads for a minimum, not a saddle).  Forced the long way round, the
    # geodesic is a saddle: there the step is the limited Newton step.
    size = ca.mmax(ca.fabs(ca.diag(hessian)))
    newton = limited(-ca.solve(hessian, gradient))
    best, best_value = 0 * v, objective
    for mu in (0.0, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0):
        candidate = limited(-ca.solve(hessian + mu * size * ca.SX.eye(v.numel()), gradient))
        value, resolved_there = objective_of(v + candidate, parameters)
        better = ca.logic_and(value < best_value, resolved_there)
        best = ca.if_else(better, candidate, best)
        best_value = ca.if_else(better, value, best_value)
    best = ca.if_else(parameters[20] > 0.5, newton, best)
    equations = gradient / scale
    return (ca.Function("geodesic_equations", inputs, [equations]),
            ca.Function("geodesic_step", inputs, [best]),
            ca.Function("geodesic", inputs,
                        [length, r1, r2, arc, ca.mmax(ca.fabs(equations))]))


class RigidEllipsoid(WrapSurface):
    """An ellipsoid with semi-axes ``dimensions`` = (a, b, c) along the x, y, z axes of
    its frame, centred at its origin.

    ``RigidEllipsoid(name, dimensions, frame=None, translation=..., xyz_body_rotation=...,
    quadrant="all")``.  ``modes``, ``nodes``, ``iterations``, ``max_step``,
    ``newton_iterations``, ``tolerance``, ``retry_residual`` and
    ``failure_residual`` set the solve
    (see the module docstring).
    """

    modes = 6
    nodes = 16
    iterations = 6
    max_step = 0.5
    newton_iterations = 20
    tolerance = 1e-13
    retry_residual = 1e-10
    failure_residual = 1e-8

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
        return SegmentWrap(*self.wrap_function()(p1, p2)[:7])

    local_wrap = wrap_local       # already one call of a function built once

    def wrap_function(self) -> ca.Function:
        """``wrap(p1, p2) -> (straight, wrapped, mandatory, forced, r1, r2, arc,
        residual)`` (see :class:`~symmuscle.model.wrapping.SegmentWrap`; ``residual``:
        the solve's final ``max |dL/dv| / mean(D)``, about 1e-16 when converged),
        built once per surface and solve setting and never inlined."""
        key = (tuple(self.dimensions), self.quadrant, self.modes, self.nodes, self.iterations,
               self.max_step, self.newton_iterations, self.tolerance, self.retry_residual,
               self.failure_residual)
        if getattr(self, "_wrap_key", None) != key:
            self._wrap = self._build_wrap_function()
            self._wrap_key = key
        return self._wrap

    def _build_wrap_function(self) -> ca.Function:
        label = "".join(ch if ch.isalnum() else "_" for ch in self.name)
        equations, step, geodesic = _geodesic_functions(self.modes, self.nodes,
                                                        float(self.max_step))
        p1, p2 = ca.SX.sym("p1", 3), ca.SX.sym("p2", 3)
        parameters, status = self._parameters(p1, p2)
        setup = ca.Function(f"ellipsoid_setup_{label}", [p1, p2], [parameters, *status])
        # the robust start: its derivatives are never taken (declared not
        # differentiable; those of the solution come from the rootfinder); the steps
        # are one function applied ``iterations`` times (mapaccum), so the surface's
        # function stays small
        v, parameters = ca.SX.sym("v", 2 + self.modes), ca.SX.sym("parameters", _PARAMETERS)
        advance = ca.Function("geodesic_advance", [v, parameters], [v + step(v, parameters)])
        iterations = max(int(self.iterations), 1)
        steps = advance.mapaccum("geodesic_steps", iterations)
        p, v0 = ca.MX.sym("parameters", _PARAMETERS), ca.MX.sym("v0", 2 + self.modes)
        guess = steps(v0, ca.repmat(p, 1, iterations))[:, -1]
        if self.iterations < 1:
            guess = v0
        descend = ca.Function(f"ellipsoid_descent_{label}", [v0, p], [guess],
                              {"is_diff_in": [False, False], "is_diff_out": [False]})
        solve = ca.rootfinder(f"ellipsoid_geodesic_{label}", "fast_newton",
                              {"x": v, "p": parameters, "g": equations(v, parameters)},
                              {"max_iter": int(self.newton_iterations),
                               "abstol": float(self.tolerance), "abstolStep": 1e-300,
                               "error_on_fail": False})
        # where Newton from the descent's end has not converged (the descent
        # stopped outside its basin), the descent goes on from there for another
        # ``iterations`` steps and Newton starts again; only that branch is
        # evaluated (short-circuit)
        retry = ca.Function(f"ellipsoid_retry_{label}", [v0, p],
                            [solve(descend(v0, p), p)])
        p1, p2 = ca.MX.sym("p1", 3), ca.MX.sym("p2", 3)
        parameters, straight, mandatory, forced = setup(p1, p2)
        start = descend(ca.MX.zeros(2 + self.modes), parameters)
        first = solve(start, parameters)
        unconverged = geodesic(first, parameters)[4] > self.retry_residual
        solution = ca.if_else(unconverged, retry(start, parameters), first, True)
        length, r1, r2, arc, residual = geodesic(solution, parameters)
        # a solve that failed twice is an error where its length is used, never a
        # silent wrong length
        length = length.attachAssert(
            ca.logic_or(residual <= self.failure_residual,
                        ca.logic_not(ca.logic_or(mandatory, forced))),
            f"RigidEllipsoid {self.name!r}: the geodesic solve did not converge "
            f"(max |dL/dv| / mean(D) above {self.failure_residual:g}); raise "
            f"iterations or modes")
        wrapped = ca.if_else(ca.logic_or(mandatory, forced), length, straight)
        return ca.Function(
            f"ellipsoid_wrap_{label}", [p1, p2],
            [straight, wrapped, mandatory, forced, r1, r2, arc, residual], ["p1", "p2"],
            ["straight", "wrapped", "mandatory", "forced", "r1", "r2", "arc", "residual"],
            {"never_inline": True})

    def _parameters(self, p1, p2):
        """(the solve's parameters, (straight, mandatory, forced)) for the segment
        p1 -> p2; the sphere's path is v = 0."""
        D = ca.DM(self.dimensions)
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
        parameters = ca.vertcat(q1, q2, e1, e2, ca.cross(e1, e2), D, psi1, psi2,
                                ca.logic_and(wraps, sphere.forced))
        return parameters, (safe_norm(p2 - p1), sphere.mandatory, sphere.forced)

    def __repr__(self):
        return f"RigidEllipsoid({self.name!r}, dimensions={self.dimensions.tolist()})"
