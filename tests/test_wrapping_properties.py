"""Properties of the wrap geometry for random end points (hypothesis): symmetry,
invariance, the geodesic is the shortest path over the surface, and moment arms
-dl/dq on the arm's wrapping triceps."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from paths_support import HingeChain, central_difference
from symmuscle.model import (MultiPointSpring, Particle, PathPoint, RigidCylinder, RigidSphere,
                             moment_arms)

RADIUS = 0.05


def segment_length(surface):
    """f(p1, p2) -> length of the segment wrapped over ``surface``."""
    points = [Particle("a"), Particle("b")]
    x = ca.SX.sym("x", 3, 2)

    class Kinematics:
        def frame_pose(self, frame):
            return ca.SX.zeros(3), ca.SX.eye(3)

        def point_position(self, point):
            return x[:, 0] if point is points[0] else x[:, 1]

    spring = MultiPointSpring("s", points=points, wraps=[surface])
    f = ca.Function("f", [x], [spring.path_length(Kinematics())])
    return lambda p1, p2: float(f(np.column_stack([p1, p2])))


QUADRANTS = ["all", "x", "-x", "y", "-y"]
CYLINDERS = {q: segment_length(RigidCylinder("c", RADIUS, 10.0, quadrant=q)) for q in QUADRANTS}
SPHERES = {q: segment_length(RigidSphere("s", RADIUS, quadrant=q)) for q in QUADRANTS + ["-z"]}


def outside_point(distance, angle, height):
    return np.array([distance * math.cos(angle), distance * math.sin(angle), height])


coordinates = st.tuples(st.floats(1.05 * RADIUS, 4 * RADIUS), st.floats(-math.pi, math.pi),
                        st.floats(-0.1, 0.1))


@settings(max_examples=60, deadline=None)
@given(coordinates, coordinates, st.sampled_from(QUADRANTS), st.booleans())
def test_length_is_symmetric_and_never_shorter_than_the_chord(c1, c2, quadrant, sphere):
    # off the quadrant planes, where the side may flip (a jump by design)
    assume(all(abs(math.sin(2 * c[1])) > 1e-6 for c in (c1, c2)))
    p1, p2 = outside_point(*c1), outside_point(*c2)
    assume(np.linalg.norm(p2 - p1) > 1e-6)
    length = (SPHERES if sphere else CYLINDERS)[quadrant]
    assert length(p1, p2) == pytest.approx(length(p2, p1), abs=1e-12)
    assert length(p1, p2) >= np.linalg.norm(p2 - p1) - 1e-15


@settings(max_examples=40, deadline=None)
@given(coordinates, coordinates, st.floats(-math.pi, math.pi), st.floats(-0.2, 0.2))
def test_unconstrained_lengths_are_invariant_about_and_along_the_axis(c1, c2, turn, shift):
    p1, p2 = outside_point(*c1), outside_point(*c2)
    turned = [outside_point(c[0], c[1] + turn, c[2]) for c in (c1, c2)]
    moved = [outside_point(c[0], c[1] + turn, c[2] + shift) for c in (c1, c2)]
    assert CYLINDERS["all"](*moved) == pytest.approx(CYLINDERS["all"](p1, p2), abs=1e-12)
    assert SPHERES["all"](*turned) == pytest.approx(SPHERES["all"](p1, p2), abs=1e-12)


@st.composite
def wrapping_pairs(draw):
    """Two end points whose straight segment crosses the cylinder: their angular
    separation about the axis exceeds the sum of their tangent angles."""
    c1 = draw(coordinates)
    d2, z2 = draw(st.floats(1.05 * RADIUS, 4 * RADIUS)), draw(st.floats(-0.1, 0.1))
    seen = math.acos(RADIUS / c1[0]) + math.acos(RADIUS / d2)
    separation = seen + draw(st.floats(0.02, 0.98)) * (2 * math.pi - 2 * seen)
    return c1, (d2, c1[1] + separation, z2)


@settings(max_examples=40, deadline=None)
@given(wrapping_pairs(),
       st.lists(st.tuples(st.floats(0, 1), st.floats(-0.05, 0.05), st.floats(0, 1),
                          st.floats(-0.05, 0.05)), min_size=5, max_size=5))
def test_cylinder_geodesic_is_shorter_than_any_other_path_over_the_surface(pair, changes):
    """Paths p1 -> r1 -> helix -> r2 -> p2 through other surface points that each end
    point sees (angle within its tangent angle), winding the same way round, are never
    shorter than the closed-form wrap."""
    c1, c2 = pair
    p1, p2 = outside_point(*c1), outside_point(*c2)
    ours = CYLINDERS["all"](p1, p2)
    assume(ours > np.linalg.norm(p2 - p1) + 1e-9)          # the segment wraps
    a, b = p1[:2], p2[:2]
    turn = 1.0 if a[0] * b[1] - a[1] * b[0] > 0 else -1.0
    alpha1, alpha2 = math.acos(RADIUS / np.linalg.norm(a)), math.acos(RADIUS / np.linalg.norm(b))
    psi1 = math.atan2(a[1], a[0]) + turn * alpha1
    psi2 = math.atan2(b[1], b[0]) - turn * alpha2
    wrap = (turn * (psi2 - psi1)) % (2 * math.pi)
    for back1, dz1, back2, dz2 in changes:
        # move the tangent points back towards their end points, still on the surface
        start, sweep = psi1 - turn * back1 * alpha1, wrap + back1 * alpha1 + back2 * alpha2
        r1 = outside_point(RADIUS, start, p1[2] + dz1)
        r2 = outside_point(RADIUS, start + turn * sweep, p2[2] + dz2)
        other = np.linalg.norm(r1 - p1) + math.hypot(RADIUS * sweep, r2[2] - r1[2]) + \
            np.linalg.norm(p2 - r2)
        assert other >= ours - 1e-12


ELBOW = (0.0061, -0.2904, -0.0123)


def triceps():
    chain = HingeChain()
    humerus, _ = chain.add_hinge("humerus", range=(-1.5708, 3.14159))
    forearm, _ = chain.add_hinge("forearm", humerus, ELBOW, range=(0.0, 2.618))
    cylinder = RigidCylinder("TRI_wrap", 0.018, 0.06, humerus, translation=ELBOW, quadrant="-x")
    spring = MultiPointSpring("TRIlong", points=[
        PathPoint(None, (-0.05, -0.03, 0.0)), PathPoint(humerus, (-0.025, -0.15, 0.0)),
        PathPoint(forearm, (-0.0219, 0.0105, -0.0008))], wraps=[cylinder])
    l = spring.path_length(chain)
    return chain.function(l), chain.function(moment_arms(l, chain.q))


LENGTH, ARMS = triceps()


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.5, 3.1), st.floats(0.0, 2.6))
def test_triceps_moment_arms_are_minus_dl_dq_over_the_whole_range(shoulder, elbow):
    q = (shoulder, elbow)
    np.testing.assert_allclose(ARMS(q), -central_difference(LENGTH, q), atol=2e-8)
