"""EquilibriumMuscleDemo (ArtiSynth tutorial, manual 4.5.6): a Millard muscle
built as a separate muscle + tendon joined by a 1e-5 kg particle, against the
equilibrium (compliant-tendon) Millard muscle, both stretched from 0.75 to 1.5
and back; Figure 4.14 as a PNG, the traces as CSV.

    python examples/equilibrium_muscle.py [OUT_DIR] [INTEGRATOR]
"""

import sys

from symmuscle.demos import run_equilibrium_muscle

out = sys.argv[1] if len(sys.argv) > 1 else "demo_output"
integrator = sys.argv[2] if len(sys.argv) > 2 else "backward_euler"
outcome = run_equilibrium_muscle(out, integrator=integrator)
for path in outcome["files"]:
    print(f"wrote {path}")
for label, r in outcome["results"].items():
    force = r["mus1.force_norm"]
    print(f"{label}: equilibrium force at t = 0, 0.75, 1.5 s: "
          f"{force[0]:.9g}, {force[r.index(0.75)]:.9g}, {force[r.index(1.5)]:.9g} N; "
          f"largest muscle/tendon difference {outcome['max_difference'][label]:.3g} N")
