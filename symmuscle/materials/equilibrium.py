"""Equilibrium muscles: a pennated muscle in series with a tendon (manual 4.5.3-4.5.4).

Notation (lengths in model units):

* ``l`` total muscle-tendon length, ``lm`` muscle length along the line of
  action, ``vm = d lm/dt``, ``a`` the activation (the excitation);
* ``H = lo sin(phi_o)`` the constant height of the fibre (constant-height
  pennation model), ``lf = sqrt(H^2 + lm^2)`` the fibre length,
  ``ca = lm / lf`` the cosine of the pennation angle;
* ``ln = lf / lo`` and ``vn = vm ca / (lo Vmax)`` the normalized fibre length
  and velocity (eq. 4.12);
* normalized fibre force ``ff = a fL(ln) fV(vn, a) + fP(ln) + beta vn``
  (eq. 4.13 divided by Fo; fV = 1 when ``ignore_force_velocity``);
* muscle force ``Fm = Fo ff ca``, tendon force ``Ft = Fo fT((l - lm)/T)``;
* equilibrium residual (eq. 4.11 divided by Fo) ``G = ff ca - fT((l - lm)/T)``.

With ``rigid_tendon`` the tendon length is T, ``lm = l - T``, ``vm = ldot`` and
the force is ``Fm`` (0 if ca < 0): a closed form, evaluated like every other
material (floats, NumPy, CasADi symbols).

With a compliant tendon (the default) the material has a state, as in
ArtiSynth: the muscle length ``lm`` and its value ``lm_prev`` at the start of
the step.  Each :meth:`~EquilibriumAxialMuscle.compute_f` solves
``G(l, lm, (lm - lm_prev)/h, a) = 0`` for ``lm`` in ``[0, l - T]`` (backward
Euler on the muscle length) and returns the tendon force;
:meth:`~EquilibriumAxialMuscle.advance_state` moves to the next step.  The
numbers follow ArtiSynth's ``EquilibriumAxialMuscle`` (same fallbacks,
tolerances, first-call initialization and derivative formulas).  For symbolic
work use :meth:`~EquilibriumAxialMuscle.equilibrium_residual` as an implicit
constraint, or :meth:`~EquilibriumAxialMuscle.step_function` (one backward-Euler
step as a code-generable ``casadi.Function``).

Slack tendons in a model DAE.  While the tendon is slack (``l - lm < T``, so
fT = 0) and the muscle carries no force (no activation, fibre shorter than
optimal, no fibre damping), ``G`` is 0 for a whole interval of ``lm`` and
does not depend on ``lm_dot``: the implicit equation leaves the muscle length
undetermined and Newton's matrix is singular.  ArtiSynth's root finder then
returns ``lm = l - T`` (the tendon exactly at its slack length; 0 when
``l <= T``).  The model DAE therefore uses
:meth:`~EquilibriumAxialMuscle.regularized_residual`
``R = ff ca - fR(e)``, ``e = (l - lm)/T - 1`` the tendon strain, with the
tendon curve regularized below ``e0 = slack_transition_strain``:

* ``e >= e0``: ``fR = fT(1 + e)`` (the residual is exactly ``G``);
* ``0 <= e < e0``: the cubic Hermite from ``(0, 0, slope k)`` to
  ``(e0, fT(1 + e0), fT'(1 + e0))`` with ``k = fT(1 + e0)/e0`` (C1, and
  increasing for tendon toes with ``e0 fT' <= 2.8 fT`` at ``e0``: linear to
  cubic toes, all the curves here);
* ``e < 0`` (slack): ``fR = -k (lm - max(l - T, 0))/T``, a stiff linear
  term that holds ``lm`` at ArtiSynth's ``l - T`` whenever the muscle force
  is 0 and is never active when the muscle pulls (the root is then taut).

``dR/dlm >= k'/T > 0`` in every state (fibre damping 0 included), so the
Jacobian stays non-singular across the transition.  The tension of the DAE
is :meth:`~EquilibriumAxialMuscle.regularized_tendon_force`, ``Fo fR`` for
``e > 0`` and 0 while slack.  Where the tendon strain exceeds ``e0`` the
trace is ArtiSynth's; inside the band the tendon force differs from
ArtiSynth's by less than ``Fo fT(1 + e0)`` (1.3e-5 Fo for Millard's curve at
the default e0 = 1e-4).  ``slack_transition_strain = 0`` gives back the plain
``G`` (singular while slack).
"""

from __future__ import annotations

import math
import threading

import casadi as ca

