"""Generated directories of the controllers and the simulator step: complete,
allocation-free, buildable with make, clean under valgrind; the step matches
the simulator; the ``codegen`` command writes the same code."""

import filecmp
import os
import shutil
import subprocess

import numpy as np
import pytest

from symmuscle import codegen
from symmuscle.__main__ import main
from symmuscle.controllers import backward_euler_step, make_controller
from symmuscle.simulation import Stepper

import controllers_support as support

pytestmark = support.needs_toolchain
LABELS = ("materials", "inverse", "tracking", "mpc")


@pytest.fixture(scope="module")
def generated():
    return support.generated()


@pytest.mark.parametrize("label", LABELS)
def test_directories_are_complete_and_allocation_free(generated, label):
    code = generated.codes[label]
    for name in (f"{label}.c", f"{label}.h", "main.c", "Makefile", "example_inputs.txt",
                 f"lib{label}.so", f"{label}_main"):
        assert os.path.exists(os.path.join(code.directory, name)), name
    for name in (f"{label}.c", "main.c"):
        with open(os.path.join(code.directory, name)) as handle:
            source = handle.read()
        for allocation in ("malloc(", "calloc(", "realloc(", "free("):
            assert allocation not in source, (name, allocation)


@pytest.mark.parametrize("label", LABELS)
def test_make_run_prints_the_python_values(generated, label):
    code = generated.codes[label]
    result = subprocess.run(["make", "-s", "-C", code.directory, "run"], capture_output=True,
                            text=True, check=True)
    lines = [np.array([float(v) for v in line.split()]) for line in
             result.stdout.strip().splitlines()]
    function = code.functions[0]
    numbers = code.example_inputs()
    inputs, offset = [], 0
    for i in range(function.n_in()):
        inputs.append(np.reshape(numbers[offset:offset + function.nnz_in(i)],
                                 function.size_in(i), order="F"))
        offset += function.nnz_in(i)
    expected = [np.asarray(v).ravel(order="F") for v in function(*inputs)]
    assert len(lines) == len(expected)
    for got, want in zip(lines, expected):
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-10)


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind")
@pytest.mark.parametrize("label", LABELS)
def test_example_mains_are_clean_under_valgrind(generated, label):
    code = generated.codes[label]
    result = subprocess.run(["valgrind", "--error-exitcode=3", "--leak-check=full"]
                            + code.main_command(), capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert "ERROR SUMMARY: 0 errors" in result.stderr
    assert "All heap blocks were freed" in result.stderr or "in use at exit: 0 bytes" in \
        result.stderr


def test_main_times_repeated_calls(generated):
    code = generated.codes["inverse"]
    microseconds = code.time_main(repeats=50)
    assert microseconds > 0
    np.testing.assert_array_equal(np.concatenate(code.run_main(repeats=3)),
                                  np.concatenate(code.run_main()))


def test_generated_step_matches_the_simulator(generated):
    functions = generated.functions["tracking"]
    name = next(n for n in functions if n.endswith("_backward_euler_step"))
    step = generated.compiled("tracking")[name]
    controller = make_controller("tracking")
    dae, p = controller.dae, controller.parameters
    stepper = Stepper(dae, tol=1e-12)
    rng = np.random.default_rng(2)
    for _ in range(5):
        x0 = dae.x0.copy()
        x0[:2], x0[3:5] = rng.uniform(-0.03, 0.03, 2), rng.uniform(-0.3, 0.3, 2)
        u = rng.uniform(0, 1, 4)
        x1, norm = step(x0, 0.0, 0.01, u, p, p)
        python = [np.asarray(v) for v in functions[name](x0, 0.0, 0.01, u, p, p)]
        np.testing.assert_array_equal(x1, python[0])
        assert norm.item() <= 1e-10
        np.testing.assert_allclose(x1.ravel(), stepper(x0, 0.0, 0.01, u, p, p)[0], atol=1e-12)


def test_codegen_command_writes_the_tested_code(generated, tmp_path):
    """The command's MPC directory is byte-identical to the one built and tested here."""
    assert main(["codegen", "controller", "mpc", "--model", "demo", "--out",
                 str(tmp_path / "mpc"), "--lib", "mpc"]) == 0
    tested = generated.codes["mpc"].directory
    for name in ("mpc.c", "mpc.h", "main.c", "Makefile", "example_inputs.txt"):
        assert filecmp.cmp(tmp_path / "mpc" / name, os.path.join(tested, name),
                           shallow=False), name


def test_codegen_command_builds_materials_and_controllers(tmp_path):
    assert main(["codegen", "material", "SimpleAxialMuscle", "--out", str(tmp_path / "m"),
                 "--build"]) == 0
    code = codegen.GeneratedCode(tmp_path / "m", "simpleaxialmuscle", [])
    assert code.run_main(1.5, 0.2, 1.0, 0.5)[0] == pytest.approx([0.5])   # fmax a, k = d = 0
    assert main(["codegen", "controller", "inverse", "--model", "compliant", "--out",
                 str(tmp_path / "i")]) == 0
    subprocess.run(["make", "-s", "-C", str(tmp_path / "i")], check=True, capture_output=True)
    lines = subprocess.run(["make", "-s", "-C", str(tmp_path / "i"), "run"], check=True,
                           capture_output=True, text=True).stdout.split("\n")
    excitations = [float(v) for v in lines[0].split()]
    assert len(excitations) == 2 and all(0 <= a <= 1 for a in excitations)
    with pytest.raises(SystemExit, match="material must be one of"):
        main(["codegen", "material", "NoSuchMaterial", "--out", str(tmp_path / "x")])


def test_codegen_command_chooses_the_mpc_solver(tmp_path):
    assert main(["codegen", "controller", "mpc", "--solver", "sqpmethod", "--horizon", "2",
                 "--out", str(tmp_path / "old")]) == 0
    with open(tmp_path / "old" / "mpc.c") as handle:
        assert "qrqp" in handle.read()
    with pytest.raises(SystemExit, match="--solver applies to the mpc controller only"):
        main(["codegen", "controller", "tracking", "--solver", "condensed", "--out",
              str(tmp_path / "t")])


def test_flatten_inputs_checks_shapes():
    step = backward_euler_step(make_controller("inverse").dae)
    with pytest.raises(ValueError, match="takes 6 inputs"):
        codegen.flatten_inputs(step, [1.0])
    with pytest.raises(ValueError, match="must have shape"):
        codegen.flatten_inputs(step, [np.zeros(5), 0, 0.01, np.zeros(4), np.zeros(24),
                                      np.zeros(24)])
