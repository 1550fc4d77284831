"""The public API of the annotated packages keeps full type hints
(tools/annotation_count.py: every parameter but self/cls, and the return)."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPEC = importlib.util.spec_from_file_location("annotation_count",
                                              ROOT / "tools" / "annotation_count.py")
annotation_count = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(annotation_count)

ANNOTATED = ["symmuscle/materials", "symmuscle/curves", "symmuscle/simulation",
             "symmuscle/activation.py", "symmuscle/evaluation.py", "symmuscle/plots.py",
             "symmuscle/verification.py", "symmuscle/attributes.py",
             "symmuscle/cli_arguments.py", "symmuscle/demos.py", "symmuscle/opensim_io",
             "symmuscle/controllers", "symmuscle/codegen.py", "ocp", "symmuscle/model",
             "symmuscle/dae.py", "symmuscle/__main__.py", "symmuscle/compiled.py"]

@pytest.mark.parametrize("part", ANNOTATED)
def test_public_functions_are_fully_annotated(part):
    path = ROOT / part
    files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
    found = [(f.name, name) for f in files
             for name, annotated, _ in annotation_count.public_functions(f) if not annotated]
    assert found == []
    assert sum(1 for f in files for _ in annotation_count.public_functions(f)) > 0


def test_the_counter_sees_missing_annotations(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f(x: int) -> int:\n    '''doc'''\n    return x\n\n"
                      "def g(x):\n    return x\n\n"
                      "class C:\n    def m(self, y: float) -> None:\n        pass\n\n"
                      "    @staticmethod\n    def s(self) -> None:\n        pass\n\n"
                      "    def _private(self, z):\n        pass\n\n"
                      "class _Hidden:\n    def n(self, z):\n        pass\n")
    assert list(annotation_count.public_functions(module)) == [
        ("f", True, True), ("g", False, False), ("C.m", True, False), ("C.s", False, False)]
