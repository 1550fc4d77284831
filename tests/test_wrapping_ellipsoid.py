"""Wrapping over an ellipsoid (RigidEllipsoid): the sphere's closed form when the
axes are equal, convergence of the solve, OpenSim 4.6's wrap status and lengths
(never shorter than ours where both take the same route), C1 continuity at the
wrap onset and moment arms -dl/dq."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from geodesic_support import shortest_path_by_shooting
from paths_support import HingeChain, central_difference
from test_wrapping import (DATA, FreePoints, evaluate, local, surface_of, transition,
                           wrapped_in_opensim)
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
    """The default truncation (8 polynomial terms, 16 nodes) against a much finer
    solve."""
    default = segment(RigidEllipsoid("e", DIMENSIONS))
    finer = RigidEllipsoid("e", DIMENSIONS)
    finer.modes, finer.nodes = 10, 32
    finer = segment(finer)
    for p1, p2 in CONFIGURATIONS:
        ours, straight, wraps = default(p1, p2)
        assert wraps and ours > straight + 1e-3
        assert ours == pytest.approx(finer(p1, p2)[0], abs=1e-9)


@pytest.mark.parametrize("case", [c for c in DATA["cases"] if c["surface"]["type"] ==
                                  "ellipsoid"], ids=lambda c: c["name"])
def test_wraps_where_opensim_does(case):
    """OpenSim's WrapEllipsoid (a planar cut and 1 mm chords, not a geodesic): the same
    wrap status everywhere; unconstrained, our path is up to 0.13 mm shorter or at
    most 1.6e-7 m longer (OpenSim's chords lie inside the surface, so its polyline
    can be shorter than the curve it samples).  With quadrant -y OpenSim puts the
    path on another side in three poses (its ellipsoid applies the quadrant
    differently; ours is 28 to 51 mm longer), and returns NaN in one; every length of ours is the geodesic's (shooting,
    test_the_reference_poses_are_geodesics)."""
    other_side = {"ellipsoid all": {}, "ellipsoid -y": {4: 0.029, 27: 0.051, 38: 0.047}}
    for k, (pose, opensim, ours) in enumerate(evaluate(case)):
        straight = float(np.linalg.norm(np.subtract(*pose["points"])))
        assert (ours > straight + 1e-12) == wrapped_in_opensim(pose), k
        if not wrapped_in_opensim(pose):
            assert ours == pytest.approx(opensim, abs=1e-15)
        elif math.isnan(opensim):
            assert case["name"] == "ellipsoid -y" and k == 32
        elif k in other_side[case["name"]]:
            assert 0.02 < ours - opensim <= other_side[case["name"]][k], k
        else:
            assert -1.3e-4 <= ours - opensim <= 1.6e-7, k


@pytest.mark.parametrize("case", [c for c in DATA["cases"] if c["surface"]["type"] ==
                                  "ellipsoid"], ids=lambda c: c["name"])
def test_the_reference_poses_are_geodesics(case):
    """At every wrapped reference pose: the optimality conditions and the length of
    shooting along the geodesic equation."""
    surface = surface_of(case["surface"])
    checked = 0
    for pose in case["poses"]:
        p1, p2 = (local(case, p) for p in pose["points"])
        if solved(surface, p1, p2)["mandatory"][0] or solved(surface, p1, p2)["forced"][0]:
            assert_optimal_and_shortest(surface, p1, p2)
            checked += 1
    assert checked >= 7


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



def test_the_solve_is_one_call_per_meeting_with_derivatives_of_the_length():
    """A segment over an ellipsoid and a cylinder is solved by Gauss-Seidel sweeps
    that meet the ellipsoid once per sweep (3 times here); each meeting is one
    call of the surface's wrap function, so the path stays small, and the
    gradient of its length (through the calls' implicit derivatives) is the
    length's central difference."""
    from symmuscle.model import RigidCylinder

    points = FreePoints(2)
    spring = MultiPointSpring("path", points=points.points)
    spring.multi_wrap_sweeps = 2
    spring.add_wrappable(RigidEllipsoid("e", DIMENSIONS))
    spring.add_wrappable(RigidCylinder("c", 0.01, 0.5, translation=(-0.05, 0.1, 0.0)))
    length = spring.path_length(points)
    f = ca.Function("f", [points.x], [length, ca.jacobian(length, points.x)])
    assert f.n_nodes() < 20000
    x = np.column_stack([(0.1, -0.2, 0.0), (-0.1, 0.2, 0.01)])
    value, gradient = (np.array(v) for v in f(x))
    assert value.item() > np.linalg.norm(x[:, 1] - x[:, 0]) + 1e-3      # it wraps
    h = 1e-6
    for i in range(6):
        step = h * np.eye(6)[i].reshape(2, 3).T
        difference = (float(f(x + step)[0]) - float(f(x - step)[0])) / (2 * h)
        assert gradient.ravel(order="F")[i] == pytest.approx(difference, abs=1e-8)


# -- the solve: optimality, an independent computation, implicit derivatives -------------
def solved(surface, p1, p2):
    """Outputs of the surface's wrap function as NumPy arrays, by name."""
    out = surface.wrap_function()(p1, p2)
    names = surface.wrap_function().name_out()
    return {name: np.array(value).ravel() for name, value in zip(names, out)}


def assert_optimal_and_shortest(surface, p1, p2, tolerance=1e-9, point_tolerance=1e-6):
    """The solution's optimality conditions (tangent straight parts leaving along
    the surface curve, stationarity), and its length against shooting with the
    geodesic equation (tests/geodesic_support.py)."""
    out = solved(surface, p1, p2)
    D = surface.dimensions
    assert out["residual"][0] <= 1e-13
    for p, r in ((p1, out["r1"]), (p2, out["r2"])):
        assert np.sum((r / D) ** 2) == pytest.approx(1, abs=1e-14)        # on the surface
        assert np.dot(r / D, np.asarray(p) / D) == pytest.approx(1, abs=1e-12)   # tangent
    length, r1, r2, arc = shortest_path_by_shooting(p1, p2, D, out["r1"], out["arc"][0])
    assert out["wrapped"][0] == pytest.approx(length, abs=tolerance)
    np.testing.assert_allclose(out["r1"], r1, atol=point_tolerance)
    np.testing.assert_allclose(out["r2"], r2, atol=point_tolerance)
    return out


# arm26's BIClong over its humeral-head ellipsoid at shoulder 0.3, elbow 1.5 (end points
# in the ellipsoid's frame): the former solve, a minimisation of the length over the
# free curve, stalled here (the tangency is degenerate as a condition of stationarity)
# and returned 0.0376586 m, shorter than the geodesic, its straight part cutting
# through the surface
STALL = ((0.011745455397231496, -0.007655059166888183, 0.017741412448881378),
         (-0.0031765727153984687, -0.01942309418969696, -0.012231524757034349))


def test_the_formerly_stalling_pose_is_solved():
    surface = RigidEllipsoid("BIClonghh", (0.025, 0.02, 0.02), quadrant="-y")
    out = assert_optimal_and_shortest(surface, *STALL, tolerance=1e-13)
    assert out["wrapped"][0] == pytest.approx(0.0377333796254718, abs=1e-13)


semi_axis = st.floats(0.01, 0.05)
direction = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.2)


