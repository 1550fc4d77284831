"""Robustness of the generated C: every material builds with default properties
(or the command line names the property to set), with gcc's strict warnings and
under AddressSanitizer/UndefinedBehaviorSanitizer; reserved names are refused
before anything is written; the example program refuses bad numbers; existing
files are kept unless replacing them is asked for; the Makefile honours CC."""

import math
import os
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

import symmuscle as sm
from symmuscle import codegen, materials
from symmuscle.__main__ import main
from symmuscle.controllers import InverseForce
from symmuscle.controllers.tracking import QRQP_OPTIONS


pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")

SANITIZE = "-std=c99 -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all " \
           "-Wall -Wextra -Werror"

CONCRETE = sorted(n for n in materials.__all__
                  if isinstance(getattr(materials, n), type)
                  and issubclass(getattr(materials, n), materials.AxialMaterial)
                  and getattr(materials, n) not in (materials.AxialMaterial,
                                                    materials.ScaledMuscleMaterial,
                                                    materials.TendonMaterial,
                                                    materials.EquilibriumAxialMuscle))

#: What the command line needs beyond the defaults (it says so, see below).
REQUIRED = {"PeckAxialMuscle": {"opt_length": 0.5},
            "Blankevoort1991AxialLigament": {"slack_length": 0.5}}


#: Materials without an excitation input (nothing to invert).
PASSIVE = {"LinearAxialMaterial", "Millard2012AxialTendon", "Thelen2003AxialTendon",
           "Blankevoort1991AxialLigament"}


def _material(name, rigid=False):
    material = getattr(materials, name)()
    material.set_properties(**REQUIRED.get(name, {}))
    if rigid:
        material.rigid_tendon = True
    return material


def _functions():
    """Forward and inverse functions of every material (with default properties),
    and of the rigid-tendon equilibrium muscles."""
    functions = []
    for name in CONCRETE:
        variants = [False] + ([True] if issubclass(getattr(materials, name),
                                                   materials.EquilibriumAxialMuscle) else [])
        for rigid in variants:
            material = _material(name, rigid)
            suffix = "_rigid" if rigid else ""
            has_state = getattr(material, "has_state", lambda: False)()
            functions.append(material.step_function() if has_state else material.function())
            if name not in PASSIVE:
                functions.append(InverseForce(material, name=f"{name}{suffix}_inverse").function)
    return functions


@pytest.fixture(scope="module")
def all_materials(tmp_path_factory):
    functions = _functions()
    codes = []
    for label, flags in (("strict", codegen.C_FLAGS), ("sanitized", SANITIZE)):
        directory = tmp_path_factory.mktemp(label)
        code = codegen.generate(functions, directory, f"materials_{label}",
                                example=[0.3, 0.0, 0.0, 0.5])
        codes.append((code, flags))
    for code, flags in codes:
        code.build(flags)
    return functions, [code for code, _ in codes]


def test_every_material_builds_strict_and_sanitized(all_materials):
    functions, codes = all_materials
    assert len(functions) >= 2 * len(CONCRETE) - len(PASSIVE) + 3
    for code in codes:
        assert os.path.exists(code.library_path) and os.path.exists(code.main_path)


