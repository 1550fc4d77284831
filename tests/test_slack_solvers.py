"""The material layer's solvers (equilibrium_solve, equilibrium_stepping) treat
NaN as failure: no fallback or bracket test lets a NaN residual return a length."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle.materials.equilibrium_solve import GTOL, RootSolveError, find_muscle_length

L, T, LO = 1.0, 0.5, 0.5


@pytest.mark.parametrize("where", ["bottom", "top"])
@pytest.mark.parametrize("l", [0.4, 1.0])     # slack (l <= T) and taut totals
def test_nan_at_an_end_of_the_bracket_raises(where, l):
    def g(lm):
        nan_here = lm == 0.0 if where == "bottom" else lm == l - T
        return math.nan if nan_here else lm - 0.2

    if where == "top" and l <= T:
        assert find_muscle_length(g, l, T, LO) == 0.0   # slack: lm = 0, G(l - T) unused
        return
    with pytest.raises(RootSolveError, match="NaN"):
        find_muscle_length(g, l, T, LO)


@settings(max_examples=60, deadline=None)
@given(root=st.floats(0.01, 0.49), hole=st.floats(0.0, 0.5), width=st.floats(1e-3, 0.2))
def test_a_nan_region_never_gives_a_length_with_a_nan_residual(root, hole, width):
    """G = lm - root, NaN on [hole, hole + width]: either the root (where G is
    finite) or RootSolveError."""
    def g(lm):
        return math.nan if hole <= lm <= hole + width else lm - root

    try:
        lm = find_muscle_length(g, L, T, LO)
    except RootSolveError as error:
        assert "NaN" in str(error)
        return
    assert math.isfinite(g(lm)) and abs(g(lm)) <= max(GTOL, 1e-8 * (T + LO))
    assert lm == pytest.approx(root, abs=1e-8)


@pytest.mark.parametrize("name, value", [("fibre_damping", math.inf)])
def test_stepping_with_an_infinite_property_raises(name, value):
    m = sm.Millard2012AxialMuscle(10.0, LO, T, 0.3)
    try:
        setattr(m, name, value)
    except ValueError:
        return      # refused as a property: fine too
    with pytest.raises(RootSolveError, match="NaN"):
        m.compute_f(1.0, 0.0, 0.0, 1.0)


def test_stepping_with_an_infinite_force_scale_raises():
    m = sm.Millard2012AxialMuscle(10.0, LO, T, 0.3)
    try:
        m.max_iso_force = math.inf
    except ValueError:
        return      # refused as a property: fine too
    with pytest.raises(RootSolveError, match="non-finite"):
        m.compute_f(1.0, 0.0, 0.0, 1.0)


def test_stepping_refuses_a_nan_residual_and_keeps_its_state():
    """A tendon curve that is NaN beyond 3 % strain (so at lm = 0)."""

    class BrokenTendon(sm.Millard2012AxialMuscle):
        def tendon_force_length(self, ltn):
            import casadi as ca
            return ca.if_else(ltn > 1.03, ca.DM.nan(), super().tendon_force_length(ltn))

    m = BrokenTendon(10.0, LO, T, 0.3)
    m.set_muscle_length(0.45)
    with pytest.raises(RootSolveError):
        m.compute_f(1.2, 0.0, 0.0, 1.0)
    assert m.get_muscle_length() == 0.45
