"""Excitation tracking round trip (the README's main job).

Two antagonist Millard2012 muscles with compliant tendons move a 1 kg mass
with known excitations in the simulator; an optimal control problem on the
same model DAE recovers the excitations from the simulated motion and tendon
forces alone, noise-free and with 1 % noise.

    python examples/excitation_tracking.py [OUT_DIR]
"""

import sys

from ocp import excitation_tracking

out = sys.argv[1] if len(sys.argv) > 1 else "tracking"
report = excitation_tracking.run(out)
for label, entry in report.items():
    errors = ", ".join(f"{name} {value:.2e}" for name, value in entry["rms_error"].items())
    print(f"{label}: RMS excitation error {errors}; plot {entry['plot']}")
