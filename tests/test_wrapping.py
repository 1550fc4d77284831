"""Wrapping over cylinders and spheres: closed-form geodesics against OpenSim 4.6
(tests/data/opensim_wrapping.json, written by tools/opensim_wrapping.py), against a
numerical shortest-path solve, hand geometry, quadrants, continuity across the
wrap / no-wrap transition and moment arms -dl/dq."""

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from paths_support import HingeChain, central_difference
from symmuscle.model import (ConditionalPathPoint, MultiPointSpring, Particle, PathPoint,
                             RigidCylinder, RigidEllipsoid, RigidSphere, moment_arms)
from symmuscle.model.wrapping import body_xyz_rotation

DATA = json.loads((Path(__file__).parent / "data" / "opensim_wrapping.json").read_text())


class FreePoints:
    """Kinematics of free points: their world positions are the columns of ``x``."""

    def __init__(self, count):
        self.points = [Particle(f"p{k}") for k in range(count)]
        self.x = ca.SX.sym("x", 3, count)

    def frame_pose(self, frame):
        assert frame is None
        return ca.SX.zeros(3), ca.SX.eye(3)

    def point_position(self, point):
        return self.x[:, [k for k, p in enumerate(self.points) if p is point][0]]

    def length_function(self, *wraps):
        spring = MultiPointSpring("path", points=self.points, wraps=wraps)
        return ca.Function("length", [self.x], [spring.path_length(self)])


def surface_of(spec):
    pose = dict(translation=spec["translation"], xyz_body_rotation=spec["xyz_body_rotation"],
                quadrant=spec["quadrant"])
    if spec["type"] == "cylinder":
        return RigidCylinder("surface", spec["radius"], spec["length"], None, **pose)
    if spec["type"] == "ellipsoid":
        return RigidEllipsoid("surface", spec["dimensions"], None, **pose)
    return RigidSphere("surface", spec["radius"], None, **pose)


def cases(kind):
    return [c for c in DATA["cases"] if c["surface"]["type"] == kind]


def evaluate(case):
    """(pose, OpenSim length, our length) for every pose of an OpenSim case."""
    count = len(case["poses"][0]["points"])
    length = FreePoints(count).length_function((surface_of(case["surface"]), case["range"]))
    return [(pose, pose["length"], float(length(np.array(pose["points"]).T)))
            for pose in case["poses"]]


def wrapped_in_opensim(pose):
    return len(pose["current_path"]) > len(pose["points"])


def local(case, point):
    spec = case["surface"]
    R = body_xyz_rotation(spec["xyz_body_rotation"])
    return R.T @ (np.asarray(point) - spec["translation"])


# -- against OpenSim ----------------------------------------------------------------------
@pytest.mark.parametrize("case", cases("cylinder"), ids=lambda c: c["name"])
def test_cylinder_matches_opensim_where_its_geometry_is_consistent(case):
    """No wrap: identical.  Wrapped: ours is the shortest path over the cylinder
    (a helix), so never longer than OpenSim's path, whose tangent points come from
    an axial-slide heuristic; unconstrained (or both end points on the active side)
    the two agree to 0.3 mm."""
    quadrant = case["surface"]["quadrant"]
    exceptions = {("cylinder -y", 28)}  # see below
    wraps = 0
    for k, (pose, opensim, ours) in enumerate(evaluate(case)):
        if not wrapped_in_opensim(pose):
            assert ours == pytest.approx(opensim, abs=1e-12), k
            continue
        wraps += 1
        if (case["name"], k) in exceptions:
            # one end point on each side of the quadrant plane, the straight segment
            # crosses, and the short way round passes the cylinder on the inactive
            # side: OpenSim's tangent-point sign tests take the short way, our
            # passing-side rule the long way over the active side
            assert ours > opensim + 0.01
            continue
        assert ours <= opensim + 1e-12, k
        ends_active = quadrant == "all" or all(
            (1 if local(case, p)["xyz".index(quadrant[-1])] >= 0 else -1) ==
            (-1 if quadrant.startswith("-") else 1) for p in pose["points"])
        if ends_active:
            assert opensim - ours <= 3e-4, k
    assert wraps >= 4


