"""Generated code shared by the controller and codegen tests: everything is
generated and compiled once per test session, the directories concurrently
(``codegen.build_all``), so the slow C compiles overlap."""

from __future__ import annotations

import atexit
import functools
import math
import os
import shutil
import tempfile
from dataclasses import dataclass

import numpy as np
import pytest

import symmuscle as sm
from symmuscle import codegen
from symmuscle.controllers import InverseForce, build_demo_model, figure_eight, make_controller
from symmuscle.simulation import Simulator

needs_toolchain = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                                     reason="needs gcc and make")


def inverse_materials() -> dict:
    """Materials whose inverse force is tested, by label."""
    millard = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
    millard.rigid_tendon, millard.fibre_damping = True, 0.1
    thelen = sm.Thelen2003AxialMuscle(10, 0.5, 0.2, 0.3)
    thelen.rigid_tendon = True
    degroote = sm.DeGrooteFregly2016AxialMuscle(10, 0.5, 0.2, 0.3)
    degroote.rigid_tendon = True
    simple = sm.SimpleAxialMuscle(20, 10, 10)
    simple.blend_interval = 0.1
    compliant_millard = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
    compliant_millard.fibre_damping = 0.1
    compliant_thelen = sm.Thelen2003AxialMuscle(10, 0.5, 0.2, 0.3)
    return {"millard_rigid": millard, "thelen_rigid": thelen, "degroote_rigid": degroote,
            "simple": simple, "peck": sm.PeckAxialMuscle.create(2, 1, 1.5, 0.4, 0.3, 0.2),
            "blemker": sm.BlemkerAxialMuscle(1.4, 1.0, 5.0),
            "millard_compliant": compliant_millard, "thelen_compliant": compliant_thelen}


@dataclass
class Generated:
    root: str
    codes: dict          # label -> GeneratedCode
    functions: dict      # label -> {function name -> casadi.Function}
    inverses: dict       # material label -> InverseForce

    def compiled(self, label):
        """The compiled functions of ``label``, by function name."""
        return self.codes[label].load()


@functools.cache
def generated() -> Generated:
    root = tempfile.mkdtemp(prefix="symmuscle_controllers_")
    atexit.register(shutil.rmtree, root, True)
    inverses = {label: InverseForce(m, name=f"{label}_inverse")
                for label, m in inverse_materials().items()}
    demo_inverse = make_controller("inverse", "demo")
    compliant_inverse = make_controller("inverse", "compliant")
    tracking = make_controller("tracking", "demo")
    mpc = make_controller("mpc", "demo")
    sources = {
        "materials": ([i.function for i in inverses.values()], [0.6, 0.1, 0.0, 3.0]),
        "inverse": ([demo_inverse.function, compliant_inverse.function],
                    demo_inverse.example_inputs(0.1)),
        "tracking": ([tracking.function, tracking.step], tracking.example_inputs()),
        "mpc": ([mpc.function], mpc.example_inputs()),
    }
    codes, functions = {}, {}
    for label, (fns, example) in sources.items():
        codes[label] = codegen.generate(fns, os.path.join(root, label), label, example=example)
        functions[label] = {f.name(): f for f in fns}
    codegen.build_all(codes.values())
    return Generated(root, codes, functions, inverses)


def rms_tracking_error(result, target, point="mass"):
    """RMS over the samples of |position - target(t)|."""
    positions = result[f"{point}.position"]
    targets = np.array([target(t) for t in result.t])
    return math.sqrt(np.mean(np.sum((positions - targets) ** 2, axis=1)))


def closed_loop(kind, t_final, compiled=None):
    """Simulate the demo model driven by a ``kind`` controller (Python, or the
    generated C when ``compiled`` is given); returns (result, controller)."""
    model = build_demo_model()
    controller = model.add_controller(make_controller(kind, model))
    if compiled is not None:
        controller.use(compiled[controller.function.name()])
    return Simulator(model, h=0.01).run(t_final), controller


@dataclass
class LoopComparison:
    """The same closed loop with the Python and the generated C controller."""

    python: object
    c: object
    c_controller: object
    rms_python: float
    rms_c: float


def compare_closed_loops(kind, t_final) -> LoopComparison:
    """Run the figure-eight closed loop with Python and with generated C."""
    python, _ = closed_loop(kind, t_final)
    c, controller = closed_loop(kind, t_final, generated().compiled(kind))
    return LoopComparison(python, c, controller, rms_tracking_error(python, figure_eight),
                          rms_tracking_error(c, figure_eight))
