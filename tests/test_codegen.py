"""Generated C for material functions: compiles with strict flags, matches
Python to 1e-12, runs cleanly under valgrind."""

import os
import shutil
import subprocess

import numpy as np
import pytest

import symmuscle as sm
from symmuscle import codegen

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                reason="needs gcc and make")


def materials():
    millard = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
    millard.rigid_tendon, millard.fibre_damping = True, 0.1
    thelen = sm.Thelen2003AxialMuscle(10, 0.5, 0.2, 0.3)
    thelen.rigid_tendon = True
    simple = sm.SimpleAxialMuscle(20, 10, 10)
    simple.blend_interval = 0.1
    return [millard, thelen, simple, sm.PeckAxialMuscle.create(2, 1, 1.5, 0.4, 0.3, 0.2),
            sm.BlemkerAxialMuscle(1.4, 1.0, 5.0), sm.Blankevoort1991AxialLigament(100, 0.5),
            sm.Millard2012AxialTendon(10, 0.5), sm.Thelen2003AxialTendon(10, 0.5)]


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    mats = materials()
    directory = tmp_path_factory.mktemp("materials")
    code = codegen.generate([m.function() for m in mats], directory, "materials")
    code.build()
    return mats, code, code.load()


def test_generated_directory_is_complete(compiled):
    _, code, _ = compiled
    for name in ("materials.c", "materials.h", "main.c", "Makefile", "libmaterials.so",
                 "materials_main"):
        assert os.path.exists(os.path.join(code.directory, name)), name
    source = open(code.directory + "/main.c").read()
    assert "malloc" not in source and "calloc" not in source
    assert "malloc" not in open(code.directory + "/materials.c").read()


def test_generated_materials_match_python(compiled):
    mats, _, functions = compiled
    rng = np.random.default_rng(3)
    for material in mats:
        c_function = functions[type(material).__name__]
        for _ in range(50):
            l, ldot, a = rng.uniform(0.3, 1.9), rng.uniform(-2, 2), rng.uniform(0, 1)
            expected = [material.compute_f(l, ldot, 1.0, a), material.compute_dfdl(l, ldot, 1.0, a),
                        material.compute_dfdldot(l, ldot, 1.0, a)]
            got = [v.item() for v in c_function(l, ldot, 1.0, a)]
            assert got == expected, type(material).__name__      # bitwise


def test_example_main_prints_the_first_function(compiled):
    mats, code, _ = compiled
    lines = code.run_main(0.6, 0.3, 0.0, 0.7)
    expected = mats[0].compute_f(0.6, 0.3, 0.0, 0.7)
    assert float(lines[0][0]) == pytest.approx(expected, rel=1e-15)


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind")
def test_example_main_is_clean_under_valgrind(compiled):
    _, code, _ = compiled
    result = subprocess.run(["valgrind", "--error-exitcode=3", "--leak-check=full",
                             code.main_path, "0.6", "0.3", "0", "0.7"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "ERROR SUMMARY: 0 errors" in result.stderr


def test_bad_names_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="C identifier"):
        codegen.generate(sm.LinearAxialMaterial(1, 0).function(), tmp_path, "bad name")
    with pytest.raises(ValueError, match="at least one"):
        codegen.generate([], tmp_path)
