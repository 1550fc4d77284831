"""ArtiSynth's stepping of a compliant-tendon equilibrium muscle.

A mixin of :class:`~symmuscle.materials.equilibrium.EquilibriumAxialMuscle`:
the material keeps ArtiSynth's state (the muscle length ``lm``, its value
``lm_prev`` at the start of the step, the step size ``h``, and the
derivatives of the last solve).  :meth:`ArtiSynthStepping.advance_state`
starts a step and :meth:`ArtiSynthStepping.compute_f` solves
``G(l, lm, (lm - lm_prev)/h, a) = 0`` for ``lm`` and returns the tendon force,
with ArtiSynth's first-call initialization, fallbacks and derivative formulas
(``updateMuscleLength``, ``initializeLmPrevFromLdot``, ``computeVmFromLdot``,
``computeDerivs``).  The laws and solves it relies on (``_compiled_function``,
``compute_lm_with_constant_vm``, ...) are those of the material.
"""

from __future__ import annotations

import math

import casadi as ca

from ..evaluation import Value, is_symbolic
from .equilibrium_solve import RootSolveError, check_scalar


class ArtiSynthStepping:
    """The compliant-tendon state and stepping of an equilibrium muscle."""

    # -- state (compliant tendon) -------------------------------------------------------
    _STATE_FIELDS = ("length", "length_prev", "muscle_length", "muscle_length_prev",
                     "muscle_vel", "h", "muscle_length_valid", "length_valid",
                     "dm", "dv", "dt", "tendon_norm", "passive_norm")

    def _reset_state(self):
        """ArtiSynth's initial state: h = -1 and nothing valid yet."""
        self._length = self._length_prev = 0.0
        self._muscle_length = self._muscle_length_prev = 0.0
        self._muscle_vel = 0.0
        self._h = -1.0
        self._muscle_length_valid = self._length_valid = False
        self._dm = self._dv = self._dt = 0.0
        self._tendon_norm = self._passive_norm = 0.0

    def has_state(self) -> bool:
        """True for a compliant tendon (the muscle length is a state)."""
        return not self.rigid_tendon

    def requires_advance(self) -> bool:
        """True when the material has stepping state (a compliant tendon)."""
        return not self.rigid_tendon

    def get_state(self) -> dict:
        """The stepping state, as a dict (for :meth:`set_state`)."""
        return {name: getattr(self, "_" + name) for name in self._STATE_FIELDS}

    def set_state(self, state: dict) -> None:
        """Restore a state returned by :meth:`get_state`."""
        unknown = set(state) - set(self._STATE_FIELDS)
        if unknown:
            raise ValueError(f"unknown state fields {sorted(unknown)}; "
                             f"fields are {list(self._STATE_FIELDS)}")
        for name, value in state.items():
            setattr(self, "_" + name, value)

    def get_muscle_length(self) -> float:
        """The current muscle length lm."""
        return self._muscle_length

    def set_muscle_length(self, lm: float) -> None:
        """Set the muscle length and its previous-step value (ArtiSynth's
        ``setMuscleLength``; like ArtiSynth, the first :meth:`compute_f` still
        re-initializes ``lm_prev`` from its own arguments)."""
        lm = check_scalar("lm", lm, low=0.0)
        self._muscle_length = self._muscle_length_prev = lm

    def get_muscle_length_prev(self) -> float:
        """The muscle length at the start of the current step."""
        return self._muscle_length_prev

    def get_length(self) -> float:
        """The total length of the last solve."""
        return self._length

    def get_tendon_length(self) -> float:
        """The tendon length of the last solve (T with a rigid tendon)."""
        return self.tendon_slack_length if self.rigid_tendon \
            else self._length - self._muscle_length

    def get_muscle_velocity(self) -> float:
        """The muscle velocity vm of the last solve."""
        return self._muscle_vel

    def get_pennation_angle(self) -> float:
        """The pennation angle at the current muscle length."""
        return self.pennation_angle(self._length, self._muscle_length)

    def get_normalized_fibre_velocity(self) -> float:
        """vn at the current muscle length and velocity."""
        return self.normalized_fibre_velocity(self._length, self._muscle_length,
                                              self._muscle_vel)

    def get_step_size(self) -> float:
        """h of the current step (-1 before the first :meth:`advance_state`)."""
        return self._h

    def advance_state(self, t0: float, t1: float) -> None:
        """Start the step [t0, t1]: h = t1 - t0, lm_prev = lm (compliant tendon only)."""
        if self.rigid_tendon:
            return
        t0 = check_scalar("t0", t0)
        t1 = check_scalar("t1", t1)
        if not t1 > t0:
            raise ValueError(f"t1 must be greater than t0, got t0={t0!r}, t1={t1!r}")
        self._h = t1 - t0
        self._muscle_length_prev = self._muscle_length
        self._length_prev = self._length
        self._length_valid = False

    def copy(self) -> ArtiSynthStepping:
        """An independent copy, state included (like ArtiSynth's ``clone``, the
        cached solve is marked invalid so derivatives are recomputed)."""
        duplicate = super().copy()
        duplicate._compiled = dict(self._compiled)
        duplicate._length_valid = False
        return duplicate

    # -- stepping (ArtiSynth's updateMuscleLength and friends) ----------------------
    def _compute_derivs(self, l, lm, vm, a):
        """Store G's pieces and derivatives at (l, lm, vm, a) (``computeDerivs``)."""
        values = self._compiled_function(("derivatives",))(l, lm, vm, a)
        (_, self._dm, self._dv, self._dt, self._tendon_norm,
         self._passive_norm) = (float(v) for v in values)

    def compute_vm_from_ldot(self, ldot: float) -> float:
        """Muscle velocity estimated from ldot and the stored derivatives:
        Dt ldot / (Dm + Dt); ldot itself when the previous tendon was slack or
        Dm + Dt = 0; 0 when lm_prev = 0 (ArtiSynth's ``computeVmFromLdot``)."""
        T = self.tendon_slack_length
        denominator = self._dm + self._dt
        tendon_prev = self._length_prev - self._muscle_length_prev
        if self._muscle_length_prev == 0:
            return 0.0
        if tendon_prev <= T + 1e-8 * T or denominator == 0:
            return ldot
        return self._dt * ldot / denominator

    def initialize_lm_prev_from_ldot(self, l: float, ldot: float, excitation: float) -> None:
        """Seed lm_prev for the first solve: three passes of the equilibrium at
        l_prev = l - ldot h, first with vm = 0, then with vm from
        :meth:`compute_vm_from_ldot` (ArtiSynth's ``initializeLmPrevFromLdot``;
        with h = -1 before the first step, l_prev = l + ldot)."""
        vm = 0.0
        l_prev = l - ldot * self._h
        for k in range(3):
            lm_prev = self.compute_lm_with_constant_vm(l_prev, vm, excitation)
            self._muscle_length_prev, self._length_prev = lm_prev, l_prev
            self._compute_derivs(l_prev, lm_prev, vm, excitation)
            if k < 2:
                vm = self.compute_vm_from_ldot(ldot)
        return lm_prev

    def _update_muscle_length(self, l, ldot, a):
        """Solve for lm at (l, ldot) and store lm, vm and the derivatives."""
        if not self._muscle_length_valid and self._h != 0:
            self.initialize_lm_prev_from_ldot(l, ldot, a)
            self._muscle_length_valid = True
        if self.compute_lm_dot_from_ldot:
            vm = self.compute_vm_from_ldot(ldot)
            lm = self.compute_lm_with_constant_vm(l, vm, a)
        else:
            lm = self.compute_lm_with_vm_from_lm(l, ldot, a, self._h)
            vm = (lm - self._muscle_length_prev) / self._h
        self._compute_derivs(l, lm, vm, a)
        force = self.max_iso_force * self._tendon_norm
        if not all(math.isfinite(v) for v in (lm, vm, force, self._dm, self._dt)):
            raise RootSolveError(
                f"{type(self).__name__} step at l={l!r}, ldot={ldot!r}, a={a!r}: the solved "
                f"muscle length {lm!r} (velocity {vm!r}) gives a non-finite force or "
                "derivative", (0.0, l - self.tendon_slack_length), 0, lm, self._tendon_norm)
        self._length, self._muscle_length, self._muscle_vel = l, lm, vm

    def _ensure_solved(self, l, ldot, a):
        if not self._length_valid:
            self._update_muscle_length(l, ldot, a)
            self._length_valid = True

    def _step_arguments(self, method, l, ldot, excitation):
        for name, value in (("l", l), ("ldot", ldot), ("excitation", excitation)):
            if is_symbolic(value):
                raise TypeError(
                    f"{type(self).__name__}.{method} with a compliant tendon solves for the "
                    f"muscle length numerically and keeps state, so {name} cannot be a CasADi "
                    "symbol. For symbolic work use equilibrium_residual(l, lm, vm, excitation) "
                    "as an implicit constraint, or step_function() for one backward-Euler step "
                    "as a casadi.Function (or set rigid_tendon=True).")
        self.check_properties()
        return (check_scalar("l", l, low=0.0), check_scalar("ldot", ldot),
                check_scalar("excitation", excitation, low=0.0, high=1.0))

    def _series(self, derivative):
        """Fo D Dt / (Dm + Dt): a muscle-side derivative seen through the tendon."""
        denominator = self._dm + self._dt
        return self.max_iso_force * derivative * self._dt / denominator if denominator else 0.0

    def compute_f(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                  excitation: Value = 0.0) -> Value:
        """Tension.  Compliant tendon: solve the equilibrium for this step
        (always, as ArtiSynth) and return the tendon force Fo fT((l - lm)/T)."""
        if self.rigid_tendon:
            if isinstance(l, (int, float)):  # remembered as ArtiSynth does
                self._length, self._muscle_length = l, l - self.tendon_slack_length
            return super().compute_f(l, ldot, l0, excitation)
        l, ldot, a = self._step_arguments("compute_f", l, ldot, excitation)
        self._update_muscle_length(l, ldot, a)
        self._length_valid = True
        return self.max_iso_force * self._tendon_norm

    def compute_dfdl(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                     excitation: Value = 0.0) -> Value:
        """dF/dl.  Compliant tendon: Fo Dm Dt/(Dm + Dt) at the last solve (the
        derivative at fixed muscle velocity), with Dm, Dt by AD."""
        if self.rigid_tendon:
            return super().compute_dfdl(l, ldot, l0, excitation)
        self._ensure_solved(*self._step_arguments("compute_dfdl", l, ldot, excitation))
        return self._series(self._dm)

    def compute_dfdldot(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                        excitation: Value = 0.0) -> Value:
        """dF/dldot.  Compliant tendon: Fo Dv Dt/(Dm + Dt) at the last solve, with
        Dv = d(ff ca)/dvm by AD (ArtiSynth drops the fV slope from Dv when vn is
        exactly 0; here it is kept)."""
        if self.rigid_tendon:
            return super().compute_dfdldot(l, ldot, l0, excitation)
        self._ensure_solved(*self._step_arguments("compute_dfdldot", l, ldot, excitation))
        return self._series(self._dv)

    def compute_passive_f(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                          excitation: Value = 0.0) -> Value:
        """Force with zero activation.  Compliant tendon: Fo ca (fP + beta vn) at
        the current solved muscle length and velocity (solving first if needed)."""
        if self.rigid_tendon:
            return super().compute_f(l, ldot, l0, 0.0)
        self._ensure_solved(*self._step_arguments("compute_passive_f", l, ldot, excitation))
        return self.max_iso_force * self._passive_norm

    def function(self) -> ca.Function:
        """The closed-form ``(l, ldot, l0, excitation) -> (F, dF/dl, dF/dldot)``; rigid
        tendon only (a compliant tendon has state: use :meth:`step_function`)."""
        if not self.rigid_tendon:
            raise ValueError(
                f"{type(self).__name__} with a compliant tendon has state; use step_function() "
                "for one backward-Euler step, or equilibrium_residual() as a constraint")
        return super().function()