from ..evaluation import Value, evaluate_numeric, evaluate_symbolic, guarded_function, is_symbolic
from .base import AxialMaterial
from .equilibrium_solve import (GTOL, CompiledFunction, check_scalar, find_muscle_length,
                                solve_inputs_in_range, symbolic_muscle_length)
from .equilibrium_stepping import ArtiSynthStepping
from .properties import Property, Range

#: Argument names of the symbolic residual and its pieces.
RESIDUAL_ARGUMENTS = ("l", "lm", "vm", "excitation")

#: Safeguarded Newton iterations of :meth:`EquilibriumAxialMuscle.step_function`.
STEP_ITERATIONS = 30

#: Iterations of :meth:`EquilibriumAxialMuscle.static_solve_function` (no warm start).
STATIC_ITERATIONS = 40

#: Compiled functions shared between materials with equal properties, one
#: cache per thread: the numeric ones hold call buffers, which two threads
#: must not share.
_FUNCTION_CACHES = threading.local()
_FUNCTION_CACHE_SIZE = 256


def _function_cache() -> dict:
    """This thread's cache of compiled functions."""
    cache = getattr(_FUNCTION_CACHES, "functions", None)
    if cache is None:
        cache = _FUNCTION_CACHES.functions = {}
    return cache


def tendon_force_state_property() -> Property:
    """The switch ``tendon_force_state`` of the materials with De Groote's
    implicit tendon-force formulation (DeGrooteFregly2016, Millard2012).

    In a model the normalized tendon force ``ft`` is then the state instead
    of the muscle length, its rate ``dft`` a free variable, and

        lT = T fT^-1(ft),  lm = l - lT,  vm = ldot - T dft / fT'(lT / T),
        residual = ff(lm, vm, a) cos(phi) - ft = 0

    (:meth:`EquilibriumAxialMuscle.implicit_tendon_force_residual`; each
    material supplies only its tendon curve's inverse and slope).  Where the
    tendon curve is 0 below slack (clipped), ``ft <= 0`` is a slack tendon:
    the tension is ``Fo max(ft, 0)`` and the state equals the (non-positive)
    muscle force; the material either holds ``lT = T`` there (``lm = l - T``,
    ``vm = ldot``) or inverts the slack regularization of the model DAE
    (``fR = k e`` below slack: Millard2012's default).
    """
    return Property(False, "in a model, use the normalized tendon force as the state "
                    "(De Groote's implicit formulation) instead of the muscle length",
                    kind=bool)