@pytest.mark.parametrize("case", cases("sphere"), ids=lambda c: c["name"])
def test_sphere_matches_opensim_with_the_far_side_arc_positive(case):
    """OpenSim's sphere wrap is the great-circle geodesic; its far-side (long way
    round) arc is negative, ours positive: ours = straight parts + |arc|."""
    wraps = 0
    for k, (pose, opensim, ours) in enumerate(evaluate(case)):
        path = pose["current_path"]
        expected = opensim
        if wrapped_in_opensim(pose):
            wraps += 1
            p = [np.array(e["position"]) for e in path]
            expected = np.linalg.norm(p[1] - p[0]) + abs(path[2]["arc"]) + \
                np.linalg.norm(p[3] - p[2])
        assert ours == pytest.approx(expected, abs=1e-12), k
    assert wraps >= 5


def test_far_side_sphere_wrap_of_the_spec():
    """opensim-models.md 7.3: quadrant +x, R = 0.05: OpenSim's arc -0.160976 and
    total -0.027924; the consistent length takes the arc positive."""
    points = FreePoints(2)
    length = points.length_function(RigidSphere("s", 0.05, quadrant="+x"))
    x = np.array([[-0.0760, 0.0464, 0.1005], [0.0176, 0.0446, -0.0165]]).T
    assert float(length(x)) == pytest.approx(-0.027924 + 2 * 0.160976, abs=2e-6)


# -- against a numerical shortest path ---------------------------------------------------------
def shortest_helix_path(p1, p2, radius, turn):
    """Shortest path p1 -> surface -> p2 over the cylinder x^2 + y^2 = R^2 winding
    in direction ``turn`` (+1 counter-clockwise about z), by Ipopt over the two
    tangent points (angle, height)."""
    v = ca.SX.sym("v", 4)
    psi1, z1, psi2, z2 = v[0], v[1], v[2], v[3]
    r1 = ca.vertcat(radius * ca.cos(psi1), radius * ca.sin(psi1), z1)
    r2 = ca.vertcat(radius * ca.cos(psi2), radius * ca.sin(psi2), z2)
    arc = ca.sqrt((radius * turn * (psi2 - psi1)) ** 2 + (z2 - z1) ** 2)
    f = ca.norm_2(r1 - p1) + arc + ca.norm_2(p2 - r2)
    solver = ca.nlpsol("s", "ipopt", {"x": v, "f": f},
                       {"print_time": 0, "ipopt": {"print_level": 0, "tol": 1e-12}})
    phi1, phi2 = math.atan2(p1[1], p1[0]), math.atan2(p2[1], p2[0])
    if turn * (phi2 - phi1) < 0:
        phi2 += turn * 2 * math.pi
    result = solver(x0=[phi1, p1[2], phi2, p2[2]], lbx=[-20, -10, -20, -10],
                    ubx=[20, 10, 20, 10])
    return float(result["f"])


@pytest.mark.parametrize("p1, p2, quadrant", [
    ((-0.08, 0.02, -0.03), (0.07, 0.01, 0.05), "all"),
    ((-0.06, -0.03, 0.1), (0.05, 0.06, -0.02), "all"),
    ((0.08, 0.03, -0.03), (0.07, -0.04, 0.05), "-x"),    # forced the long way round
    ((-0.02, 0.09, 0.0), (0.03, -0.07, 0.02), "+x")])
