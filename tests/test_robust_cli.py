"""Robustness of the command line: bad numbers and unusable output directories
are usage errors (exit status 2, naming the option) found before any work, not
Python tracebacks after it."""

import argparse
import math
import subprocess
import sys
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from symmuscle.__main__ import main
from symmuscle.cli_arguments import assignment, count, directory_problem, number_in

BAD_NUMBERS = ["nan", "inf", "-inf", "abc", "", "1e999"]


def _usage_error(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("argv, option", [
    (["demo", "simple_muscle", "--h"], "--h"),
    (["demo", "simple_muscle", "--t-final"], "--t-final"),
    (["track", "--noise"], "--noise"),
    (["codegen", "controller", "inverse", "--out", "OUT", "--h"], "--h"),
])
@pytest.mark.parametrize("bad", BAD_NUMBERS + ["0", "-0.01"])
def test_numeric_options_must_be_finite_and_in_range(argv, option, bad, capsys, tmp_path):
    argv = [str(tmp_path) if a == "OUT" else a for a in argv]
    if option == "--noise" and bad in ("0",):
        return                                  # noise 0 is allowed
    error = _usage_error(argv + [bad], capsys)
    assert f"argument {option}:" in error and "Traceback" not in error


@pytest.mark.parametrize("argv, option", [
    (["track", "--intervals"], "--intervals"),
    (["codegen", "controller", "mpc", "--out", "OUT", "--horizon"], "--horizon"),
    (["codegen", "controller", "mpc", "--out", "OUT", "--iterations"], "--iterations"),
])
@pytest.mark.parametrize("bad", ["0", "-3", "2.5", "ten", ""])
def test_counts_must_be_whole_numbers(argv, option, bad, capsys, tmp_path):
    argv = [str(tmp_path) if a == "OUT" else a for a in argv]
    error = _usage_error(argv + [bad], capsys)
    assert f"argument {option}:" in error


@pytest.mark.parametrize("bad", ["2", "-0.5", "nan", "ramps"])
def test_demo_excitation_is_a_number_in_the_unit_interval_or_ramp(bad, capsys):
    error = _usage_error(["demo", "simple_muscle", "--excitation", bad], capsys)
    assert "argument --excitation: must be a number in [0, 1] or 'ramp'" in error


@pytest.mark.parametrize("argv", [
    ["track"], ["demo", "equilibrium_muscle"], ["curves"],
    ["codegen", "controller", "mpc"], ["codegen", "model", "step"],
    ["codegen", "material", "PeckAxialMuscle"],
])
def test_unusable_output_directories_fail_before_any_work(argv, capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    start = time.perf_counter()
    error = _usage_error(argv + ["--out", str(blocker / "sub")], capsys)
    assert "argument --out:" in error and "not writable" in error
    error = _usage_error(argv + ["--out", str(blocker)], capsys)
    assert "is a file, not a directory" in error
    assert time.perf_counter() - start < 5.0          # no simulation or solve ran


def test_codegen_keeps_existing_files_unless_forced(tmp_path, capsys):
    argv = ["codegen", "material", "LinearAxialMaterial", "--out", str(tmp_path)]
    assert main(argv) == 0
    (tmp_path / "main.c").write_text("/* mine */\n")
    with pytest.raises(SystemExit, match="already has .*--force"):
        main(argv)
    assert (tmp_path / "main.c").read_text() == "/* mine */\n"
    assert main(argv + ["--force"]) == 0
    assert "mine" not in (tmp_path / "main.c").read_text()


@pytest.mark.parametrize("bad, message", [
    (["--property", "stifness=2"], "has no property 'stifness'"),
    (["--property", "stiffness=-2"], r"stiffness must be in \[0.0, inf\)"),
    (["--property", "stiffness=true"], "must be a real number"),
    (["--lib", "my lib"], "--lib must be a C identifier"),
])
def test_codegen_material_options_are_checked(bad, message, tmp_path, capsys):
    with pytest.raises(SystemExit, match=message):
        main(["codegen", "material", "LinearAxialMaterial", "--out", str(tmp_path)] + bad)


@pytest.mark.parametrize("bad", ["stiffness", "=2", "stiffness=nan", "stiffness=x"])
def test_property_assignments_are_parsed_strictly(bad, capsys, tmp_path):
    error = _usage_error(["codegen", "material", "LinearAxialMaterial", "--out",
                          str(tmp_path), "--property", bad], capsys)
    assert "argument --property:" in error


def test_a_usage_error_is_not_a_traceback():
    result = subprocess.run([sys.executable, "-m", "symmuscle", "demo", "simple_muscle",
                             "--h", "nan"], capture_output=True, text=True)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "argument --h: must be finite" in result.stderr


# -- the argument types themselves ----------------------------------------------------
@given(st.floats())
def test_number_in_accepts_exactly_the_finite_numbers_in_range(value):
    parse = number_in(0.0, 1.0)
    if math.isfinite(value) and 0.0 <= value <= 1.0:
        assert parse(repr(value)) == value
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            parse(repr(value))


@given(st.integers(-10, 10))
def test_count_accepts_whole_numbers_from_its_minimum(value):
    if value >= 2:
        assert count(2)(str(value)) == value
    else:
        with pytest.raises(argparse.ArgumentTypeError, match=">= 2"):
            count(2)(str(value))


def test_assignment_and_directory_checks():
    assert assignment("opt_length=0.5") == ("opt_length", 0.5)
    assert assignment(" rigid_tendon = True ") == ("rigid_tendon", True)
    assert directory_problem("/proc/no/such/dir") is not None
