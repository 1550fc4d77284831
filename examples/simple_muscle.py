"""SimpleMuscle (ArtiSynth tutorial, manual 4.5.2): the RigidBodySpring box on
a SimpleAxialMuscle(20, 10, 10); the excitation adds 10 a N of tension.

    python examples/simple_muscle.py [OUT_DIR] [EXCITATION]

EXCITATION is a constant in [0, 1]; without it the excitation ramps from 0 to
0.6 between 1 s and 2 s.  The plot compares the excited and passive runs.
"""

import math
import sys

from symmuscle.demos import run_simple_muscle

out = sys.argv[1] if len(sys.argv) > 1 else "demo_output"
if len(sys.argv) > 2:
    excitation = float(sys.argv[2])
else:
    def excitation(t):
        """A smooth 0 -> 0.6 ramp between 1 s and 2 s."""
        s = min(max(t - 1.0, 0.0), 1.0)
        return 0.3 * (1 - math.cos(math.pi * s))

outcome = run_simple_muscle(out, excitation=excitation)
for path in outcome["files"]:
    print(f"wrote {path}")
excited = outcome["results"]["excited"]
print(f"initial tension {excited['mus.force'][0]:.6g} N; "
      f"final box height {excited['box.position'][-1, 2]:.4f} m (excited) vs "
      f"{outcome['results']['passive']['box.position'][-1, 2]:.4f} m (passive)")