class EquilibriumAxialMuscle(ArtiSynthStepping, AxialMaterial):
    """Base of Millard2012AxialMuscle and Thelen2003AxialMuscle.

    Constructor order as ArtiSynth: ``(fmax, lopt, tslack, opt_pen_ang)``.
    Subclasses supply the four curves.  See the module documentation for the
    stepping protocol of the compliant-tendon mode.
    """

    max_iso_force = Property(1000.0, "maximum isometric force Fo", Range(0.0))
    opt_fibre_length = Property(0.1, "optimal fibre length lo", Range(0.0, low_open=True))
    tendon_slack_length = Property(0.2, "tendon slack length T", Range(0.0))
    opt_pennation_angle = Property(0.0, "pennation angle at optimal fibre length (rad)",
                                   Range(0.0, math.pi / 2, high_open=True))
    max_contraction_velocity = Property(10.0, "maximum contraction velocity Vmax (lo/s)",
                                        Range(0.0, low_open=True))
    fibre_damping = Property(0.0, "damping beta on the normalized fibre velocity", Range(0.0))
    rigid_tendon = Property(False, "treat the tendon as rigid, of length T", kind=bool)
    ignore_force_velocity = Property(False, "replace the force-velocity curve by 1", kind=bool)
    slack_transition_strain = Property(
        1e-4, "tendon strain e0 below which a model DAE's equilibrium residual is "
        "regularized for slack tendons (0: the plain residual)", Range(0.0, 0.1))
    compute_lm_dot_from_ldot = Property(
        False, "estimate the muscle velocity from ldot and solve with it held constant",
        kind=bool, artisynth="computeLmDotFromLDot")

    def __init__(self, fmax=1000.0, lopt=0.1, tslack=0.2, opt_pen_ang=0.0):
        self._compiled = {}
        self._reset_state()
        super().__init__()
        self.set_properties(max_iso_force=fmax, opt_fibre_length=lopt,
                            tendon_slack_length=tslack, opt_pennation_angle=opt_pen_ang)

    # -- curves (subclasses) ----------------------------------------------
    def active_force_length(self, ln: Value) -> Value:
        """fL(ln), the active force-length curve at normalized fibre length ``ln``."""
        raise NotImplementedError

    def passive_force_length(self, ln: Value) -> Value:
        """fP(ln), the passive force-length curve."""
        raise NotImplementedError

    def force_velocity(self, vn: Value, activation: Value) -> Value:
        """fV(vn), the force-velocity curve at normalized fibre velocity ``vn``
        (``activation`` for curves that depend on it, as Thelen's)."""
        raise NotImplementedError

    def tendon_force_length(self, ltn: Value) -> Value:
        """fT(ltn), the tendon force-length curve at normalized tendon length ``ltn``."""
        raise NotImplementedError

    def check_properties(self) -> None:
        """A compliant tendon needs a positive slack length."""
        if not self.rigid_tendon:
            self._require_compliant_tendon()

    def _require_compliant_tendon(self):
        self.require_positive("tendon_slack_length",
                              "for a compliant tendon (set rigid_tendon=True for T = 0)")

    def _property_changed(self, name):
        super()._property_changed(name)
        self._compiled = {}

    # -- the law, as CasADi expressions of scalars ----------------------------
    @property
    def fibre_height(self) -> Value:
        """H = lo sin(phi_o), the constant fibre height."""
        angle = self.opt_pennation_angle
        sin = ca.sin(angle) if is_symbolic(angle) else math.sin(angle)
        return self.opt_fibre_length * sin

    def _has_pennation(self) -> bool:
        """False when H = 0 (or H^2 underflows to 0, which would make ca = 0/0 at lm = 0)."""
        H = self.fibre_height
        return is_symbolic(H) or H * H != 0

    def _fibre_length(self, lm):
        """lf = sqrt(H^2 + lm^2) (lf = lm without pennation)."""
        if not self._has_pennation():
            return lm
        H = self.fibre_height
        return ca.sqrt(H * H + lm * lm)

    def _cos_pennation(self, lm):
        """ca = lm / lf (1 without pennation)."""
        if not self._has_pennation():
            return 1 + 0 * lm
        return lm / self._fibre_length(lm)

    def _normalized_fibre_velocity(self, lm, vm):
        """vn = vm ca / (lo Vmax), eq. (4.12)."""
        return vm * self._cos_pennation(lm) / (self.opt_fibre_length
                                                 * self.max_contraction_velocity)

    def _normalized_fibre_force(self, lm, vm, a):
        """ff = a fL fV + fP + beta vn, eq. (4.13) divided by Fo."""
        ln = self._fibre_length(lm) / self.opt_fibre_length
        vn = self._normalized_fibre_velocity(lm, vm)
        a = self._activation(a)
        fv = 1 if self.ignore_force_velocity else self.force_velocity(vn, a)
        return a * self.active_force_length(ln) * fv + self.passive_force_length(ln) \
            + self._damping() * vn

    # Hooks for OpenSim's rules (symmuscle.materials.opensim_rules.OpenSimRules).
    def _activation(self, a):
        """The activation the fibre uses (the argument here)."""
        return a

    def _damping(self):
        """The damping beta in force (``fibre_damping`` here)."""
        return self.fibre_damping

    def _minimum_muscle_length(self):
        """The lower end of the muscle-length solves (0 here)."""
        return 0.0

    def _muscle_part(self, lm, vm, a):
        """ff ca: the muscle force along the line of action, divided by Fo."""
        return self._normalized_fibre_force(lm, vm, a) * self._cos_pennation(lm)

    def _tendon_part(self, l, lm):
        """fT((l - lm)/T): the tendon force divided by Fo."""
        return self.tendon_force_length((l - lm) / self.tendon_slack_length)

    def _passive_part(self, lm, vm):
        """ca (fP + beta vn): the passive muscle force divided by Fo."""
        ln = self._fibre_length(lm) / self.opt_fibre_length
        vn = self._normalized_fibre_velocity(lm, vm)
        return self._cos_pennation(lm) * (self.passive_force_length(ln)
                                          + self._damping() * vn)

    def _residual(self, l, lm, vm, a):
        """G = ff ca - fT((l - lm)/T), eq. (4.11) divided by Fo."""
        return self._muscle_part(lm, vm, a) - self._tendon_part(l, lm)

    # -- slack tendons in a model DAE (see the module documentation) ---------------
    def _slack_regularized(self) -> bool:
        """Whether the DAE regularizes this tendon curve below the transition strain
        (its fT is 0 below slack, and the transition strain is not 0)."""
        e0 = self.slack_transition_strain
        return is_symbolic(e0) or e0 > 0

    def _transition_knot(self, like):
        """(e0, fT(1 + e0), fT'(1 + e0)) as expressions of the kind of ``like``."""
        kind = ca.MX if isinstance(like, ca.MX) else ca.SX
        e0 = self.slack_transition_strain
        s = kind.sym("ltn")
        curve = self.tendon_force_length(s)
        slope = ca.jacobian(curve, s)
        knot = 1 + e0 if is_symbolic(e0) else kind(1 + e0)
        value, slope = ca.substitute([curve, slope], [s], [knot])
        return e0, value, slope

    def _regularized_tendon_curve(self, l, lm):
        """fR(e) of the module documentation: the tendon force / Fo of the DAE,
        with its slack branch (negative) included."""
        if not self._slack_regularized():
            return self._tendon_part(l, lm)
        T = self.tendon_slack_length
        ltn = (l - lm) / T
        strain = ltn - 1
        e0, f0, slope0 = self._transition_knot(strain)
        k = f0 / e0
        # cubic Hermite in u = e / e0 from (0, value 0, slope k e0 = f0) to
        # (1, value f0, slope e0 fT'(1 + e0))
        u = strain / e0
        start_slope, end_value, end_slope = u * (1 - u) ** 2, u * u * (3 - 2 * u), u * u * (u - 1)
        band = f0 * start_slope + f0 * end_value + e0 * slope0 * end_slope
        slack = -k * (lm - ca.fmax(l - T, 0)) / T
        return ca.if_else(strain >= e0, self.tendon_force_length(ltn),
                          ca.if_else(strain >= 0, band, slack))

    def _regularized_pair(self, l, lm, vm, a):
        """(R, tension / Fo) of the DAE from one evaluation of fR: the tension is
        fR while taut and 0 while slack (fR < 0 exactly there)."""
        curve = self._regularized_tendon_curve(l, lm)
        tension = ca.fmax(curve, 0) if self._slack_regularized() else curve
        return self._muscle_part(lm, vm, a) - curve, tension

    def _regularized_tendon_part(self, l, lm):
        """The DAE's tension / Fo: fR while taut, 0 while slack."""
        return self._regularized_pair(l, lm, 0, 0)[1]

    def _regularized_residual(self, l, lm, vm, a):
        """R = ff ca - fR(e): G with the slack regularization."""
        return self._regularized_pair(l, lm, vm, a)[0]

    #: The named quantities of the public laws, as builders of (l, lm, vm, a).
    _PIECES = {
        "fibre_length": lambda m, l, lm, vm, a: m._fibre_length(lm),
        "cos_pennation": lambda m, l, lm, vm, a: m._cos_pennation(lm),
        "pennation_angle": lambda m, l, lm, vm, a: ca.acos(m._cos_pennation(lm)),
        "normalized_fibre_length":
            lambda m, l, lm, vm, a: m._fibre_length(lm) / m.opt_fibre_length,
        "normalized_fibre_velocity":
            lambda m, l, lm, vm, a: m._normalized_fibre_velocity(lm, vm),
        "normalized_tendon_length": lambda m, l, lm, vm, a: (l - lm) / m.tendon_slack_length,
        "normalized_fibre_force": lambda m, l, lm, vm, a: m._normalized_fibre_force(lm, vm, a),
        "muscle_force": lambda m, l, lm, vm, a: m.max_iso_force * m._muscle_part(lm, vm, a),
        "tendon_force": lambda m, l, lm, vm, a: m.max_iso_force * m._tendon_part(l, lm),
        "passive_muscle_force":
            lambda m, l, lm, vm, a: m.max_iso_force * m._passive_part(lm, vm),
        "equilibrium_residual": lambda m, l, lm, vm, a: m._residual(l, lm, vm, a),
        "regularized_residual":
            lambda m, l, lm, vm, a: m._regularized_residual(l, lm, vm, a),
        "regularized_tendon_force":
            lambda m, l, lm, vm, a: m.max_iso_force * m._regularized_tendon_part(l, lm),
    }

    # -- public laws: floats, NumPy arrays, DM or CasADi symbols ------------------
    def _law(self, name, l, lm, vm, excitation):
        """Evaluate piece ``name`` at (l, lm, vm, excitation)."""
        args = (l, lm, vm, excitation)
        if self.has_symbolic_properties() or any(is_symbolic(v) for v in args):
            build = lambda *s: [self._PIECES[name](self, *s)]  # noqa: E731
            return evaluate_symbolic(build, args, RESIDUAL_ARGUMENTS,
                                     self.properties().values())[0]
        return evaluate_numeric(self._compiled_function(("law", name)), args)[0]

    def fibre_length(self, lm: Value) -> Value:
        """lf = sqrt(H^2 + lm^2) (lf = lm without pennation)."""
        return self._law("fibre_length", 0.0, lm, 0.0, 0.0)

    def cos_pennation(self, lm: Value) -> Value:
        """ca = cos(phi) = lm / lf (1 without pennation)."""
        return self._law("cos_pennation", 0.0, lm, 0.0, 0.0)

    def normalized_fibre_force(self, lm: Value, vm: Value, excitation: Value) -> Value:
        """ff = a fL fV + fP + beta vn (eq. 4.13 divided by Fo)."""
        return self._law("normalized_fibre_force", 0.0, lm, vm, excitation)

    def pennation_angle(self, l: Value, lm: Value, vm: Value = 0.0,
                        excitation: Value = 0.0) -> Value:
        """phi = acos(lm / lf)."""
        return self._law("pennation_angle", l, lm, vm, excitation)

    def normalized_fibre_length(self, l: Value, lm: Value, vm: Value = 0.0,
                                excitation: Value = 0.0) -> Value:
        """ln = lf / lo."""
        return self._law("normalized_fibre_length", l, lm, vm, excitation)

    def normalized_fibre_velocity(self, l: Value, lm: Value, vm: Value,
                                  excitation: Value = 0.0) -> Value:
        """vn = vm ca / (lo Vmax)."""
        return self._law("normalized_fibre_velocity", l, lm, vm, excitation)

    def normalized_tendon_length(self, l: Value, lm: Value, vm: Value = 0.0,
                                 excitation: Value = 0.0) -> Value:
        """ltn = (l - lm) / T."""
        return self._law("normalized_tendon_length", l, lm, vm, excitation)

    def muscle_force(self, l: Value, lm: Value, vm: Value, excitation: Value) -> Value:
        """Fm = Fo ff ca, the fibre force projected on the line of action."""
        return self._law("muscle_force", l, lm, vm, excitation)

    def tendon_force(self, l: Value, lm: Value, vm: Value = 0.0, excitation: Value = 0.0) -> Value:
        """Ft = Fo fT((l - lm)/T)."""
        return self._law("tendon_force", l, lm, vm, excitation)

    def passive_muscle_force(self, l: Value, lm: Value, vm: Value = 0.0,
                             excitation: Value = 0.0) -> Value:
        """Fo ca (fP + beta vn): the muscle force at zero activation."""
        return self._law("passive_muscle_force", l, lm, vm, excitation)

    def equilibrium_residual(self, l: Value, lm: Value, vm: Value, excitation: Value) -> Value:
        """G = ff ca - fT((l - lm)/T): muscle minus tendon force, divided by Fo."""
        return self._law("equilibrium_residual", l, lm, vm, excitation)

    def regularized_residual(self, l: Value, lm: Value, vm: Value, excitation: Value) -> Value:
        """R = ff ca - fR(e): the equilibrium residual of a model DAE, equal to
        :meth:`equilibrium_residual` where the tendon strain is at least
        ``slack_transition_strain`` and regularized below it so that a slack
        tendon holds ``lm = max(l - T, 0)`` (see the module documentation)."""
        return self._law("regularized_residual", l, lm, vm, excitation)

    def regularized_tendon_force(self, l: Value, lm: Value, vm: Value = 0.0,
                                 excitation: Value = 0.0) -> Value:
        """The tension of a model DAE: ``Fo fR(e)`` while the tendon is taut
        (:meth:`tendon_force` above the transition strain), 0 while slack."""
        return self._law("regularized_tendon_force", l, lm, vm, excitation)

    def regularized_equilibrium(self, l: Value, lm: Value, vm: Value,
                                excitation: Value) -> tuple[Value, Value]:
        """``(regularized_residual, regularized_tendon_force)`` from one
        evaluation of the regularized tendon curve (what a model DAE uses)."""
        args = (l, lm, vm, excitation)
        if self.has_symbolic_properties() or any(is_symbolic(v) for v in args):
            def build(l, lm, vm, a):
                residual, tension = self._regularized_pair(l, lm, vm, a)
                return [residual, self.max_iso_force * tension]
            # the tension must not depend on the rate vm (it is an output of the state)
            return tuple(evaluate_symbolic(build, args, RESIDUAL_ARGUMENTS,
                                           self.properties().values(), per_output_guard=True))
        return tuple(evaluate_numeric(self._compiled_function(("regularized_pair",)), args))

    # -- implicit tendon-force formulation (see tendon_force_state_property) ------
    def tendon_force_state_bounds(self) -> tuple[float, float]:
        """Default optimal-control bounds of the tendon-force state in a model
        (materials with a tendon-force formulation define them)."""
        raise NotImplementedError(self._no_tendon_force_state())

    def _no_tendon_force_state(self) -> str:
        return f"{type(self).__name__} has no tendon-force formulation"

    def _tendon_curve_clipped(self) -> bool:
        """Whether the tendon curve is 0 below slack, so that ``ft <= 0`` means a
        slack tendon (tension ``Fo max(ft, 0)``); materials with a tendon-force
        formulation say."""
        raise NotImplementedError(self._no_tendon_force_state())

    def _slack_at_nonpositive_force(self) -> bool:
        """Whether ``ft <= 0`` means ``lT = T`` (a clipped curve without an
        inverse there; materials inverting a regularized curve say no)."""
        return self._tendon_curve_clipped()

    def _normalized_tendon_length_at_force(self, ft):
        """fT^-1(ft), for ``ft`` in the curve's range (``ft > 0`` when clipped)."""
        raise NotImplementedError(self._no_tendon_force_state())

    def _tendon_stiffness_at_force(self, ft, ltn):
        """fT'(ltn) at ``ltn = fT^-1(ft)`` (both given: either may be the cheaper)."""
        raise NotImplementedError(self._no_tendon_force_state())

    def _taut_tendon_force(self, ft):
        """(taut, force): ``ft`` where the tendon may carry it and 1 (any value
        inside the curve's range) where a clipped tendon is slack, so that no
        branch of the expressions, nor of their derivatives, is evaluated
        outside the inverse's domain; ``taut`` is None where the inverse is
        defined for every ``ft``."""
        if not self._slack_at_nonpositive_force():
            return None, ft
        taut = ft > 0
        return taut, ca.if_else(taut, ft, 1)

    def tendon_length_from_force(self, ft: Value) -> Value:
        """lT = T fT^-1(ft); T for ft <= 0 when the curve is clipped and not
        inverted below slack (:meth:`_slack_at_nonpositive_force`)."""
        taut, force = self._taut_tendon_force(ft)
        ltn = self._normalized_tendon_length_at_force(force)
        if taut is not None:
            ltn = ca.if_else(taut, ltn, 1)
        return self.tendon_slack_length * ltn

    def tension_from_tendon_force(self, ft: Value) -> Value:
        """The tension of the tendon-force state ``ft``: ``Fo ft`` (``Fo max(ft, 0)``
        when the curve is clipped)."""
        if self._tendon_curve_clipped():
            ft = ca.fmax(ft, 0)
        return self.max_iso_force * ft

    def muscle_length_from_tendon_force(self, l: Value, ft: Value) -> Value:
        """lm = l - lT(ft)."""
        return l - self.tendon_length_from_force(ft)

    def muscle_velocity_from_tendon_force_rate(self, l: Value, ldot: Value, ft: Value,
                                               dft: Value) -> Value:
        """vm = ldot - dlT/dt, with dlT/dt = T dft / fT'(lT/T); dlT/dt = 0 while
        a clipped tendon is slack with lT = T (ft <= 0)."""
        taut, force = self._taut_tendon_force(ft)
        ltn = self._normalized_tendon_length_at_force(force)
        stretch_rate = self.tendon_slack_length * dft / self._tendon_stiffness_at_force(
            force, ltn)
        if taut is not None:
            stretch_rate = ca.if_else(taut, stretch_rate, 0)
        return ldot - stretch_rate

    def implicit_tendon_force_residual(self, l: Value, ldot: Value, ft: Value, dft: Value,
                                       excitation: Value) -> Value:
        """ff(lm, vm, a) cos(phi) - ft with lm, vm from (ft, dft): zero at equilibrium."""
        lm = self.muscle_length_from_tendon_force(l, ft)
        vm = self.muscle_velocity_from_tendon_force_rate(l, ldot, ft, dft)
        return self.normalized_fibre_force(lm, vm, excitation) * self.cos_pennation(lm) - ft

    # -- rigid tendon -----------------------------------------------------------
    def rigid_tendon_force(self, l: Value, ldot: Value, excitation: Value) -> Value:
        """Closed form with lm = l - T, vm = ldot; 0 when ca < 0."""
        lm = l - self.tendon_slack_length
        fm = self.max_iso_force * self._muscle_part(lm, ldot, excitation)
        return ca.if_else(self._cos_pennation(lm) < 0, 0, fm)

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        if self.rigid_tendon:
            return self.rigid_tendon_force(l, ldot, excitation)
        raise NotImplementedError(
            f"{type(self).__name__} with a compliant tendon is evaluated by solving the "
            "muscle-tendon equilibrium (compute_f, step_function); set rigid_tendon=True "
            "for the closed form")

    # -- compiled functions -------------------------------------------------------
    def _compiled_function(self, key):
        """A compiled function of the current properties, cached per property set."""
        found = self._compiled.get(key)
        if found is not None:
            return found
        if self.has_symbolic_properties():
            raise ValueError(
                f"{type(self).__name__}: numeric evaluation and solves need numeric "
                "properties; with symbolic properties use the laws on symbols "
                "(e.g. equilibrium_residual)")
        cache_key = (type(self), tuple(self.properties().items()), key)
        cache = _function_cache()
        found = cache.get(cache_key)
        if found is None:
            found = self._build_function(key)
            if len(cache) >= _FUNCTION_CACHE_SIZE:
                del cache[next(iter(cache))]
            cache[cache_key] = found
        self._compiled[key] = found
        return found

    def _build_function(self, key):
        kind, *rest = key
        if kind == "law":
            symbols = [ca.SX.sym(n) for n in RESIDUAL_ARGUMENTS]
            return ca.Function(rest[0], symbols, [self._PIECES[rest[0]](self, *symbols)],
                               list(RESIDUAL_ARGUMENTS), [rest[0]])
        if kind == "regularized_pair":
            symbols = [ca.SX.sym(n) for n in RESIDUAL_ARGUMENTS]
            residual, tension = self._regularized_pair(*symbols)
            return ca.Function("regularized_equilibrium", symbols,
                               [residual, self.max_iso_force * tension],
                               list(RESIDUAL_ARGUMENTS), ["residual", "tension"])
        self._require_compliant_tendon()
        if kind == "residual":
            x = ca.SX.sym("x", 4)
            g = ca.densify(self._residual(*ca.vertsplit(x)))
            return CompiledFunction(ca.Function("G", [x], [g]))
        if kind == "derivatives":
            return CompiledFunction(self._derivative_function())
        if kind == "step":
            return self._build_step_function(*rest)
        if kind == "static":
            return self._build_static_solve_function(*rest)
        raise KeyError(key)

    def _derivative_function(self) -> ca.Function:
        """[l, lm, vm, a] -> [G, Dm, Dv, Dt, fT, passive], the derivatives by AD:
        Dm = d(ff ca)/dlm and Dv = d(ff ca)/dvm at fixed vm, Dt = d fT/dl."""
        x = ca.SX.sym("x", 4)
        l, lm, vm, a = ca.vertsplit(x)
        muscle = self._muscle_part(lm, vm, a)
        tendon = self._tendon_part(l, lm)
        outputs = [muscle - tendon, ca.jacobian(muscle, lm), ca.jacobian(muscle, vm),
                   ca.jacobian(tendon, l), tendon, self._passive_part(lm, vm)]
        return ca.Function("derivatives", [x], [ca.densify(ca.vertcat(*outputs))])

    # -- the static solve -----------------------------------------------------------
    def _residual_of_lm(self, l, vm, a):
        """G as a Python function of lm (compiled; for the numeric solves)."""
        residual = self._compiled_function(("residual",))
        return lambda lm: float(residual(l, lm, vm, a)[0])

    def _find_lm(self, g, l, what):
        return find_muscle_length(g, l, self.tendon_slack_length, self.opt_fibre_length,
                                  what=f"{type(self).__name__} {what}")

    def compute_lm_with_constant_vm(self, l: float, vm: float, excitation: float) -> float:
        """The muscle length with G(l, lm, vm, a) = 0 for a fixed muscle velocity
        (ArtiSynth's ``computeLmWithConstantVm``).

        ``vm`` is taken as 0 when ``|vm/(lo Vmax)| < GTOL``.  Fallbacks: 0 for a
        slack tendon (l <= T) or when G(0) >= -GTOL; l - T when G(l - T) < -GTOL.
        Raises ``ValueError`` for invalid arguments and
        :class:`~symmuscle.materials.equilibrium_solve.RootSolveError` if the
        solve fails.
        """
        l = check_scalar("l", l, low=0.0)
        vm = check_scalar("vm", vm)
        a = check_scalar("excitation", excitation, low=0.0, high=1.0)
        if abs(vm / (self.opt_fibre_length * self.max_contraction_velocity)) < GTOL:
            vm = 0.0
        return self._find_lm(self._residual_of_lm(l, vm, a), l,
                             f"muscle length at l={l!r}, vm={vm!r}, a={a!r}")

    def compute_lm_with_vm_from_lm(self, l: float, ldot: float, excitation: float,
                                   h: float) -> float:
        """The muscle length with G(l, lm, (lm - lm_prev)/h, a) = 0: one
        backward-Euler step of the muscle length from the stored ``lm_prev``
        (ArtiSynth's ``computeLmWithVmFromLm``; ``ldot`` is unused there too)."""
        l = check_scalar("l", l, low=0.0)
        excitation = check_scalar("excitation", excitation, low=0.0, high=1.0)
        h = check_scalar("h", h)
        if h == 0:
            raise ValueError("h must be a nonzero step size (-1 before the first step)")
        residual = self._compiled_function(("residual",))
        lm_prev = self._muscle_length_prev
        g = lambda lm: float(residual(l, lm, (lm - lm_prev) / h, excitation)[0])  # noqa: E731
        return self._find_lm(g, l, f"step at l={l!r} from lm_prev={lm_prev!r}, h={h!r}")

    # -- the implicit step as a casadi.Function -------------------------------------
    def step_function(self, iterations: int = STEP_ITERATIONS) -> ca.Function:
        """One backward-Euler step of the muscle length as a ``casadi.Function``
        ``(l, lm_prev, h, excitation) -> (lm, F, residual)``.

        Solves G(l, lm, (lm - lm_prev)/h, a) = 0 on [0, l - T] with the
        fallbacks of :meth:`compute_lm_with_constant_vm` and ``iterations``
        bracketed Newton steps from lm_prev (code-generable; AD through it
        gives the implicit derivatives once converged).  ``F`` is the tendon
        force, ``residual`` the G reached.  Cached per property set.
        """
        return self._compiled_function(("step", int(iterations)))

    def static_solve_function(self, iterations: int = STATIC_ITERATIONS) -> ca.Function:
        """The constant-velocity solve as a ``casadi.Function``
        ``(l, vm, excitation) -> (lm, F, residual)`` (bracketed Newton from the
        middle of [0, l - T]; see :meth:`step_function`)."""
        return self._compiled_function(("static", int(iterations)))

    def _symbolic_solve(self, name, inputs, velocity_of_lm, guess, iterations):
        """Build ``name``: inputs (l, ..., excitation) as MX -> (lm, F, residual)."""
        l = inputs[0]
        low = self._minimum_muscle_length()   # solve for s = lm - low on [0, l - low - T]
        s, p = ca.SX.sym("s"), ca.SX.sym("p", len(inputs))
        p_values = ca.vertsplit(p)
        residual = ca.Function("G", [s, p], [self._residual(
            p_values[0], s + low, velocity_of_lm(s + low, *p_values), p_values[-1])])
        shifted, g = symbolic_muscle_length(residual, ca.vertcat(*inputs), l - low,
                                            self.tendon_slack_length, self.opt_fibre_length,
                                            guess - low, iterations)
        root = shifted + low
        l_sx, lm_sx = ca.SX.sym("l"), ca.SX.sym("lm")
        tendon = ca.Function("tendon_force", [l_sx, lm_sx],
                             [self.max_iso_force * self._tendon_part(l_sx, lm_sx)])
        return guarded_function(name, list(inputs), [root, tendon(l, root), g],
                                [str(s) for s in inputs], ["lm", "F", "residual"],
                                solve_inputs_in_range(inputs))

    def _build_step_function(self, iterations):
        inputs = [ca.MX.sym(n) for n in ("l", "lm_prev", "h", "excitation")]
        velocity = lambda lm, l, lm_prev, h, a: (lm - lm_prev) / h  # noqa: E731
        return self._symbolic_solve(f"{type(self).__name__}_step", inputs, velocity,
                                    inputs[1], iterations)

    def _build_static_solve_function(self, iterations):
        inputs = [ca.MX.sym(n) for n in ("l", "vm", "excitation")]
        scale = self.opt_fibre_length * self.max_contraction_velocity
        velocity = lambda lm, l, vm, a: ca.if_else(ca.fabs(vm / scale) < GTOL, 0, vm)  # noqa
        guess = 0.5 * (inputs[0] - self.tendon_slack_length)
        return self._symbolic_solve(f"{type(self).__name__}_static_solve", inputs, velocity,
                                    guess, iterations)
