"""Inverse force: the excitation in [0, 1] that gives a desired tension.

:class:`InverseForce` inverts one material at a given length and velocity:

* a law that is **affine in the excitation** (every simple material, the
  rigid-tendon Millard2012 and DeGrooteFregly2016 muscles; detected
  symbolically by :func:`~symmuscle.controllers.solve.is_linear_in`) is
  inverted in closed form, ``a = (F* - F(a=0)) / (dF/da)``;
* any other law (Thelen2003's activation-dependent force-velocity curve) by
  a safeguarded Newton solve on [0, 1] with a fixed iteration count;
* a **compliant-tendon** equilibrium muscle in two solves: the tendon curve
  fixes the muscle length, ``Fo fT((l - lm)/T) = F*`` (safeguarded Newton on
  [0, l - T]), then the equilibrium residual at that length and at the
  backward-Euler muscle velocity ``(lm - lm_prev)/h`` gives the excitation
  (closed form or safeguarded Newton, as above).

**Clamping.**  A desired tension below what zero excitation gives (for
example a negative one, or less than the passive force) yields excitation
0; one above what full excitation gives yields 1.  The function always
returns the tension actually produced by the returned excitation, so the
caller sees how far off a clamped request is.  A law whose tension does not
grow with the excitation where it is evaluated (dF/da <= 0, e.g. outside
the active force-length range) yields 0.

:class:`InverseForceController` does this for every muscle of a model at
the model's current state.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..evaluation import guarded_function
from ..materials import AxialMaterial, EquilibriumAxialMuscle
from .base import ModelController, check_count, check_finite, muscles_of
from .solve import ITERATIONS, bracketed_newton, is_linear_in




def _excitation_solve(law: ca.Function, p, target, iterations):
    """Excitation in [0, 1] with ``law(a, p) = target`` (``law`` nondecreasing in a):
    closed form when the law is affine in a, else a safeguarded Newton solve.
    Returns ``(a, linear)``."""
    a, ps, F = ca.SX.sym("a"), ca.SX.sym("p", law.sparsity_in(1)), ca.SX.sym("F")
    expression = law(a, ps)
    slope = ca.jacobian(expression, a)
    if slope.nnz() == 0:
        raise ValueError(f"{law.name()} does not depend on the excitation; nothing to invert")
    if is_linear_in(expression, a):
        value0, slope0 = ca.Function("law_and_slope", [a, ps], [expression, slope])(0, p)
        raw = (target - value0) / ca.if_else(slope0 > 0, slope0, 1)
        return ca.if_else(slope0 > 0, ca.fmin(ca.fmax(raw, 0), 1), 0), True
    residual = ca.Function("excitation_residual", [a, ca.vertcat(ps, F)], [law(a, ps) - F])
    solution, _ = bracketed_newton(residual, ca.vertcat(p, target), 0, 1, None, iterations)
    return solution, False


class InverseForce:
    """The excitation that makes ``material``'s tension equal a desired force.

    ``InverseForce(material, iterations=40)``; :attr:`function` is a
    code-generable ``casadi.Function``:

    * rigid or stateless laws: ``(l, ldot, l0, force) -> (excitation, tension)``;
    * compliant-tendon equilibrium muscles:
      ``(l, lm_prev, h, force) -> (excitation, lm, tension)``, where ``lm`` and
      ``tension`` are the backward-Euler step of the muscle length from
      ``lm_prev`` over ``h`` with the returned excitation
      (``material.step_function()``).

    ``tension`` is the force the returned (possibly clamped) excitation
    produces.  Every output is NaN when an input is NaN (or h <= 0), never a
    clamped excitation.  :attr:`linear` tells whether the closed form was used.
    Raises ``ValueError`` for a law that does not depend on the excitation.
    """

    def __init__(self, material: AxialMaterial, iterations=ITERATIONS, name=None):
        if not isinstance(material, AxialMaterial):
            raise ValueError(f"material must be an AxialMaterial, got {type(material).__name__}")
        if material.has_symbolic_properties():
            raise ValueError("InverseForce needs numeric material properties")
        material.check_properties()
        self.material = material.copy()
        self.iterations = check_count("iterations", iterations)
        self.compliant = isinstance(material, EquilibriumAxialMuscle) and \
            not material.rigid_tendon
        self.name = name or f"{type(material).__name__}_inverse"
        self.function = self._build_compliant() if self.compliant else self._build_direct()

    def _build_direct(self) -> ca.Function:
        # MX: the iterations stay calls of one function (compact C)
        l, ldot, l0, force = (ca.MX.sym(n) for n in ("l", "ldot", "l0", "force"))
        a, p = ca.SX.sym("a"), ca.SX.sym("p", 3)
        law = ca.Function("tension", [a, p], [self.material.force(p[0], p[1], p[2], a)])
        parameters = ca.vertcat(l, ldot, l0)
        excitation, self.linear = _excitation_solve(law, parameters, force, self.iterations)
        return guarded_function(self.name, [l, ldot, l0, force],
                                [excitation, law(excitation, parameters)],
                                ["l", "ldot", "l0", "force"], ["excitation", "tension"])

    def _build_compliant(self) -> ca.Function:
        m = self.material
        fo, T = m.max_iso_force, m.tendon_slack_length
        # 1. the muscle length at which the tendon carries the desired force
        lm, q = ca.SX.sym("lm"), ca.SX.sym("q", 2)       # q = (l, force)
        tendon_gap = ca.Function("tendon_gap", [lm, q],
                                 [q[1] / fo - m.tendon_force(q[0], lm) / fo])
        l, lm_prev, h, force = (ca.MX.sym(n) for n in ("l", "lm_prev", "h", "force"))
        width = ca.fmax(l - T, 0)
        lm_star, _ = bracketed_newton(tendon_gap, ca.vertcat(l, force), 0, width, lm_prev,
                                      self.iterations)
        # 2. the excitation balancing the muscle against that tendon force
        a, r = ca.SX.sym("a"), ca.SX.sym("r", 4)         # r = (l, lm, lm_prev, h)
        vm = (r[1] - r[2]) / r[3]
        muscle = ca.Function("muscle_part", [a, r], [
            m.equilibrium_residual(r[0], r[1], vm, a) + m.tendon_force(r[0], r[1]) / fo])
        target = m.tendon_force(l, lm_star) / fo        # = force / Fo unless clamped
        excitation, self.linear = _excitation_solve(
            muscle, ca.vertcat(l, lm_star, lm_prev, h), target, self.iterations)
        # 3. what that excitation produces: the simulator's backward-Euler step
        lm_next, tension, _ = m.step_function()(l, lm_prev, h, excitation)
        return guarded_function(self.name, [l, lm_prev, h, force], [excitation, lm_next, tension],
                                ["l", "lm_prev", "h", "force"], ["excitation", "lm", "tension"],
                                valid=h > 0)

    def __call__(self, *args):
        """Evaluate :attr:`function` on numbers; returns a tuple of floats."""
        return tuple(float(v) for v in self.function(*args))


class InverseForceController(ModelController):
    """Sets every muscle of ``model`` to the excitation giving its desired tension
    at the current state (lengths and velocities at ``t0``).

    ``InverseForceController(model, forces, h=0.01, iterations=40)``:
    ``forces`` maps muscle names to desired tensions (numbers or functions of
    time, evaluated at ``t1``); muscles not named get desired tension 0.
    Compliant-tendon muscles use the backward-Euler muscle velocity over the
    step ``h`` (use the simulator's step).

    :attr:`function` ``(x, t, force) -> (excitation, tension)`` takes the
    model state, the time and the desired tension of each muscle (model input
    order, :attr:`muscle_names`), with the model's parameters (fixed points)
    as they were when the controller was built.
    """

    def __init__(self, model, forces=None, h=0.01, iterations=ITERATIONS, name=None):
        super().__init__(model, h, name or "inverse_force")
        self.forces = dict(forces or {})
        unknown = set(self.forces) - set(self.muscle_names)
        if unknown:
            raise ValueError(f"forces names unknown muscles {sorted(unknown)}; muscles are "
                             f"{self.muscle_names}")
        for name, value in self.forces.items():
            if not callable(value):
                check_finite(f"forces[{name!r}]", value)
        self.inverses = []
        for muscle in self.muscles:     # muscles with equal materials share one function
            same = [i for i in self.inverses if i.material == muscle.material]
            self.inverses.append(same[0] if same else InverseForce(muscle.material, iterations))
        self.function = self._build()
        self.evaluator = self.function

    def _build(self) -> ca.Function:
        dae, nm = self.dae, len(self.muscles)
        x, t, force = ca.MX.sym("x", dae.states.size), ca.MX.sym("t"), ca.MX.sym("force", nm)
        outputs = dae.outputs
        kinematics = ca.Function("muscle_kinematics", [dae.x, dae.u, dae.p, dae.t], [
            ca.vertcat(*[outputs[f"{m.name}.length"] for m in self.muscles]),
            ca.vertcat(*[outputs[f"{m.name}.length_rate"] for m in self.muscles])])
        lengths, rates = kinematics(x, ca.DM.zeros(dae.inputs.size), self.parameters, t)
        excitations, tensions = [], []
        for i, (muscle, inverse) in enumerate(zip(self.muscles, self.inverses)):
            if inverse.compliant:
                lm_prev = x[dae.states.slice(muscle.name, "muscle_length")]
                a, _, tension = inverse.function(lengths[i], lm_prev, self.h, force[i])
            else:
                a, tension = inverse.function(lengths[i], rates[i], muscle.rest_length,
                                              force[i])
            excitations.append(a)
            tensions.append(tension)
        return guarded_function(f"{dae.name}_inverse_force", [x, t, force],
                                [ca.vertcat(*excitations), ca.vertcat(*tensions)],
                                ["x", "t", "force"], ["excitation", "tension"])

    def desired_forces(self, t: float) -> np.ndarray:
        """The desired tension of each muscle at time ``t`` (N)."""
        values = []
        for name in self.muscle_names:
            value = self.forces.get(name, 0.0)
            values.append(value(t) if callable(value) else value)
        return check_finite(f"desired forces {self.muscle_names} at t = {t!r}", values)

    def inputs(self, x: np.ndarray, t0: float, t1: float) -> list:
        """``[x, t0, desired forces at t1]``."""
        return [x, t0, self.desired_forces(t1)]

    def record(self, t1: float, outputs: list) -> dict:
        """The muscle tensions the step reaches."""
        return {"tension": np.asarray(outputs[1], dtype=float).reshape(-1)}


__all__ = ["InverseForce", "InverseForceController", "muscles_of"]