def test_cylinder_wrap_is_the_shortest_helix_path(p1, p2, quadrant):
    radius = 0.05
    points = FreePoints(2)
    cylinder = RigidCylinder("c", radius, 1.0, quadrant=quadrant)
    ours = float(points.length_function(cylinder)(np.array([p1, p2]).T))
    a, b = np.array(p1[:2]), np.array(p2[:2])
    short_turn = 1 if a[0] * b[1] - a[1] * b[0] > 0 else -1
    turn = -short_turn if quadrant == "-x" else (short_turn if quadrant == "all" else -1)
    assert ours == pytest.approx(shortest_helix_path(np.array(p1), np.array(p2), radius, turn),
                                 abs=1e-9)


# -- hand geometry and quadrants -----------------------------------------------------------------
@pytest.mark.parametrize("ends, quadrant, expected", [
    ([[2, 1, 0], [2, -1, 0]], "all", 2.0), ([[2, 1, 0], [2, -1, 0]], "+x", 2.0),
    ([[2, 1, 0], [2, -1, 0]], "-x", 4.0 + math.pi),
    ([[-1, 2, 0], [1, 2, 3]], "y", math.hypot(2, 3)),
    ([[-1, 2, 0], [1, 2, 3]], "-y", math.hypot(4.0 + math.pi, 3))])
def test_quadrant_forces_the_path_over_the_active_side(ends, quadrant, expected):
    """R = 1, ends (2, +-1, 0): the chord misses the cylinder on the +x side.  With
    quadrant -x the path goes round the back: tangents 2 + 2 and half a turn (the
    same turned by 90 degrees, with a rise of 3, for y)."""
    points = FreePoints(2)
    length = points.length_function(RigidCylinder("c", 1.0, 10.0, quadrant=quadrant))
    assert float(length(np.array(ends).T)) == pytest.approx(expected, abs=1e-14)


def test_unrolled_helix_length_by_hand():
    """R = 1, ends (+-2, 0, z): half a turn plus two tangents, unrolled with the rise."""
    points = FreePoints(2)
    length = points.length_function(RigidCylinder("c", 1.0, 10.0))
    x = np.array([[-2, 1e-12, 0.0], [2, 0.0, 0.7]]).T   # slightly above the axis: +y side
    planar = 2 * math.sqrt(3) + (math.pi - 2 * math.acos(0.5))
    assert float(length(x)) == pytest.approx(math.hypot(planar, 0.7), abs=1e-9)


def test_finite_cylinder_and_inside_points_do_not_wrap():
    points = FreePoints(2)
    length = points.length_function(RigidCylinder("c", 1.0, 0.1))
    straight = lambda x: float(np.linalg.norm(x[:, 1] - x[:, 0]))
    over = np.array([[-2, 0.5, 0.0], [2, 0.5, 0.02]]).T
    beyond = np.array([[-2, 0.5, 1.0], [2, 0.5, 1.2]]).T
    inside = np.array([[-0.5, 0.5, 0.0], [2, 0.5, 0.0]]).T
    assert float(length(over)) > straight(over) + 0.1
    assert float(length(beyond)) == pytest.approx(straight(beyond), abs=1e-15)
    assert float(length(inside)) == pytest.approx(straight(inside), abs=1e-15)
    sphere = points.length_function(RigidSphere("s", 1.0))
    assert float(sphere(inside)) == pytest.approx(straight(inside), abs=1e-15)


# -- continuity across the wrap / no-wrap transition ------------------------------------------
def transition(surface, p1, p2_of):
    """Length and its derivative along a one-parameter family p2(s), and the s
    where the straight segment starts to touch (found by bisection)."""
    s = ca.SX.sym("s")
    points = FreePoints(2)
    spring = MultiPointSpring("path", points=points.points, wraps=[surface])
    x = ca.horzcat(ca.DM(p1), p2_of(s))
    l = ca.substitute(spring.path_length(points), points.x, x)
    f = ca.Function("f", [s], [l, ca.jacobian(l, s)])
    straight = ca.Function("g", [s], [ca.norm_2(x[:, 1] - x[:, 0])])
    lo, hi = 0.0, 1.0    # s = 0 misses, s = 1 wraps
    assert float(f(lo)[0]) == pytest.approx(float(straight(lo)), abs=1e-15)
    assert float(f(hi)[0]) > float(straight(hi)) + 1e-6
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if float(f(mid)[0]) - float(straight(mid)) < 1e-15 else (lo, mid)
    return f, hi


