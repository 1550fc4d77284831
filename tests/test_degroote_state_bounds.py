"""Default optimal-control bounds of De Groote's tendon-force state: the
state stays where the tendon curve's inverse is defined and its stiffness
at least 5 % of the slack value, and a problem whose optimum lies inside
them reaches it unchanged."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_scaling import circle_problem, star_model  # noqa: E402

from symmuscle.curves import degroote2016  # noqa: E402
from symmuscle.materials.degroote2016 import TENDON_FORCE_STATE_BOUNDS  # noqa: E402

STATES = [f"m{i}.normalized_tendon_force" for i in range(3)]


def test_the_bounds_keep_the_tendon_stiffness_above_five_percent_of_slack():
    lower, upper = TENDON_FORCE_STATE_BOUNDS
    assert (lower, upper) == pytest.approx((-0.19, 5.0), abs=1e-15)
    strain = 0.049
    k = degroote2016.tendon_shape(strain)
    c1, _, c3 = degroote2016.TENDON_C

    def stiffness(ft):      # dfT/dltn at the tendon length of force ft
        ltn = float(degroote2016.tendon_force_length_inverse(ft, strain))
        return c1 * k * math.exp(k * (ltn - 1.0))

    assert stiffness(lower) == pytest.approx(0.05 * stiffness(0.0), rel=1e-12)
    assert float(degroote2016.tendon_force_length(
        float(degroote2016.tendon_force_length_inverse(lower, strain)), strain)) == \
        pytest.approx(lower, abs=1e-14)
    with np.errstate(all="ignore"):     # -c3 is where the inverse ends
        assert not np.isfinite(float(degroote2016.tendon_force_length_inverse(-c3, strain)))


def test_the_model_dae_carries_them_as_defaults():
    dae = star_model(3, "degroote").dae()
    assert dae.state_bounds == {name: TENDON_FORCE_STATE_BOUNDS for name in STATES}
    assert star_model(3, "millard").dae().state_bounds == {}     # muscle lengths: none
    problem = circle_problem(3, 4, muscle="degroote")
    assert problem.bounds[STATES[0]] == TENDON_FORCE_STATE_BOUNDS
    problem.set_bounds(STATES[0], 0.0, 5.0)                       # Moco's, by hand
    assert problem.bounds[STATES[0]] == (0.0, 5.0)
    lbw, ubw = (problem.build()[key] for key in ("lbw", "ubw"))
    assert -0.19 in lbw and 0.0 in lbw and 5.0 in ubw


def test_an_optimum_inside_the_bounds_is_unchanged():
    """The 3-muscle De Groote star on 10 intervals (optimum 3.2122e-5, its
    tendon forces above -0.19): the same optimum with the default bounds as
    with the state unbounded.  The unbounded problem starts from the bounded
    optimum: from the default guess its iterates can step below the tendon
    curve's inverse (ft < -0.2, NaN residuals; why the bounds exist), and
    whether they do depends on rounding."""
    bounded = circle_problem(3, 10, muscle="degroote").solve(quiet=True, tolerance=1e-8)
    problem = circle_problem(3, 10, muscle="degroote")
    for name in STATES:
        problem.set_bounds(name, None, None)
    free = problem.solve(initial_guess=bounded, quiet=True, tolerance=1e-8)
    assert bounded.success and free.success
    assert free.objective == pytest.approx(3.2122e-5, rel=1e-4)
    # to the optimality tolerance: 1e-8 on the gradient of the objective
    # scaled by the 10 intervals (3.2e-4), 1.2e-6 relative apart
    assert bounded.objective == pytest.approx(free.objective, rel=1e-5)
    assert min(np.min(free[name]) for name in STATES) > TENDON_FORCE_STATE_BOUNDS[0]
    for name, tolerance in [(name, 1e-4) for name in STATES] + [
            ("mass.position.x", 1e-7), ("mass.position.y", 1e-7)]:
        assert np.max(np.abs(bounded[name] - free[name])) < tolerance
