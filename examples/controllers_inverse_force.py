"""Inverse force: the excitation that gives a desired tension.

    python examples/controllers_inverse_force.py [OUT_DIR]

For a rigid-tendon Millard2012 muscle (closed form: the law is linear in the
excitation), a rigid-tendon Thelen2003 muscle (safeguarded Newton: its
force-velocity curve depends on the activation) and a compliant-tendon
Millard2012 muscle (tendon curve, then the equilibrium), the inverse is
generated as C (OUT_DIR, default ``inverse_output``) and checked against the
forward laws; tensions out of reach clamp the excitation to 0 or 1.
"""

import sys
from pathlib import Path

import symmuscle as sm
from symmuscle import codegen
from symmuscle.controllers import InverseForce

out = Path(sys.argv[1] if len(sys.argv) > 1 else "inverse_output")

millard = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
millard.rigid_tendon = True
thelen = sm.Thelen2003AxialMuscle(10, 0.5, 0.2, 0.3)
thelen.rigid_tendon = True
compliant = sm.Millard2012AxialMuscle(10, 0.5, 0.2, 0.3)
inverses = [InverseForce(m, name=f"{label}_inverse") for label, m in
            (("millard", millard), ("thelen", thelen), ("compliant", compliant))]
code = codegen.generate([i.function for i in inverses], out, "inverse").build()
compiled = code.load()

l, ldot = 0.7, -0.1
for inverse, material in zip(inverses[:2], (millard, thelen)):
    c_function = compiled[inverse.function.name()]
    for desired in (2.0, 6.0, 50.0):
        a, tension = (v.item() for v in c_function(l, ldot, 0.0, desired))
        check = material.compute_f(l, ldot, 0.0, a)
        print(f"{inverse.name:18s} ({'closed form' if inverse.linear else 'Newton'}): "
              f"desired {desired:5.1f} N -> excitation {a:.6f}, tension {tension:.6f} N "
              f"(forward law: {check:.6f} N)")
c_function = compiled[inverses[2].function.name()]
for desired in (2.0, 6.0, 50.0):
    a, lm, tension = (v.item() for v in c_function(l, 0.49, 0.01, desired))
    print(f"{inverses[2].name:18s} (tendon, then equilibrium): desired {desired:5.1f} N -> "
          f"excitation {a:.6f}, muscle length {lm:.6f} m, tension {tension:.6f} N")
print(f"C code in {code.directory}")
