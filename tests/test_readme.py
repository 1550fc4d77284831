"""The README runs as written: every ```python block in a fresh process, and
every shell command either run here or by ``.ci/run``."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from opensim_support import OPENSIM_PYTHON, needs_opensim, run_in_opensim

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
CI_SCRIPT = (ROOT / ".ci" / "run").read_text()


def python_blocks():
    """(section heading, code) of every ```python block."""
    blocks = []
    for match in re.finditer(r"^```python\n(.*?)^```", README, re.S | re.M):
        heading = re.findall(r"^#+ (.*)$", README[:match.start()], re.M)[-1]
        blocks.append((heading, match.group(1)))
    return blocks


def shell_commands():
    """Every command of the ```sh blocks (continuation lines joined) and every
    inline `python ...` / `codegen ...` command of the prose."""
    commands = []
    for block in re.findall(r"^```sh\n(.*?)^```", README, re.S | re.M):
        commands += [line.strip() for line in block.replace("\\\n", " ").splitlines()
                     if line.strip()]
    prose = re.sub(r"^```.*?^```", "", README, flags=re.S | re.M)
    for inline in re.findall(r"`((?:python|codegen)\s[^`]*)`", prose):
        commands.append(" ".join(inline.split()))
    return [re.sub(r"\s+", " ", command) for command in commands]


def run_python(code, cwd, timeout=900):
    environment = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=environment,
                          capture_output=True, text=True, timeout=timeout)


BLOCKS = python_blocks()


def test_the_readme_has_its_python_blocks():
    assert [heading for heading, _ in BLOCKS] == [
        "Using the materials", "Jointed models", "Optimal control (`ocp`)",
        "Parameter estimation"]


@pytest.mark.parametrize("heading, code", BLOCKS, ids=[h for h, _ in BLOCKS])
def test_python_block_runs_on_its_own(heading, code, tmp_path):
    """Each block in a fresh process, plus a line printing what it computed."""
    checks = {"Using the materials": "print(repr(muscle.compute_f(0.5, 0.0)), "
                                     "type(peck.compute_dfdl(l, 0.0, 0.0, 1.0)).__name__)",
              "Jointed models": "print(model.coordinate('elbow_theta').default_value, "
                                "len(model.dae().state_names))",
              "Optimal control (`ocp`)": "print(solution.t_final)",
              "Parameter estimation": "print(repr(solution.parameters['Fo_left']))"}
    result = run_python(code + "\n" + checks[heading] + "\n", tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    printed = result.stdout.split()
    if heading == "Using the materials":
        assert printed[-2:] == ["15.0", "SX"]           # as the comments say
    elif heading == "Jointed models":
        assert printed[-2:] == ["0.5", "4"]             # two hinges: value and speed each
    elif heading.startswith("Optimal control"):
        assert 0.05 <= float(printed[-1]) < 0.07        # seconds, Moco's 0.066 with its costs
        assert (tmp_path / "solution.png").stat().st_size > 10000
        assert (tmp_path / "solution.csv").read_text().count("\n") > 25
    else:
        assert abs(float(printed[-1]) / 100.0 - 1) < 1e-3    # the true Fo, 100 N


# -- shell commands ---------------------------------------------------------------------------

#: How each command of the README is exercised: "ci" (.ci/run runs it), a test
#: that runs it ("tests/FILE::TEST"), "opensim" (the tests below, in OpenSim's
#: environment), "setup" (creating OpenSim's environment: not run), or argument
#: lists run here (``python -m symmuscle`` ones through ``main``, in-process).
EXERCISED = {
    'pip install -e ".[test]" && python -m symmuscle track --out tracking': "ci",
    "python -m pytest": "ci",
    "python -m symmuscle verify --report verification":
        "tests/test_verification.py::test_verify_writes_a_readable_report",
    "python3 -m venv /path/to/opensim-venv": "setup",
    "/path/to/opensim-venv/bin/pip install opensim numpy": "setup",
    "/path/to/opensim-venv/bin/python tools/opensim_reference.py --out symmuscle/data":
        "opensim",
    "/path/to/opensim-venv/bin/python benchmarks/moco_hanging_muscle.py --tolerance 1e-8 "
    "--output tests/data/moco_hanging_muscle_tol1e-8.json": "opensim",
    "python -m symmuscle curves --out curves": [["curves", "--out", "curves"]],
    "python -m symmuscle demo NAME": [["demo", name, "--t-final", "0.5"] for name in
                                      ("rigid_body_spring", "simple_muscle",
                                       "equilibrium_muscle")],
    "python -m symmuscle demo rigid_body_spring | simple_muscle | equilibrium_muscle":
        "the demo NAME runs above",
    "python -m symmuscle verify":
        "tests/test_verification.py::test_verify_command_prints_every_table",
    "python -m symmuscle codegen ...": "the codegen commands below",
    "codegen material": "the codegen material command below (named in prose)",
    "python -m symmuscle demo arm": "tests/test_arm_demo.py::test_demo_arm_writes_csv_and_plot",
    "python -m symmuscle demo double_pendulum": [["demo", "double_pendulum", "--t-final", "0.2"]],
    "python tools/check_opensim_models.py DIR --opensim-python /path/to/opensim-venv/bin/python":
        "needs a directory of third-party OpenSim models (the public opensim-models "
        "repository): not run by the tests",
    "python tools/check_osim_files.py DIR --opensim /path/to/opensim-venv/bin/python":
        "needs a directory of third-party OpenSim models (the public opensim-models "
        "repository): not run by the tests",
    "/path/to/opensim-venv/bin/python tools/opensim_model_poses.py MODEL.osim REF.json "
    "--poses 20": "tests/test_osim_model_skeleton.py::test_pose_tool_and_check_tool_agree_on_the_leg",
    "python tools/check_osim_model.py MODEL.osim REF.json":
        "tests/test_osim_model_skeleton.py::test_check_tool_reports_the_leg",
    "/path/to/opensim-venv/bin/python tools/opensim_model_paths.py MODEL.osim REF.json "
    "--poses 20": "tests/test_osim_paths_tools.py::test_path_tool_and_check_tool_on_the_arm",
    "python tools/check_osim_paths.py MODEL.osim REF.json":
        "tests/test_osim_paths_tools.py::test_path_tool_and_check_tool_on_the_arm",
    "python benchmarks/bench_squat_to_stand.py MODEL --repeat 2 --moco-python "
    "/path/to/opensim-venv/bin/python":
        "needs the third-party model squat_to_stand_4dof9musc.osim (the public "
        "stanfordnmbl/mocopaper repository) and minutes of solving: not run by the tests",
    "python benchmarks/bench_moco_inverse.py MODEL --repeat 3 --moco-python "
    "/path/to/opensim-venv/bin/python --moco-repeat 3":
        "needs the third-party model squatToStand_3dof9musc.osim (opensim-core's Moco "
        "examples) and minutes of solving: not run by the tests",
    "/path/to/opensim-venv/bin/python benchmarks/moco_inverse_squat.py MODEL":
        "needs the third-party model squatToStand_3dof9musc.osim (opensim-core's Moco "
        "examples) and minutes of solving: not run by the tests",
    "/path/to/opensim-venv/bin/python tools/opensim_forward.py MODEL.osim REF.json "
    "--write-model USED.osim":
        "tests/test_osim_forces_forward.py::test_forward_tools_reproduce_the_reference",
    "python tools/check_osim_forward.py REF.json":
        "tests/test_osim_forces_forward.py::test_forward_tools_reproduce_the_reference",
    "python benchmarks/bench_curves.py": [[sys.executable, str(ROOT / "benchmarks" /
                                                               "bench_curves.py"),
                                           "--points", "1000", "--repeat", "1", "--no-jit",
                                           "--out", "curves.json"]],
    "python -m symmuscle track": "ci",
    "python tools/perturb_constants.py":     # the whole run takes minutes
        "tests/test_perturbation.py::"
        "test_perturbation_tool_finds_the_constants_and_changes_one_at_a_time",
    "python -m symmuscle codegen material NAME --out DIR": [
        ["codegen", "material", "Millard2012AxialMuscle", "--out", "material"]],
    "codegen controller inverse|tracking|mpc --out DIR": [
        ["codegen", "controller", name, "--out", name] for name in ("inverse", "tracking", "mpc")],
    "codegen model residual|step --out DIR": [
        ["codegen", "model", name, "--out", name] for name in ("residual", "step")],
}
RUNS = [(command, argv) for command, how in EXERCISED.items() if isinstance(how, list)
        for argv in how]


def test_every_readme_command_is_exercised():
    assert sorted(set(shell_commands())) == sorted(EXERCISED)
    for how in EXERCISED.values():
        if isinstance(how, str) and how.startswith("tests/"):
            path, name = how.split("::")
            assert f"def {name}(" in (ROOT / path).read_text(), how


def test_ci_runs_the_quick_start_commands_exactly():
    for command, how in EXERCISED.items():
        if how == "ci" and command != "python -m symmuscle track":
            assert f"\n{command}" in CI_SCRIPT, command
    assert "export CI=true" in CI_SCRIPT


@pytest.mark.parametrize("command, argv", RUNS, ids=[" ".join(a[-4:]) for _, a in RUNS])
def test_readme_command_runs(command, argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    if argv[0] == sys.executable:
        environment = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
        result = subprocess.run(argv, env=environment, capture_output=True, text=True,
                                timeout=900)
        assert result.returncode == 0, (command, result.stderr[-3000:])
    else:
        from symmuscle.__main__ import main

        assert main(argv) == 0, command
    assert any(tmp_path.iterdir()), command          # it wrote its output


@needs_opensim
def test_opensim_reference_command_reproduces_the_package_data(tmp_path):
    import json

    result = run_in_opensim(ROOT / "tools" / "opensim_reference.py", "--out", tmp_path,
                            cwd=tmp_path, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    for name in ("opensim_millard2012_curves.json", "opensim_degroote2016_curves.json",
                 "opensim_equilibrium.json"):
        fresh = json.loads((tmp_path / name).read_text())
        shipped = json.loads((ROOT / "symmuscle" / "data" / name).read_text())
        fresh.pop("header"), shipped.pop("header")
        assert fresh == shipped, name


@pytest.mark.skipif(not os.path.exists(OPENSIM_PYTHON) or not os.environ.get("SYMMUSCLE_SLOW"),
                    reason="needs OpenSim's environment and SYMMUSCLE_SLOW=1 (a minute of Moco)")
def test_moco_reference_command_reproduces_the_optimum(tmp_path):
    import json

    output = tmp_path / "moco.json"
    result = run_in_opensim(ROOT / "benchmarks" / "moco_hanging_muscle.py", "--tolerance", "1e-8",
                            "--output", output, cwd=tmp_path, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    fresh = json.loads(output.read_text())
    shipped = json.loads((ROOT / "tests" / "data" / "moco_hanging_muscle_tol1e-8.json")
                         .read_text())
    assert fresh["final_time"] == pytest.approx(shipped["final_time"], rel=1e-9)
