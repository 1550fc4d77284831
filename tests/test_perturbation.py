"""Every constant of a curve law matters: the laws against the oracles of
tests/reference.py next to each break point (where two branches nearly agree,
so that a threshold moved by 1e-5 relative changes the value only there) and
with their default arguments.  ``tools/perturb_constants.py`` checks that
moving any constant of a curve module by 1e-5 relative fails some test."""

import pytest

from symmuscle.curves import blemker, millard2012, thelen2003

import reference as ref

#: Relative offsets around each break point: inside the window a 1e-5 relative
#: move of the threshold flips the branch.
OFFSETS = (-3e-6, -1e-7, 0.0, 1e-7, 3e-6)


def near(points):
    return [b * (1 + d) if b else d for b in points for d in OFFSETS]


def assert_same(law, oracle, x):
    assert law(x) == pytest.approx(oracle(x), rel=1e-13, abs=1e-300), x


@pytest.mark.parametrize("x", near([0.4, 0.6, 1.0, 1.4, 1.6]))
def test_blemker_active_curve_at_its_break_points(x):
    assert_same(blemker.active_force_length, ref.blemker_active, x)
    assert_same(lambda v: blemker.active_force_length(2 * v, 2.0), ref.blemker_active, x)


@pytest.mark.parametrize("x", near([1.0, 1.4]) + [0.9, 1.2, 1.8, 2.5])
def test_blemker_passive_curve_with_its_defaults(x):
    # ArtiSynth's defaults: lopt 1, lmax 1.4, P1 0.05, P2 6.6
    assert_same(blemker.passive_force_length, ref.blemker_passive, x)


@pytest.mark.parametrize("x", near([1.0]) + [1.3, 1.8])
def test_thelen_passive_curve_at_its_break_point(x):
    assert_same(thelen2003.passive_force_length, ref.thelen_passive, x)


@pytest.mark.parametrize("e0", [0.04, 0.033])
def test_thelen_tendon_curve_at_its_break_points(e0):
    e_toe = 99 * e0 * 2.718281828459045 ** 3 / (166 * 2.718281828459045 ** 3 - 67)
    for x in near([1.0, 1.0 + e_toe]):
        assert thelen2003.tendon_force_length(x, e0) == pytest.approx(
            ref.thelen_tendon(x, e0), rel=1e-12, abs=1e-300), x


@pytest.mark.parametrize("a", [0.0, 0.4, 1.0])
def test_thelen_force_velocity_at_its_break_points(a):
    alpha = 0.25 + 0.75 * a
    beta = alpha * 0.4 / 5.0
    v_high = beta * (1.386 - 1) / (1.4 - 1.386)
    for v in near([-alpha, 0.0, v_high]):
        assert thelen2003.force_velocity(v, a) == pytest.approx(
            ref.thelen_force_velocity(v, a), rel=1e-13, abs=1e-300), v


MILLARD = [(millard2012.active_force_length, ref.millard_active,
            ref.MILLARD_ACTIVE_FORCE_LENGTH_KNOTS),
           (millard2012.passive_force_length, ref.millard_passive,
            ref.MILLARD_PASSIVE_FORCE_LENGTH_KNOTS),
           (millard2012.force_velocity, ref.millard_force_velocity,
            ref.MILLARD_FORCE_VELOCITY_KNOTS),
           (millard2012.tendon_force_length, ref.millard_tendon,
            ref.MILLARD_TENDON_FORCE_LENGTH_KNOTS)]


@pytest.mark.parametrize("law, oracle, knots", MILLARD)
def test_millard_curves_next_to_every_knot(law, oracle, knots):
    for x in near([k[0] for k in knots]):
        assert_same(law, oracle, x)


def _perturb_tool():
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "tools" / "perturb_constants.py"
    spec = importlib.util.spec_from_file_location("perturb_constants", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module                 # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_perturbation_tool_finds_the_constants_and_changes_one_at_a_time():
    tool = _perturb_tool()
    found = tool.literals("curves/thelen2003.py")
    constants = {p.text for p, _, reason in found if not reason}
    assert {"0.33", "3.0", "99.0", "166.0", "67.0", "0.67", "0.45", "0.99"} <= constants
    reasons = {p.text: reason for p, _, reason in tool.literals("curves/hermite.py") if reason}
    assert reasons["0"] == "zero" and reasons["1"] in ("index", "zero")
    perturbation, node, _ = next(item for item in found if item[0].text == "0.33")
    source = tool.perturbed_source("curves/thelen2003.py", node)
    original = (tool.ROOT / "symmuscle" / "curves" / "thelen2003.py").read_text()
    changed = [(a, b) for a, b in zip(original.splitlines(), source.splitlines()) if a != b]
    assert changed == [("TOE_FORCE = 0.33", f"TOE_FORCE = {0.33 * (1 + 1e-5)!r}")]
    assert set(tool.TARGETS) >= {"curves/millard2012.py", "curves/thelen2003.py",
                                 "curves/degroote2016.py", "curves/blemker.py",
                                 "curves/hermite.py", "activation.py"}
