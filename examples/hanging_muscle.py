"""Moco's exampleHangingMuscle with symmuscle's ocp: raise a 0.5 kg mass hanging
from a DeGrooteFregly2016 muscle (activation dynamics, implicit tendon-force
state) from 0.15 m to 0.14 m, rest to rest, in minimum time.

    python examples/hanging_muscle.py [OUT_DIR]

Prints the solution summary and writes a plot and a CSV of the trajectory.
"""

import os
import sys

from ocp.reference_problems import hanging_muscle_problem

out = sys.argv[1] if len(sys.argv) > 1 else "hanging_muscle"
os.makedirs(out, exist_ok=True)
solution = hanging_muscle_problem(intervals=25).solve(tolerance=1e-4, constraint_tolerance=1e-4)
print(solution.summary())
solution.plot(os.path.join(out, "hanging_muscle.png"),
              ["height.value", "height.speed", "muscle.excitation", "muscle.activation",
               "muscle.force"])
solution.to_csv(os.path.join(out, "hanging_muscle.csv"))
print(f"wrote {out}/hanging_muscle.png and {out}/hanging_muscle.csv")
