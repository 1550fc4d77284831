"""Closed-loop tracking with generated C controllers.

    python examples/controllers_closed_loop.py [OUT_DIR]

A 1 kg particle between four rigid-tendon Millard2012 muscles follows a
figure eight.  The tracking controller (one-step QP) and the model-predictive
controller (8-step SQP) are generated as C in OUT_DIR (default
``controllers_output``), compiled, and drive the simulator through ctypes;
the same controllers run in Python for comparison.  Writes a plot of the
tracking errors and prints their RMS values.
"""

import math
import sys
from pathlib import Path

import numpy as np

from symmuscle import codegen
from symmuscle.controllers import build_demo_model, figure_eight, make_controller
from symmuscle.simulation import Simulator
from symmuscle.simulation.results import plot_columns

out = Path(sys.argv[1] if len(sys.argv) > 1 else "controllers_output")
T_FINAL, H = 2.0, 0.01


def run(kind, compiled=None):
    model = build_demo_model()
    controller = model.add_controller(make_controller(kind, model, H))
    if compiled is not None:
        controller.use(compiled)
    result = Simulator(model, h=H).run(T_FINAL)
    error = result["mass.position"] - np.array([figure_eight(t) for t in result.t])
    distance = np.sqrt(np.sum(error ** 2, axis=1))
    return result, math.sqrt(np.mean(distance ** 2)), distance


paths = {}
for kind in ("tracking", "mpc"):
    controller = make_controller(kind, "demo", H)
    code = codegen.generate(controller.function, out / kind, kind,
                            example=controller.example_inputs())
    code.build()
    compiled = code.load()[controller.function.name()]
    python, rms_python, _ = run(kind)
    c, rms_c, distance = run(kind, compiled)
    print(f"{kind:8s}: RMS tracking error {rms_python:.3e} m (Python), {rms_c:.3e} m (C); "
          f"largest excitation difference {np.max(np.abs(c.inputs - python.inputs)):.1e}; "
          f"C code in {code.directory}")
    paths[f"{kind} (C)"] = 1e3 * distance
figure = out / "closed_loop.png"
plot_columns(figure, c.t, paths, title="distance to the figure eight, generated C controllers",
             ylabel="tracking error (mm)")
print(f"wrote {figure}")