@pytest.mark.parametrize("surface", [
    RigidCylinder("c", 0.05, 1.0), RigidCylinder("c", 0.05, 1.0, quadrant="+y"),
    RigidSphere("s", 0.05), RigidSphere("s", 0.05, quadrant="y")],
    ids=["cylinder", "cylinder +y", "sphere", "sphere y"])
def test_length_is_c1_across_the_wrap_transition(surface):
    p1 = (-0.12, 0.07, -0.03)
    # the end point moves down past the surface: from missing (+y side) to wrapping
    f, s_star = transition(surface, p1, lambda s: ca.vertcat(0.11, 0.09 - 0.1 * s, 0.04))
    for h in (1e-4, 1e-6):
        (l_minus, d_minus), (l_plus, d_plus) = f(s_star - h), f(s_star + h)
        assert abs(float(l_plus) - float(l_minus)) <= 2 * h * abs(float(d_plus)) + 1e-13
        assert float(d_plus) == pytest.approx(float(d_minus), abs=50 * h)
    # AD slope against central differences on both sides
    for s in (s_star - 1e-3, s_star + 1e-3):
        fd = (float(f(s + 1e-7)[0]) - float(f(s - 1e-7)[0])) / 2e-7
        assert float(f(s)[1]) == pytest.approx(fd, abs=1e-7)


# -- moment arms over a wrap on a moving body ------------------------------------------------------
def test_moment_arms_with_wrapping_equal_minus_dl_dq():
    chain = HingeChain()
    elbow_location = (0.0061, -0.2904, -0.0123)
    humerus, _ = chain.add_hinge("humerus")
    forearm, _ = chain.add_hinge("forearm", humerus, elbow_location)
    cylinder = RigidCylinder("TRI_wrap", 0.018, 0.06, humerus, translation=elbow_location,
                             quadrant="-x")
    spring = MultiPointSpring("TRIlong", points=[
        PathPoint(None, (-0.05, -0.03, 0.0)), PathPoint(humerus, (-0.025, -0.15, 0.0)),
        PathPoint(forearm, (-0.0219, 0.0105, -0.0008))], wraps=[cylinder])
    l = spring.path_length(chain)
    length, arms = chain.function(l), chain.function(moment_arms(l, chain.q))
    straight = MultiPointSpring("s", points=spring.points)
    unwrapped = chain.function(straight.path_length(chain))
    wrapped_poses = 0
    for q in [(0.3, 0.2), (0.3, 1.2), (1.0, 2.0), (-0.5, 2.5)]:
        np.testing.assert_allclose(arms(q), -central_difference(length, q), atol=1e-8)
        wrapped_poses += length(q) > unwrapped(q) + 1e-6
    assert wrapped_poses >= 2


# -- path-level rules ---------------------------------------------------------------------------
def test_first_crossing_segment_wraps_and_the_range_restricts_segments():
    """Two segments both cross the cylinder: only the first wraps (OpenSim); with
    range [2, 3] only the second may."""
    points = FreePoints(3)
    x = np.array([[-2, 0.5, 0], [2, 0.5, 0], [-2, 0.4, 0]]).T
    cylinder = RigidCylinder("c", 1.0, 10.0)
    chord = lambda a, b: np.linalg.norm(x[:, b] - x[:, a])
    single = FreePoints(2)
    wrap_of = lambda a, b: float(single.length_function(cylinder)(x[:, [a, b]]))
    full = float(points.length_function(cylinder)(x))
    assert full == pytest.approx(wrap_of(0, 1) + chord(1, 2), abs=1e-14)
    second = float(points.length_function((cylinder, (2, 3)))(x))
    assert second == pytest.approx(chord(0, 1) + wrap_of(1, 2), abs=1e-14)


