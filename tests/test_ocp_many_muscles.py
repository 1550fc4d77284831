"""The static-optimization guess for many muscles (``ocp.static_guess``): on
the star model (a particle pulled by four Millard2012 muscles at 0, 90, 180
and 270 degrees and a 200 N/m spring from -x), held still at x = 1 cm, the
spring pulls with 200 N/m x 0.01 m = 2 N towards -x, and least squares
excitation puts all of it on the muscle at +x."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
from bench_ocp_scaling import star_model  # noqa: E402

from ocp import OptimalControlProblem, StaticGuessError  # noqa: E402
from ocp.static_guess import static_optimization_guess  # noqa: E402

HOLD = 0.01          # m, the held x position


def held_problem(muscles=4, intervals=4):
    problem = OptimalControlProblem(star_model(muscles).dae(), t_final=0.5,
                                    intervals=intervals)
    for state in ("position", "velocity"):
        for coordinate in "xyz":
            value = HOLD if (state, coordinate) == ("position", "x") else 0.0
            problem.set_guess(f"mass.{state}.{coordinate}", value)
    return problem


def output(problem, name, guess, k):
    """Output ``name`` of the DAE at sample ``k`` of the guess (all at rest)."""
    dae = problem.dae
    x = np.array([guess.values[n][k] if n in guess.values else problem.guesses[n][1][0]
                  for n in dae.state_names])
    u = np.array([guess.values[n][k] for n in dae.input_names])
    function = dae.output_function([name])
    return float(function(np.zeros(dae.nx), x, np.zeros(dae.nz), u,
                          problem.parameter_values, guess.times[k]))


def test_held_still_the_muscle_at_plus_x_carries_the_spring():
    problem = held_problem()
    guess = problem.guess_from_static_optimization()
    assert guess.success and len(guess.times) == 9           # two per interval, plus one
    spring = 200.0 * (math.hypot(0.3 + HOLD, 0.0) - 0.3)      # 2 N
    slant = HOLD / math.hypot(HOLD, 0.3)     # the y muscles' pull along -x, per newton
    for k in range(len(guess.times)):
        force = [output(problem, f"m{i}.force", guess, k) for i in range(4)]
        # the x balance of the held mass: the excited muscle at +x against the
        # spring and the unexcited muscles' passive tension
        assert force[0] - force[2] - slant * (force[1] + force[3]) == pytest.approx(
            spring, rel=1e-7)
        assert force[0] > spring
        for i in (1, 2, 3):      # the others: no excitation (interior point: > 0)
            assert 0 <= guess.values[f"m{i}.excitation"][k] < 1e-5
    assert np.ptp(guess.values["m0.excitation"]) < 1e-6      # constant while held
    assert guess.values["m0.excitation"][0] > 1e-3
    # the guesses are set on the problem: the OCP starts there
    times, values = problem.guesses["m0.muscle_length"]
    assert values == pytest.approx(guess.values["m0.muscle_length"], abs=0)


def test_the_share_is_symmetric_about_the_x_axis():
    """The muscles at +y and -y are mirror images: equal excitations."""
    problem = held_problem()
    guess = problem.guess_from_static_optimization()
    u1, u3 = guess.values["m1.excitation"], guess.values["m3.excitation"]
    assert np.max(np.abs(u1 - u3)) < 1e-6                     # symmetric about the x axis


def test_bad_motion_and_samples_are_refused():
    problem = held_problem()
    with pytest.raises(ValueError, match="motion must name states; 'm0.excitation'"):
        problem.guess_from_static_optimization(motion=["m0.excitation"])
    with pytest.raises(ValueError, match="samples must be an integer >= 2"):
        problem.guess_from_static_optimization(samples=1)
    bare = OptimalControlProblem(star_model(2).dae(), t_final=0.5,
                                 intervals=2)
    with pytest.raises(ValueError, match="needs the guessed motion"):
        bare.guess_from_static_optimization()
    with pytest.raises(ValueError, match="'mass.position.x' has no guess"):
        bare.guess_from_static_optimization(motion=["mass.position.x"])


def test_a_failed_static_optimization_sets_nothing():
    problem = held_problem()
    before = dict(problem.guesses)
    with pytest.raises(StaticGuessError, match="did not succeed") as error:
        static_optimization_guess(problem, max_iterations=1)
    assert problem.guesses == before
    assert "m0.excitation" in error.value.result.values      # the last iterate


def test_set_guess_samples_also_guess_the_rate():
    problem = OptimalControlProblem(star_model(2).dae(), t_final=1.0,
                                    intervals=4)
    t = np.linspace(0, 1, 201)
    problem.set_guess("mass.position.x", 0.01 * np.sin(2 * np.pi * t), t)
    built = problem.build()
    names = problem.dae.state_names
    x_index, v_index = names.index("mass.position.x"), names.index("mass.velocity.x")
    offset, checked = 0, 0
    for kind, symbol, tau in built["blocks"]:
        if kind == "xdot":
            rate = built["w0"][offset:offset + symbol.numel()]
            exact = 0.01 * 2 * np.pi * np.cos(2 * np.pi * tau)
            # central differences of the samples inside (error ~ dt^2 x''' / 6 = 1e-5),
            # one-sided at the ends
            assert rate[x_index] == pytest.approx(exact, abs=5e-5 if 0 < tau < 1 else 2e-3)
            assert rate[v_index] == 0.0                      # no guess: no rate
            checked += 1
        offset += symbol.numel()
    assert checked == 9
