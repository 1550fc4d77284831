"""RigidBodySpring (ArtiSynth tutorial): a box hanging from a fixed point by a
spring falls and sways.

    python examples/rigid_body_spring.py [OUT_DIR]

Also shows the energy behaviour of the two integrators with the damping off:
backward Euler dissipates, Radau IIA conserves.
"""

import sys

from symmuscle.demos import build_rigid_body_spring, run_rigid_body_spring
from symmuscle.simulation import simulate

out = sys.argv[1] if len(sys.argv) > 1 else "demo_output"
for path in run_rigid_body_spring(out)["files"]:
    print(f"wrote {path}")

for integrator in ("backward_euler", "radau_iia"):
    energy = simulate(build_rigid_body_spring(damping=0.0), 2.0, 0.001, integrator)["mech.energy"]
    drift = abs(energy - energy[0]).max() / abs(energy[0])
    print(f"damping 0, h = 0.001, {integrator}: energy drift over 2 s = {drift:.2e} of E(0)")