def test_two_surfaces_on_disjoint_segments_wrap_independently():
    points = FreePoints(3)
    x = np.array([[-2, 0.5, 0], [2, 0.5, 0], [2, 0.5, 5]]).T
    a = RigidCylinder("a", 1.0, 10.0)
    b = RigidSphere("b", 0.3, translation=(2.5, 0.5, 2.5))
    single = FreePoints(2)
    expected = float(single.length_function(a)(x[:, [0, 1]])) + \
        float(single.length_function(b)(x[:, [1, 2]]))
    assert float(points.length_function((a, (1, 2)), (b, (2, 3)))(x)) == \
        pytest.approx(expected, abs=1e-14)
    # with overlapping ranges each surface still picks its own segment
    assert float(points.length_function(a, b)(x)) == pytest.approx(expected, abs=1e-14)
    with pytest.raises(ValueError, match="wrap range"):
        points.length_function((a, (2, 5)))


def on_cylinder(centre, radius, angle, height):
    return ca.vertcat(centre[0] + radius * ca.cos(angle), centre[1] + radius * ca.sin(angle),
                      height)


def on_sphere(centre, radius, polar, azimuth):
    return ca.DM(centre) + radius * ca.vertcat(ca.sin(polar) * ca.cos(azimuth),
                                               ca.sin(polar) * ca.sin(azimuth), ca.cos(polar))


def minimize(f, v, x0, box=1.0):
    solver = ca.nlpsol("s", "ipopt", {"x": v, "f": f},
                       {"print_time": 0, "ipopt": {"print_level": 0, "tol": 1e-14}})
    return float(solver(x0=x0, lbx=[x - box for x in x0], ubx=[x + box for x in x0])["f"])


def test_segment_over_two_cylinders_is_the_shortest_path():
    """Both cylinders cross the straight segment: the path goes over the first, along a
    common tangent, over the second; against Ipopt over the four tangent points."""
    radius, ca_, cb = 0.03, (-0.1, 0.0), (0.1, 0.0)
    p, q = np.array([-0.2, 0.01, -0.05]), np.array([0.2, 0.015, 0.05])
    points = FreePoints(2)
    ours = float(points.length_function(
        RigidCylinder("A", radius, 1.0, translation=(*ca_, 0)),
        RigidCylinder("B", radius, 1.0, translation=(*cb, 0)))(np.column_stack([p, q])))
    v = ca.SX.sym("v", 8)
    r = [on_cylinder(c, radius, v[2 * k], v[2 * k + 1]) for k, c in enumerate([ca_, ca_, cb, cb])]
    helix = lambda k: ca.sqrt((radius * (v[2 * k] - v[2 * k + 2])) ** 2 +
                              (v[2 * k + 1] - v[2 * k + 3]) ** 2)
    f = ca.norm_2(r[0] - p) + helix(0) + ca.norm_2(r[2] - r[1]) + helix(2) + ca.norm_2(q - r[3])
    shortest = minimize(f, v, [math.pi - 0.5, -0.03, math.pi / 2, -0.01, math.pi / 2, 0.01,
                               0.5, 0.03])
    straight = np.linalg.norm(q - p)
    assert ours > straight + 1e-4
    assert ours == pytest.approx(shortest, abs=1e-12)


