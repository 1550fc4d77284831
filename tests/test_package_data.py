"""The built wheel carries what ``symmuscle verify`` needs: the wheel is built
from a copy of the sources, installed into a fresh directory, and ``verify``
runs from an unrelated working directory with only that installation on the
path (no tests/, no source tree)."""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
REFERENCE_FILES = ("opensim_millard2012_curves.json", "opensim_degroote2016_curves.json",
                   "opensim_equilibrium.json")


def test_reference_data_lives_in_the_package_only():
    for name in REFERENCE_FILES:
        assert (ROOT / "symmuscle" / "data" / name).is_file()
        assert not (ROOT / "tests" / "data" / name).exists(), "one copy only"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel path, installation directory)."""
    work = tmp_path_factory.mktemp("wheel")
    source = work / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for package in ("symmuscle", "ocp"):
        shutil.copytree(ROOT / package, source / package, ignore=ignore)
    wheels = work / "wheels"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                            "--wheel-dir", str(wheels), str(source)],
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr[-3000:]
    (wheel,) = wheels.glob("symmuscle-*.whl")
    target = work / "site"
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                              "--target", str(target), str(wheel)],
                             capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr[-3000:]
    return wheel, target


def test_wheel_contains_the_reference_data(installed):
    wheel, _ = installed
    names = zipfile.ZipFile(wheel).namelist()
    for name in REFERENCE_FILES:
        assert f"symmuscle/data/{name}" in names
    assert not any(n.startswith("tests/") for n in names)


def test_verify_runs_from_the_installed_wheel(installed, tmp_path):
    _, target = installed
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment.update(PYTHONPATH=str(target), MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import symmuscle; print(symmuscle.__file__)"],
                           cwd=tmp_path, env=environment, capture_output=True, text=True)
    assert where.stdout.strip().startswith(str(target)), where
    result = subprocess.run([sys.executable, "-m", "symmuscle", "verify"], cwd=tmp_path,
                            env=environment, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert re.search(r"^(\d+) of \1 comparisons pass$", result.stdout, re.M), result.stdout