def random_pose(dimensions, u1, offset, d1, d2):
    """(p1, p2): end points d1, d2 times the surface's distance from the centre in
    the directions u1 and -u1 + 0.6 offset."""
    D = np.array(dimensions)
    u1 = np.asarray(u1, dtype=float) / np.linalg.norm(u1)
    u2 = -u1 + 0.6 * np.asarray(offset)
    return tuple(d * u / np.linalg.norm(u / D) for d, u in ((d1, u1), (d2, u2)))


# a nearly symmetric pose where the descent's 6 steps stopped outside Newton's
# basin (the solve returned 0.3228 m with residual 2.4; the descent's
# continuation now reaches it); one where the default 6 polynomial terms
# resolve the geodesic to 3.7e-9 m only (test_more_terms_resolve_the_geodesic)
NEARLY_SYMMETRIC = ((0.03125, 0.02828690082853686, 0.04296875), (1, 1, 0), (0, 0, 0.75),
                    2.0, 2.0)
UNDER_RESOLVED = ((0.03125, 0.0234375, 0.04296875), (1, 1, 0), (0, 0, 0.5), 2.0, 2.0)
# nearly opposite end points over oblate ellipsoids: 6 terms leave 6.1e-8 and 1.2e-7 m
OBLATE = ((0.03125, 0.03125, 0.015625), (1.0, 0.0, 1.0), (0.0, 0.5, 0.0), 2.0, 1.25)
OBLATE_HARDER = ((0.0390625, 0.046875, 0.0234375), (1.0, 1.0, 0.125), (0.0, -0.5, 0.0), 1.5,
                 1.25)
KNOWN_POSES = (NEARLY_SYMMETRIC, UNDER_RESOLVED, OBLATE, OBLATE_HARDER)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.tuples(semi_axis, semi_axis, semi_axis), direction, direction,
       st.floats(1.1, 3.0), st.floats(1.1, 3.0))