def test_segment_over_a_sphere_then_a_cylinder_is_the_shortest_path():
    """Against Ipopt over the four tangent points, started from each surface's tangent
    points for the straight segment alone."""
    centre, axis, R_s, R_c = np.array([-0.1, 0.0, 0.0]), (0.1, 0.0), 0.04, 0.03
    p, q = np.array([-0.2, 0.01, 0.02]), np.array([0.2, 0.02, 0.06])
    sphere = RigidSphere("S", R_s, translation=centre)
    cylinder = RigidCylinder("C", R_c, 1.0, translation=(*axis, 0))
    points = FreePoints(2)
    ours = float(points.length_function(sphere, cylinder)(np.column_stack([p, q])))
    x0 = []
    for k, surface in enumerate((sphere, cylinder)):
        alone = surface.wrap_segment(points, ca.DM(p), ca.DM(q))
        for r in (np.array(ca.DM(alone.r1)).ravel(), np.array(ca.DM(alone.r2)).ravel()):
            if k == 0:
                d = (r - centre) / R_s
                x0 += [math.acos(d[2]), math.atan2(d[1], d[0])]
            else:
                x0 += [math.atan2(r[1] - axis[1], r[0] - axis[0]), r[2]]
    v = ca.SX.sym("v", 8)
    s1, s2 = on_sphere(centre, R_s, v[0], v[1]), on_sphere(centre, R_s, v[2], v[3])
    c1, c2 = on_cylinder(axis, R_c, v[4], v[5]), on_cylinder(axis, R_c, v[6], v[7])
    great_circle = R_s * ca.acos(ca.fmin(ca.dot(s1 - centre, s2 - centre) / R_s ** 2, 1))
    helix = ca.sqrt((R_c * (v[4] - v[6])) ** 2 + (v[5] - v[7]) ** 2)
    f = ca.norm_2(s1 - p) + great_circle + ca.norm_2(c1 - s2) + helix + ca.norm_2(q - c2)
    shortest = minimize(f, v, x0, box=0.5)
    assert ours > np.linalg.norm(q - p) + 1e-4
    assert ours == pytest.approx(shortest, abs=1e-10)


def test_moment_arms_over_two_surfaces_equal_minus_dl_dq():
    chain = HingeChain()
    arm, _ = chain.add_hinge("arm", None, (0.1, 0.0, 0.0))
    a = RigidCylinder("A", 0.03, 1.0, translation=(-0.1, 0.0, 0.0))
    b = RigidCylinder("B", 0.03, 1.0, arm)
    spring = MultiPointSpring("s", points=[PathPoint(None, (-0.2, 0.01, -0.05)),
                                           PathPoint(arm, (0.1, 0.015, 0.05))], wraps=[a, b])
    l = spring.path_length(chain)
    length, arms = chain.function(l), chain.function(moment_arms(l, chain.q))
    for q in (0.0, 0.3, -0.4):
        assert float(arms(q)) == pytest.approx(-central_difference(length, [q])[0], abs=1e-8)
    assert np.isfinite(float(arms(0.0)))


def test_bad_surfaces_are_rejected_with_clear_errors():
    with pytest.raises(ValueError, match="RigidCylinder.radius"):
        RigidCylinder("c", 0.0, 1.0)
    with pytest.raises(ValueError, match="RigidCylinder.length"):
        RigidCylinder("c", 1.0, -1.0)
    with pytest.raises(ValueError, match="quadrant must be about x or y"):
        RigidCylinder("c", 1.0, 1.0, quadrant="z")
    with pytest.raises(ValueError, match="quadrant must be 'all'"):
        RigidSphere("s", 1.0, quadrant="+-x")
    with pytest.raises(ValueError, match="rotation matrix"):
        RigidSphere("s", 1.0, rotation=np.ones((3, 3)))
    with pytest.raises(ValueError, match="RigidCylinder or RigidSphere"):
        MultiPointSpring("s").add_wrappable("cylinder")


# -- tangent points against OpenSim's wrap points ------------------------------------------------
@pytest.mark.parametrize("case", [c for c in DATA["cases"] if len(c["poses"][0]["points"]) == 2
                                  and c["surface"]["quadrant"] == "all"
                                  and c["surface"]["type"] != "ellipsoid"],
                         ids=lambda c: c["name"])
