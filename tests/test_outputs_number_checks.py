"""One number check (points.checked_number) for springs, coordinates, coordinate
forces and actuators: strings, booleans, NaN and out-of-range values are
refused with the parameter's name and range, and nothing is changed."""

import math

import pytest

from symmuscle.model import AxialSpring, CoordinateLimitForce, Muscle
from symmuscle.model.actuators import PointToPointActuator
from symmuscle.model.coordinates import Coordinate
from symmuscle.model.points import Particle, checked_number, finite_number, positive_number

BAD_TYPES = ["1.5", b"1", True, False, None, [1.0], math.nan]


@pytest.mark.parametrize("bad", BAD_TYPES)
def test_strings_booleans_and_nan_are_refused_everywhere(bad):
    c = Coordinate("q")
    for check in (lambda: finite_number(bad, "x"), lambda: positive_number(bad, "x"),
                  lambda: checked_number(bad, "x", 0)):
        with pytest.raises(ValueError, match=r"x must be a number in"):
            check()
    with pytest.raises(ValueError, match=r"Coordinate 'q' default_value must be a number"):
        c.set_default_value(bad)
    assert c.default_value == 0.0
    with pytest.raises(ValueError, match=r"CoordinateLimitForce.stiffness must be a number "
                                         r"in \[0, inf\)"):
        CoordinateLimitForce(c, bad)
    with pytest.raises(ValueError, match=r"rest_length must be a number in \(-inf, inf\)"):
        AxialSpring("s", bad)
    with pytest.raises(ValueError, match=r"optimal_force must be a number in \(0, inf\)"):
        PointToPointActuator(Particle("a", 1, 0, 0, 0), Particle("b", 1, 1, 0, 0), bad)
    muscle = Muscle("m")
    muscle.set_excitation(0.5)
    with pytest.raises(ValueError, match="excitation must be a number"):
        muscle.set_excitation(bad)
    assert muscle.get_excitation() == 0.5
    if bad is not None:
        with pytest.raises(ValueError, match=r"muscle_length must be a number in \[0, inf\)"):
            muscle.set_muscle_length(bad)


@pytest.mark.parametrize("check, value, message", [
    (lambda v: checked_number(v, "stiffness", 0), -1.0, r"stiffness must be in \[0, inf\)"),
    (lambda v: checked_number(v, "stiffness", 0), math.inf, r"stiffness must be in \[0, inf\)"),
    (lambda v: positive_number(v, "radius"), 0.0, r"radius must be in \(0, inf\)"),
    (lambda v: finite_number(v, "value"), -math.inf, r"value must be in \(-inf, inf\)"),
    (lambda v: CoordinateLimitForce(Coordinate("q"), 1.0, transition=v), 0,
     r"CoordinateLimitForce.transition must be in \(0, inf\), got 0"),
    (lambda v: CoordinateLimitForce(Coordinate("q"), 1.0, damping=v), -0.1,
     r"CoordinateLimitForce.damping must be in \[0, inf\)"),
    (lambda v: Muscle("m").set_muscle_length(v), -0.1, r"muscle_length must be in \[0, inf\)"),
    (lambda v: Muscle("m").set_excitation(v), math.inf, r"excitation must be in"),
])
def test_out_of_range_numbers_name_the_range(check, value, message):
    with pytest.raises(ValueError, match=message):
        check(value)


def test_real_numbers_pass_unchanged():
    import numpy as np

    assert checked_number(np.float32(0.25), "x", 0) == 0.25
    assert checked_number(np.array([2]), "x", 0, low_open=True) == 2.0
    assert checked_number(0, "x", 0) == 0.0
    assert positive_number(3, "x") == 3.0
    assert CoordinateLimitForce(Coordinate("q"), 0, damping=0).stiffness == 0.0
    muscle = Muscle("m")
    muscle.set_excitation(7)
    assert muscle.get_excitation() == 1.0          # clamped, as ArtiSynth does
    muscle.set_muscle_length(0)
    assert muscle.get_muscle_length() == 0.0
