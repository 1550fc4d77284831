"""Wrapping over an ellipsoid (RigidEllipsoid): the sphere's closed form when the
axes are equal, convergence of the solve, OpenSim 4.6's wrap status and lengths
(never shorter than ours where both take the same route), C1 continuity at the
wrap onset and moment arms -dl/dq."""

import math

import casadi as ca
import numpy as np
import pytest

from paths_support import HingeChain, central_difference
from test_wrapping import DATA, FreePoints, evaluate, transition, wrapped_in_opensim
from symmuscle.model import (MultiPointSpring, PathPoint, RigidEllipsoid, RigidSphere,
                             moment_arms)

DIMENSIONS = (0.03, 0.04, 0.06)


def segment(surface):
    points = FreePoints(2)
    result = surface.wrap_local(points.x[:, 0], points.x[:, 1])
    f = ca.Function("f", [points.x], [result.wrapped, result.straight, result.wraps])
    return lambda p1, p2: [float(v) for v in f(np.column_stack([p1, p2]))]


@pytest.mark.parametrize("quadrant", ["all", "x", "-z"])
def test_equal_axes_give_the_sphere(quadrant):
    ellipsoid = segment(RigidEllipsoid("e", (0.05, 0.05, 0.05), quadrant=quadrant))
    sphere = segment(RigidSphere("s", 0.05, quadrant=quadrant))
    rng = np.random.default_rng(4)
    wraps = 0
    for _ in range(12):
        p1, p2 = (rng.normal(size=3) * 0.07 for _ in range(2))
        ours, theirs = ellipsoid(p1, p2), sphere(p1, p2)
        assert ours[2] == theirs[2]
        used = [r[0] if r[2] else r[1] for r in (ours, theirs)]
        assert used[0] == pytest.approx(used[1], abs=1e-12)
        wraps += ours[2]
    assert wraps >= 3


CONFIGURATIONS = [((-0.08, 0.01, 0.02), (0.07, 0.02, -0.03)),
                  ((-0.05, -0.06, 0.01), (0.03, 0.07, 0.03)),
                  ((0.0, -0.07, 0.05), (0.01, 0.06, -0.06))]


def test_solve_has_converged():
    """The default truncation (6 Chebyshev terms, 16 nodes, 6 Newton steps) against a
    much finer solve."""
    default = segment(RigidEllipsoid("e", DIMENSIONS))
    finer = RigidEllipsoid("e", DIMENSIONS)
    finer.modes, finer.nodes, finer.iterations = 10, 32, 12
    finer = segment(finer)
    for p1, p2 in CONFIGURATIONS:
        ours, straight, wraps = default(p1, p2)
        assert wraps and ours > straight + 1e-3
        assert ours == pytest.approx(finer(p1, p2)[0], abs=1e-9)


@pytest.mark.parametrize("case", [c for c in DATA["cases"] if c["surface"]["type"] ==
                                  "ellipsoid"], ids=lambda c: c["name"])
def test_wraps_where_opensim_does(case):
    """OpenSim's WrapEllipsoid (a planar cut and 1 mm chords, not a geodesic): the same
    wrap status everywhere; unconstrained, our path is up to 0.4 mm shorter except in
    one pose with the end points nearly opposite each other (seen from the centre),
    where our solve, started from the scaled great circle, stays on a route 4.2 mm
    longer than OpenSim's.  With quadrant -y OpenSim puts the path on another side in
    three poses (its ellipsoid applies the quadrant differently), and returns NaN in
    one."""
    longer = {"ellipsoid all": {18: 4.3e-3}, "ellipsoid -y": {4: 0.03, 27: 0.05, 38: 0.05}}
    for k, (pose, opensim, ours) in enumerate(evaluate(case)):
        straight = float(np.linalg.norm(np.subtract(*pose["points"])))
        assert (ours > straight + 1e-12) == wrapped_in_opensim(pose), k
        if not wrapped_in_opensim(pose):
            assert ours == pytest.approx(opensim, abs=1e-15)
        elif math.isnan(opensim):
            assert case["name"] == "ellipsoid -y" and k == 32
        elif k in longer[case["name"]]:
            assert 0 < ours - opensim <= longer[case["name"]][k], k
        else:
            assert -4.2e-4 <= ours - opensim <= 1e-9, k