def test_tangent_points_match_opensims_wrap_points(case):
    """Sphere: the same tangent points.  Cylinder: the same points seen along the axis
    (OpenSim then slides them axially; the helix puts them at other heights)."""
    surface = surface_of(case["surface"])
    points = FreePoints(2)
    compared = 0
    for pose in case["poses"]:
        if not wrapped_in_opensim(pose):
            continue
        p1, p2 = (ca.DM(p) for p in pose["points"])
        result = surface.wrap_segment(points, p1, p2)
        ours = [np.array(ca.DM(r)).ravel() for r in (result.r1, result.r2)]
        theirs = [np.array(e["position"]) for e in pose["current_path"][1:3]]
        if case["surface"]["type"] == "cylinder":
            ours, theirs = ([local(case, r)[:2] for r in rs] for rs in (ours, theirs))
        for a, b in zip(ours, theirs):
            np.testing.assert_allclose(a, b, atol=1e-12)
        compared += 1
    assert compared >= 4


def test_conditional_point_inside_a_wrap_range():
    """The wrap is chosen among the segments of the active points only."""
    chain = HingeChain()
    _, switch = chain.add_hinge("switch")
    ends = [(-2.0, 0.5, 0.0), (0.0, 3.0, 0.0), (2.0, 0.4, 0.3)]
    cylinder = RigidCylinder("c", 1.0, 10.0)
    spring = MultiPointSpring("s", points=[
        PathPoint(None, ends[0]), ConditionalPathPoint(None, ends[1], switch, (0.0, 1.0)),
        PathPoint(None, ends[2])], wraps=[cylinder])
    length = chain.function(spring.path_length(chain))
    single = FreePoints(2)
    wrap = lambda a, b: float(single.length_function(cylinder)(np.array([ends[a], ends[b]]).T))
    via = np.linalg.norm(np.subtract(ends[1], ends[0])) + np.linalg.norm(
        np.subtract(ends[2], ends[1]))
    assert wrap(0, 2) > np.linalg.norm(np.subtract(ends[2], ends[0])) + 0.1
    assert float(length([0.5])) == pytest.approx(via, abs=1e-14)       # via point: no wrap
    assert float(length([1.5])) == pytest.approx(wrap(0, 2), abs=1e-14)


@pytest.mark.parametrize("surfaces", [
    [RigidCylinder("c", 1.0, 10.0)], [RigidCylinder("c", 1.0, 10.0, quadrant="x")],
    [RigidSphere("s", 1.0)], [RigidSphere("s", 1.0, quadrant="x")],
    [RigidCylinder("c", 1.0, 10.0), RigidSphere("t", 0.5, translation=(0, 0, 3))],
    [RigidSphere("s", 1.0), RigidCylinder("u", 0.5, 1.0, translation=(3, 0, 0))],
    [RigidEllipsoid("e", (1.0, 0.8, 1.2), quadrant="y")]],
    ids=["cylinder", "cylinder x", "sphere", "sphere x", "cylinder+sphere", "sphere+cylinder",
         "ellipsoid y"])
def test_degenerate_configurations_give_finite_lengths_and_derivatives(surfaces):
    """End points on the axis or at the centre, coincident, parallel to the axis,
    collinear with the centre: lengths and gradients stay finite (no NaN leaks from
    unselected branches)."""
    points = FreePoints(2)
    spring = MultiPointSpring("s", points=points.points, wraps=surfaces)
    l = spring.path_length(points)
    f = ca.Function("f", [points.x], [l, ca.jacobian(l, points.x)])
    for ends in ([[2, 0, 0], [2, 0, 1]], [[-2, 0, 0], [2, 0, 0]], [[0, -2, 0], [0, 2, 0]],
                 [[0, 0, 0], [2, 0, 0]], [[2, 0, 0], [2, 0, 0]], [[0, 0, -2], [0, 0, 2]],
                 [[3, 0, 0], [-3, 0, 3]]):
        length, gradient = f(np.array(ends, dtype=float).T)
        assert np.isfinite(float(length)) and np.all(np.isfinite(np.array(gradient))), ends