def test_sanitized_build_matches_casadi(all_materials):
    functions, codes = all_materials
    compiled = codes[0].load()
    rng = np.random.default_rng(12)
    for function in functions:
        c_function = compiled[function.name()]
        for _ in range(5):
            args = [rng.uniform(0.25, 0.4), rng.uniform(0.0, 0.1), rng.uniform(0.005, 0.02),
                    rng.uniform(0.0, 1.0)]
            expected = [float(v) for v in function(*args)]
            got = [float(np.asarray(v).item()) for v in c_function(*args)]
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12,
                                       err_msg=function.name())
    # the sanitized example program runs the first function without a report
    result = subprocess.run(codes[1].main_command(), capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "runtime error" not in result.stderr and "AddressSanitizer" not in result.stderr


def test_the_controllers_qp_solver_builds_under_sanitizers(tmp_path):
    """The tracking and MPC controllers solve their QPs with CasADi's qrqp, whose
    runtime code needed a fix for -O1 with sanitizers; a small box-constrained
    QP of the same kind (the whole controllers take minutes to build with
    sanitizers on a loaded machine) is built and run under them."""
    h, g = ca.MX.sym("h", 2, 2), ca.MX.sym("g", 2)
    qp = ca.conic("box_qp", "qrqp", {"h": ca.Sparsity.dense(2, 2), "a": ca.Sparsity(0, 2)},
                  QRQP_OPTIONS)
    x = qp(h=h, g=g, lbx=0, ubx=1, x0=0.5)["x"]
    function = ca.Function("box_qp_solve", [h, g], [x], ["h", "g"], ["x"])
    hessian, gradient = np.array([[2.0, 0.5], [0.5, 1.0]]), np.array([-1.0, 3.0])
    code = codegen.generate(function, tmp_path, "box_qp", example=[hessian, gradient])
    code.build(SANITIZE)
    result = subprocess.run(code.main_command(), capture_output=True, text=True)
    assert result.returncode == 0 and "runtime error" not in result.stderr, result.stderr
    expected = np.asarray(function(hessian, gradient)).ravel()
    np.testing.assert_allclose([float(v) for v in result.stdout.split()], expected,
                               rtol=1e-12, atol=1e-14)
    assert abs(expected[1]) < 1e-12 and 0 < expected[0] < 1     # one bound active


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_the_command_line_names_the_property_to_set(name, tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["codegen", "material", name, "--out", str(tmp_path / "a")])
    (prop, value), = REQUIRED[name].items()
    assert f"{name}.{prop} must be in (0, inf)" in str(info.value)
    assert f"--property {prop}=VALUE" in str(info.value)
    assert not os.listdir(tmp_path / "a")
    assert main(["codegen", "material", name, "--out", str(tmp_path / "b"),
                 "--property", f"{prop}={value}"]) == 0


@pytest.mark.parametrize("name", CONCRETE)
def test_every_material_generates_from_the_command_line(name, tmp_path, capsys):
    extra = [a for p, v in REQUIRED.get(name, {}).items() for a in ("--property", f"{p}={v}")]
    for variant in ([], ["--inverse"]):
        out = tmp_path / "-".join(["x"] + variant)
        argv = ["codegen", "material", name, "--out", str(out)] + extra + variant
        if variant and name in PASSIVE:
            with pytest.raises(SystemExit, match="does not depend on the excitation"):
                main(argv)
            continue
        assert main(argv) == 0
        assert (out / f"{name.lower()}.c").exists()


@pytest.mark.parametrize("name", ["main", "sin", "fmaxf", "int", "casadi_f0", "w", "inputs",
                                  "strtod", "Casadi_x", "bad name", "9lives"])
def test_reserved_and_invalid_function_names_are_refused_before_writing(name, tmp_path):
    x = ca.SX.sym("x")
    invalid = name in ("bad name", "9lives")
    function = ca.Function("ok" if invalid else name, [x], [2 * x])
    if invalid:
        with pytest.raises(ValueError, match="C identifier"):
            codegen.generate(function, tmp_path / "out", name)
    else:
        with pytest.raises(ValueError, match=f"function name '{name}' is reserved"):  # noqa
            codegen.generate(function, tmp_path / "out", "lib")
    assert not (tmp_path / "out").exists() or not os.listdir(tmp_path / "out")


def test_generate_refuses_to_overwrite_unless_asked(tmp_path):
    function = sm.LinearAxialMaterial(2, 0).function()
    codegen.generate(function, tmp_path, "lin", example=[1.0, 0.0, 0.0, 0.0])
    before = (tmp_path / "lin.c").read_text()
    (tmp_path / "main.c").write_text("/* edited */\n")
    with pytest.raises(ValueError, match=r"already has \[.*'main.c'.*overwrite=True"):
        codegen.generate(function, tmp_path, "lin", example=[1.0, 0.0, 0.0, 0.0])
    assert (tmp_path / "main.c").read_text() == "/* edited */\n"
    codegen.generate(function, tmp_path, "lin", example=[1.0, 0.0, 0.0, 0.0], overwrite=True)
    assert (tmp_path / "lin.c").read_text() == before
    assert "edited" not in (tmp_path / "main.c").read_text()


def test_generate_refuses_an_unwritable_directory(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="is a file|not writable"):
        codegen.generate(sm.LinearAxialMaterial(2, 0).function(), tmp_path / "file", "lin")
    with pytest.raises(ValueError, match="not writable"):
        codegen.generate(sm.LinearAxialMaterial(2, 0).function(), tmp_path / "file" / "sub",
                         "lin")


@pytest.fixture(scope="module")
def linear_main(tmp_path_factory):
    directory = tmp_path_factory.mktemp("main")
    code = codegen.generate(sm.LinearAxialMaterial(2, 0.5).function(), directory, "lin",
                            example=[1.5, 0.2, 1.0, 0.0])
    return code.build()


@pytest.mark.parametrize("argv, message", [
    (["1.5", "0.2", "x", "0"], "input 3 is not a number"),
    (["1.5", "0.2", "1.0", "0.5abc"], "input 4 is not a number"),
    (["1.5", "0.2", "1.0", ""], "input 4 is not a number"),
    (["1.5", "0.2", "1.0", "1e999"], "input 4 is not a number in range"),
    (["1.5", "0.2", "1.0"], "got 3 numbers"),
    (["-r", "0", "1.5", "0.2", "1.0", "0"], "-r needs a whole number >= 1"),
    (["-r", "ten", "1.5", "0.2", "1.0", "0"], "-r needs a whole number >= 1"),
    (["-r", "99999999999999999999", "1.5", "0.2", "1.0", "0"], "-r needs a whole number"),
])
def test_example_program_refuses_bad_numbers(linear_main, argv, message):
    result = subprocess.run([linear_main.main_path] + argv, capture_output=True, text=True)
    assert result.returncode == 2 and message in result.stderr and result.stdout == ""


def test_example_program_reads_good_numbers(linear_main):
    lines = linear_main.run_main(1.5, 0.2, 1.0, 0.0)
    assert float(lines[0][0]) == pytest.approx(2 * 0.5 + 0.5 * 0.2)
    result = subprocess.run([linear_main.main_path, "nan", "0", "1", "0"], capture_output=True,
                            text=True)
    assert result.returncode == 0 and all(math.isnan(float(v))
                                          for v in result.stdout.split())
    result = subprocess.run([linear_main.main_path, "1e-310", "0", "0", "0"],
                            capture_output=True, text=True)
    assert result.returncode == 0     # a subnormal number is a number


def _make_dry_run(directory, *args, env=None):
    result = subprocess.run(["make", "-n", "-B", "-C", str(directory), *args],
                            capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    return [line for line in result.stdout.splitlines() if "-c -o" in line]


def test_makefile_uses_gcc_by_default_and_cc_when_given(linear_main):
    environment = {k: v for k, v in os.environ.items() if k not in ("CC", "CFLAGS")}
    assert _make_dry_run(linear_main.directory, env=environment)[0].startswith("gcc ")
    assert _make_dry_run(linear_main.directory, "CC=clang",
                         env=environment)[0].startswith("clang ")
    assert _make_dry_run(linear_main.directory,
                         env=dict(environment, CC="my-cc"))[0].startswith("my-cc ")
    line = _make_dry_run(linear_main.directory, "CFLAGS=-O1", env=environment)[0]
    assert " -O1 " in line and "-Werror" not in line
