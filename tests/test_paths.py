"""Multi-point paths: fixed, conditional and moving points, Particles/FrameMarkers,
moment arms -dl/dq, materials acting along a path."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paths_support import HingeChain, central_difference
from symmuscle.materials import LinearAxialMaterial
from symmuscle.model import (ConditionalPathPoint, Constant, FrameMarker, LinearFunction,
                             MovingPathPoint, MultiPointMuscle, MultiPointSpring, Particle,
                             PathPoint, PolynomialFunction, moment_arms)
from symmuscle.model.axial_spring import AxialSpring, Muscle

ELBOW = (0.0061, -0.2904, -0.0123)


def planar_arm(sym=ca.SX):
    """Shoulder hinge at the origin, elbow hinge below it, both about z."""
    chain = HingeChain(sym)
    humerus, shoulder = chain.add_hinge("humerus", range=(-1.5708, 3.14159))
    forearm, elbow = chain.add_hinge("forearm", humerus, ELBOW, range=(0.0, 2.618))
    return chain, humerus, forearm, shoulder, elbow


def rot_z(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def world(q, body, location):
    """NumPy world position of a point on the planar arm (hand geometry)."""
    location = np.asarray(location, float)
    if body == "ground":
        return location
    if body == "humerus":
        return rot_z(q[0]) @ location
    return rot_z(q[0]) @ (np.asarray(ELBOW) + rot_z(q[1]) @ location)


def polyline(points):
    return sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:]))


# -- fixed points ---------------------------------------------------------------------
def test_fixed_point_path_length_matches_hand_geometry():
    chain, humerus, forearm, _, _ = planar_arm()
    spec = [("ground", (-0.03, 0.02, 0.0)), ("humerus", (0.02, -0.03, 0.0)),
            ("humerus", (0.025, -0.2, -0.005)), ("forearm", (0.0075, -0.048, 0.002))]
    frames = {"ground": None, "humerus": humerus, "forearm": forearm}
    spring = MultiPointSpring("BIClong", points=[PathPoint(frames[b], loc) for b, loc in spec])
    length = chain.function(spring.path_length(chain))
    for q in [(0.0, 0.0), (0.3, 1.5708), (-1.0, 2.5), (2.0, 0.2)]:
        expected = polyline([world(q, b, loc) for b, loc in spec])
        assert length(q) == pytest.approx(expected, abs=1e-14)


def test_moment_arms_equal_minus_dl_dq_by_finite_differences():
    chain, humerus, forearm, _, elbow = planar_arm()
    mover = MovingPathPoint(humerus, elbow, LinearFunction(-0.004, -0.016), -0.215, 0.002)
    spring = MultiPointSpring("m", points=[
        PathPoint(None, (-0.05, -0.03, 0.0)), PathPoint(humerus, (-0.025, -0.15, 0.01)), mover,
        PathPoint(forearm, (-0.0219, 0.0105, -0.0008))])
    l = spring.path_length(chain)
    length = chain.function(l)
    arms = chain.function(moment_arms(l, chain.q))
    for q in [(0.1, 0.4), (1.2, 2.0), (-0.7, 1.1)]:
        np.testing.assert_allclose(arms(q), -central_difference(length, q), atol=1e-9)


def test_particles_and_frame_markers_are_path_points():
    chain, humerus, _, _, _ = planar_arm()
    particle, marker = Particle("p", 1.0, 0.1, 0.2, 0.3), FrameMarker("m", 0.0, -0.1, 0.0)
    x = ca.SX.sym("x", 3)
    chain.set_point_position(particle, x)
    chain.set_point_position(marker, ca.DM([0.0, -0.1, 0.0]))
    spring = MultiPointSpring("s", points=[particle, PathPoint(humerus, (0.0, -0.2, 0.0)),
                                           marker])
    f = ca.Function("f", [x, chain.q], [spring.path_length(chain)])
    expected = np.linalg.norm(np.array([0.0, -0.2, 0.0]) - [0.1, 0.2, 0.3]) + 0.1
    assert float(f([0.1, 0.2, 0.3], [0.0, 0.0])) == pytest.approx(expected, abs=1e-15)


def test_path_is_an_mx_expression_on_mx_kinematics():
    chain, humerus, forearm, _, elbow = planar_arm(ca.MX)
    spring = MultiPointSpring("s", points=[
        PathPoint(humerus, (0.01, -0.1, 0.0)),
        ConditionalPathPoint(humerus, (0.014, -0.25, -0.004), elbow, (-1.0, 0.3)),
        PathPoint(forearm, (0.0, -0.02, 0.0))])
    l = spring.path_length(chain)
    assert isinstance(l, ca.MX)
    f = ca.Function("f", [chain.q], [l])
    sx_chain, sx_humerus, sx_forearm, _, sx_elbow = planar_arm()
    sx_spring = MultiPointSpring("s", points=[
        PathPoint(sx_humerus, (0.01, -0.1, 0.0)),
        ConditionalPathPoint(sx_humerus, (0.014, -0.25, -0.004), sx_elbow, (-1.0, 0.3)),
        PathPoint(sx_forearm, (0.0, -0.02, 0.0))])
    g = sx_chain.function(sx_spring.path_length(sx_chain))
    for q in [(0.2, 0.1), (0.2, 1.0)]:
        assert float(f(q)) == pytest.approx(float(g(q)), abs=1e-15)


# -- conditional points -------------------------------------------------------------------
def bra_path():
    chain, humerus, forearm, _, elbow = planar_arm()
    a, via, b = (0.0068, -0.1739, -0.0036), (0.014, -0.25, -0.004), (-0.0032, -0.0239, 0.0009)
    spring = MultiPointSpring("BRA", points=[
        PathPoint(humerus, a), ConditionalPathPoint(humerus, via, elbow, (-1.0, 0.3)),
        PathPoint(forearm, b)])
    return chain, spring, a, via, b


@pytest.mark.parametrize("elbow, active", [
    (0.3 + 0.9e-5, True), (0.3 + 1.1e-5, False), (-1.0 - 0.9e-5, True),
    (-1.0 - 1.1e-5, False), (0.0, True), (1.5, False)])
def test_conditional_point_switches_with_opensims_tolerance(elbow, active):
    chain, spring, a, via, b = bra_path()
    length = chain.function(spring.path_length(chain))
    q = (0.4, elbow)
    points = [world(q, "humerus", a)] + ([world(q, "humerus", via)] if active else []) + \
        [world(q, "forearm", b)]
    assert length(q) == pytest.approx(polyline(points), abs=1e-15)


def test_consecutive_and_end_conditional_points():
    chain, humerus, forearm, shoulder, elbow = planar_arm()
    locations = [(0.0, 0.0, 0.1), (0.0, -0.1, 0.0), (0.02, -0.2, 0.0), (0.0, -0.3, 0.0),
                 (0.0, -0.4, 0.05)]
    ranges = [(0.0, 1.0), None, (0.5, 1.5), (1.0, 2.0), (-1.0, 0.5)]
    points = [PathPoint(humerus, loc) if r is None else
              ConditionalPathPoint(humerus, loc, elbow, r) for loc, r in zip(locations, ranges)]
    spring = MultiPointSpring("s", points=points)
    length = chain.function(spring.path_length(chain))
    for e in np.linspace(-0.5, 2.5, 13):
        kept = [np.asarray(loc) for loc, r in zip(locations, ranges)
                if r is None or r[0] - 1e-5 <= e <= r[1] + 1e-5]
        assert length((0.0, e)) == pytest.approx(polyline(kept), abs=1e-15), e


# -- moving points ------------------------------------------------------------------------
def test_moving_point_follows_its_functions_and_is_clamped_to_the_range():
    chain, humerus, forearm, _, elbow = planar_arm()
    fx, fy = LinearFunction(-0.004, -0.016), PolynomialFunction([0.01, 0.0, -0.215])
    mover = MovingPathPoint(humerus, elbow, fx, fy, Constant(0.002))
    insertion = (-0.0219, 0.0105, -0.0008)
    spring = MultiPointSpring("TRIlat", points=[mover, PathPoint(forearm, insertion)])
    length = chain.function(spring.path_length(chain))
    for e, clamped in [(0.5, 0.5), (2.0, 2.0), (3.0, 2.618), (-0.4, 0.0)]:
        local = np.array([-0.004 * clamped - 0.016, 0.01 * clamped ** 2 - 0.215, 0.002])
        q = (0.3, e)
        expected = np.linalg.norm(world(q, "forearm", insertion) - world(q, "humerus", local))
        assert length(q) == pytest.approx(expected, abs=1e-15)


def test_moving_point_needs_a_coordinate_with_a_range():
    with pytest.raises(ValueError, match="MovingPathPoint.coordinate must have a range"):
        MovingPathPoint(None, object(), 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="MovingPathPoint.fy"):
        MovingPathPoint(None, planar_arm()[4], 0.0, "y", 0.0)


# -- functions ------------------------------------------------------------------------------
def test_path_functions_match_opensims_definitions():
    assert PolynomialFunction([1, 2, 3])(2.0) == 11.0  # x^2 + 2x + 3
    assert PolynomialFunction([1, 2, 3]).derivative(2.0) == 6.0
    assert LinearFunction(2.0, -1.0)(3.0) == 5.0
    assert LinearFunction().slope == 1.0 and LinearFunction().intercept == 0.0
    assert Constant(0.25)(7.0) == 0.25 and Constant(0.25).derivative(7.0) == 0.0
    np.testing.assert_allclose(PolynomialFunction([1, 0, 0])(np.array([1.0, 2.0])), [1, 4])
    with pytest.raises(ValueError, match="LinearFunction.slope"):
        LinearFunction(float("nan"))
    with pytest.raises(ValueError, match="at least one"):
        PolynomialFunction([])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=1, max_size=6), st.floats(-3, 3))
def test_polynomial_derivative_matches_ad_and_values_match_numpy(coefficients, x):
    f = PolynomialFunction(coefficients)
    assert f(x) == pytest.approx(np.polyval(coefficients, x), rel=1e-12, abs=1e-9)
    s = ca.SX.sym("s")
    ad = float(ca.Function("d", [s], [ca.jacobian(f(s), s)])(x))
    assert f.derivative(x) == pytest.approx(ad, rel=1e-12, abs=1e-9)


# -- springs and muscles ---------------------------------------------------------------------
def test_every_material_acts_along_the_path():
    chain, humerus, forearm, _, elbow = planar_arm()
    muscle = MultiPointMuscle("m", 0.1, points=[PathPoint(humerus, (0, -0.1, 0)),
                                                PathPoint(forearm, (0, -0.1, 0))])
    assert isinstance(muscle, Muscle) and isinstance(muscle, MultiPointSpring)
    assert type(muscle.material).__name__ == "SimpleAxialMuscle"
    spring = MultiPointSpring("s", 0.1, LinearAxialMaterial(100.0, 2.0),
                              points=muscle.points)
    assert isinstance(spring, AxialSpring)
    l = spring.path_length(chain)
    tension, rows = spring.tension(l, 0.5, 0.0)
    f = chain.function(tension)
    lq = float(chain.function(l)((0.0, 0.7)))
    assert f((0.0, 0.7)) == pytest.approx(100.0 * (lq - 0.1) + 2.0 * 0.5)
    assert rows == []
    assert muscle.get_first_point() is muscle.points[0]
    assert muscle.get_second_point() is muscle.points[-1]


def test_bad_paths_are_rejected_with_clear_errors():
    chain, humerus, _, _, elbow = planar_arm()
    with pytest.raises(ValueError, match="at least 2 points"):
        MultiPointSpring("s", points=[PathPoint(humerus, (0, 0, 0))]).path_length(chain)
    with pytest.raises(ValueError, match="a path point must be"):
        MultiPointSpring("s").add_point((0, 0, 0))
    point = PathPoint(humerus, (0, 0, 0))
    with pytest.raises(ValueError, match="already on the path"):
        MultiPointSpring("s", points=[point, point])
    with pytest.raises(ValueError, match="PathPoint.location"):
        PathPoint(humerus, (0, 0))
    with pytest.raises(ValueError, match="ConditionalPathPoint.range"):
        ConditionalPathPoint(humerus, (0, 0, 0), elbow, (1.0, 0.0))