def test_wrapped_path_is_the_same_on_mx_kinematics():
    values = []
    for sym in (ca.SX, ca.MX):
        chain = HingeChain(sym)
        humerus, _ = chain.add_hinge("humerus")
        forearm, _ = chain.add_hinge("forearm", humerus, (0.0061, -0.2904, -0.0123))
        spring = MultiPointSpring("s", points=[
            PathPoint(None, (-0.05, -0.03, 0.0)), PathPoint(humerus, (-0.025, -0.15, 0.0)),
            PathPoint(forearm, (-0.0219, 0.0105, -0.0008))], wraps=[
            RigidCylinder("c", 0.018, 0.06, humerus, (0.0061, -0.2904, -0.0123), quadrant="-x"),
            RigidSphere("s", 0.01, forearm, (-0.01, 0.0, 0.0), quadrant="y")])
        l = spring.path_length(chain)
        assert isinstance(l, sym)
        f = ca.Function("f", [chain.q], [l, ca.jacobian(l, chain.q)])
        values.append([np.array(v) for q in ([0.3, 0.5], [0.3, 2.0]) for v in f(q)])
    for sx, mx in zip(*values):
        np.testing.assert_allclose(mx, sx, rtol=1e-14, atol=1e-15)


def test_inactive_surface_is_ignored():
    points = FreePoints(2)
    cylinder = RigidCylinder("c", 1.0, 10.0)
    x = np.array([[-2, 0.5, 0], [2, 0.5, 0]]).T
    assert float(points.length_function(cylinder)(x)) > 4.1
    cylinder.active = False
    assert float(points.length_function(cylinder)(x)) == pytest.approx(4.0, abs=1e-15)


@pytest.mark.parametrize("case", DATA["cases"][:10], ids=lambda c: c["name"])
def test_tangent_points_and_arc_add_up_to_the_wrapped_length(case):
    """|p1 - r1| + arc + |r2 - p2| = wrapped length, both ways round, on OpenSim's poses."""
    surface = surface_of(case["surface"])
    points = FreePoints(2)
    checked = 0
    for pose in case["poses"]:
        p1, p2 = (ca.DM(p) for p in pose["points"])
        result = surface.wrap_segment(points, p1, p2)
        if not bool(result.wraps):
            continue
        total = float(ca.norm_2(result.r1 - p1) + result.arc + ca.norm_2(p2 - result.r2))
        assert total == pytest.approx(float(result.wrapped), abs=1e-13)
        checked += 1
    assert checked >= 4


@pytest.mark.parametrize("surface", [
    RigidCylinder("c", 0.03, 0.2, quadrant="+x"), RigidSphere("s", 0.04, quadrant="-y")],
    ids=["cylinder", "sphere"])
def test_local_wrap_through_its_function_is_wrap_local(surface):
    """The function built once per geometry gives wrap_local's values, on SX
    (copied in) and MX (a call), and follows a change of the geometry."""
    rng = np.random.default_rng(3)
    p1, p2 = ca.SX.sym("p1", 3), ca.SX.sym("p2", 3)
    fields = ("straight", "wrapped", "mandatory", "forced", "r1", "r2", "arc")

    def values(wrap, a, b):
        return ca.Function("f", [a, b], [getattr(wrap, k) for k in fields])

    for _ in range(2):
        direct = values(surface.wrap_local(p1, p2), p1, p2)
        through = values(surface.local_wrap(p1, p2), p1, p2)
        m1, m2 = ca.MX.sym("m1", 3), ca.MX.sym("m2", 3)
        called = values(surface.local_wrap(m1, m2), m1, m2)
        assert through.n_instructions() == direct.n_instructions()
        for _ in range(20):
            a, b = rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.1, 0.1, 3)
            expected = [np.asarray(v) for v in direct(a, b)]
            for function in (through, called):
                for ours, theirs in zip(function(a, b), expected):
                    np.testing.assert_array_equal(np.asarray(ours), theirs)
        surface.radius *= 1.5                      # the cached function is rebuilt