@example(*NEARLY_SYMMETRIC)
@example(*UNDER_RESOLVED)
@example(*OBLATE)
@example(*OBLATE_HARDER)
def test_solution_is_the_geodesic_for_random_poses(dimensions, u1, offset, d1, d2):
    """Generated ellipsoids with axis ratios up to 1.5 (arm26's: 1.25; beyond,
    nearly opposite end points over flattened ellipsoids can end unconverged,
    which is an error, or resolved to 1e-6 m only: module docstring), the
    known poses above with ratios up to 2, end points 1.1 to 3
    times the surface's distance from the centre in their directions, the second
    roughly opposite the first.  The length agrees with shooting to 2e-7 m and
    the tangent points to 5e-6 m: the truncation of the default 6 polynomial
    terms leaves up to 1.2e-7 m in the length (2e-6 m in a tangent point, where
    the length is stationary) where the end points are nearly opposite over an
    oblate ellipsoid (module docstring; test_more_terms_resolve_the_geodesic),
    1e-10 m elsewhere."""
    D = np.array(dimensions)
    if (tuple(dimensions), tuple(u1), tuple(offset), d1, d2) not in KNOWN_POSES:
        assume(D.max() / D.min() <= 1.5)
    p1, p2 = random_pose(dimensions, u1, offset, d1, d2)
    u1 = np.asarray(u1) / np.linalg.norm(u1)
    u2 = -u1 + 0.6 * np.asarray(offset)
    # not opposite each other (then every plane through them holds a geodesic)
    assume(np.linalg.norm(np.cross(u1, u2)) > 0.05 * np.linalg.norm(u2))
    surface = RigidEllipsoid("e", D)
    out = solved(surface, p1, p2)
    assume(out["mandatory"][0])
    assert_optimal_and_shortest(surface, p1, p2, tolerance=2e-7, point_tolerance=5e-6)


@pytest.mark.parametrize("pose", [UNDER_RESOLVED, OBLATE])
def test_more_terms_resolve_the_geodesic(pose):
    """Where the default truncation leaves more than 1e-9 m, the error is the
    truncation's: 12 terms and 24 nodes agree with shooting to 1e-9 m."""
    surface = RigidEllipsoid("e", pose[0])
    p1, p2 = random_pose(*pose)
    out = solved(surface, p1, p2)
    length = shortest_path_by_shooting(p1, p2, surface.dimensions, out["r1"], out["arc"][0])[0]
    assert 1e-9 < abs(out["wrapped"][0] - length) < 2e-7
    surface.modes, surface.nodes = 12, 24
    assert_optimal_and_shortest(surface, p1, p2, tolerance=1e-9)


def test_a_solve_that_does_not_converge_is_an_error():
    """Where the solve cannot converge (here: limited to one descent step and one
    Newton iteration, each time), evaluating the length raises, naming the
    surface; where the segment does not wrap, the unused solve is not checked."""
    surface = RigidEllipsoid("humerus", NEARLY_SYMMETRIC[0])
    surface.iterations, surface.newton_iterations = 1, 1
    p1, p2 = random_pose(*NEARLY_SYMMETRIC)
    with pytest.raises(RuntimeError, match="RigidEllipsoid 'humerus': the geodesic solve "
                                           "did not converge"):
        surface.wrap_function()(p1, p2)
    far = solved(surface, 3 * p1, 3 * p1 + np.array([0.0, 0.0, 0.01]))
    assert not far["mandatory"][0] and far["wrapped"][0] == pytest.approx(0.01, abs=1e-15)


def test_derivatives_match_finite_differences():
    """First derivatives of the length and tangent points (implicit, through the
    rootfinder) and second derivatives of the length, against central differences."""
    surface = RigidEllipsoid("e", DIMENSIONS)
    p = ca.SX.sym("p", 6)
    out = surface.wrap_function()(p[:3], p[3:])
    value = ca.vertcat(out[1], out[4], out[5])
    gradient = ca.gradient(out[1], p)
    f = ca.Function("f", [p], [value, ca.jacobian(value, p), gradient, ca.jacobian(gradient, p)])
    for p1, p2 in CONFIGURATIONS:
        x = np.concatenate([p1, p2])
        _, jacobian, g, hessian = (np.array(v) for v in f(x))
        h = 1e-6
        for i in range(6):
            step = h * np.eye(6)[i]
            plus, minus = f(x + step), f(x - step)
            np.testing.assert_allclose(jacobian[:, i], np.array(plus[0] - minus[0]).ravel()
                                       / (2 * h), rtol=0, atol=2e-7)
            np.testing.assert_allclose(hessian[:, i], np.array(plus[2] - minus[2]).ravel()
                                       / (2 * h), rtol=0, atol=2e-5)
        assert np.abs(hessian).max() > 1                                  # not trivially 0