def test_length_is_c1_across_the_wrap_onset():
    f, s_star = transition(RigidEllipsoid("e", DIMENSIONS), (-0.12, 0.07, -0.03),
                           lambda s: ca.vertcat(0.11, 0.11 - 0.1 * s, 0.04))
    for h in (1e-4, 1e-6):
        (l_minus, d_minus), (l_plus, d_plus) = f(s_star - h), f(s_star + h)
        assert abs(float(l_plus) - float(l_minus)) <= 2 * h * abs(float(d_plus)) + 1e-12
        assert float(d_plus) == pytest.approx(float(d_minus), abs=50 * h)


def test_moment_arms_equal_minus_dl_dq():
    chain = HingeChain()
    arm, _ = chain.add_hinge("arm", None, (0.0, 0.0, 0.0), axis=(0, 1, 0))
    ellipsoid = RigidEllipsoid("e", DIMENSIONS, None, translation=(0.0, 0.0, 0.01),
                               xyz_body_rotation=(0.2, -0.1, 0.3))
    spring = MultiPointSpring("s", points=[PathPoint(None, (-0.08, 0.01, 0.02)),
                                           PathPoint(arm, (0.07, 0.02, -0.03))],
                              wraps=[ellipsoid])
    l = spring.path_length(chain)
    length, arms = chain.function(l), chain.function(moment_arms(l, chain.q))
    for q in (0.0, 0.2, -0.3):
        assert float(arms(q)) == pytest.approx(-central_difference(length, [q])[0], abs=1e-8)


def test_bad_dimensions_are_rejected():
    with pytest.raises(ValueError, match="RigidEllipsoid.dimensions must be in"):
        RigidEllipsoid("e", (0.1, 0.0, 0.1))
    with pytest.raises(ValueError, match="RigidEllipsoid.dimensions must be 3 numbers"):
        RigidEllipsoid("e", (0.1, 0.1))



def test_the_solve_is_one_call_per_meeting_with_the_values_of_the_inlined_solve():
    """A segment over an ellipsoid and a cylinder is solved by Gauss-Seidel sweeps
    that meet the ellipsoid once per sweep (3 times here); each meeting is one
    call of the surface's wrap function, so the path stays small (inlined: about
    4.5e5 nodes per meeting), with the same length and moment arm as the
    inlined solve."""
    from symmuscle.model import RigidCylinder

    def length_function(ellipsoid):
        points = FreePoints(2)
        spring = MultiPointSpring("path", points=points.points)
        spring.multi_wrap_sweeps = 2
        spring.add_wrappable(ellipsoid)
        spring.add_wrappable(RigidCylinder("c", 0.01, 0.5, translation=(-0.05, 0.1, 0.0)))
        length = spring.path_length(points)
        return ca.Function("f", [points.x], [length, ca.jacobian(length, points.x)])

    called = length_function(RigidEllipsoid("e", DIMENSIONS))
    inlined_surface = RigidEllipsoid("e", DIMENSIONS)
    inlined_surface.wrap_local = inlined_surface._solve
    inlined = length_function(inlined_surface)
    assert called.n_nodes() < 20000 < inlined.n_nodes() / 20
    x = np.column_stack([(0.1, -0.2, 0.0), (-0.1, 0.2, 0.01)])
    ours, theirs = called(x), inlined(x)
    assert float(ours[0]) > np.linalg.norm(x[:, 1] - x[:, 0]) + 1e-3      # it wraps
    assert float(ours[0]) == pytest.approx(float(theirs[0]), abs=1e-15)
    np.testing.assert_allclose(np.array(ours[1]), np.array(theirs[1]), rtol=0, atol=1e-13)
