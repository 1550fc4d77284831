"""The axial material base class: one force law, its derivatives by AD, and a
cached ``casadi.Function``."""

from __future__ import annotations

import copy
import warnings

import casadi as ca

from ..attributes import CheckedAttributes
from ..evaluation import (Value, elementwise_derivative, evaluate_numeric, evaluate_symbolic,
                          guarded_function, is_symbolic)
from .properties import Property, Range

ARGUMENT_NAMES = ("l", "ldot", "l0", "excitation")


class AxialMaterial(CheckedAttributes):
    """Base of all point-to-point materials.

    A subclass writes its law once, in :meth:`force`, with CasADi operations;
    :meth:`compute_f`, :meth:`compute_dfdl`, :meth:`compute_dfdldot` and
    :meth:`function` all follow from it (derivatives by automatic
    differentiation).  Inputs may be floats, NumPy arrays (elementwise, with
    broadcasting), ``casadi.DM`` or CasADi SX/MX, and the result has the same
    kind.

    ``l`` is the spring length, ``ldot`` its rate of change, ``l0`` the rest
    length of the spring component, and ``excitation`` the activation in [0, 1].
    The result is the tension: positive pulls the end points together.

    Bad input (see :mod:`symmuscle.evaluation`): a NaN argument gives NaN
    outputs (also in :meth:`function` and its generated C); a numeric
    excitation outside [0, 1] raises ``ValueError`` (symbolic excitations are
    the caller's to bound, as an optimal control problem does); arrays of
    mismatched shapes raise ``ValueError``.
    """

    def __init__(self):
        self._function = None

    # -- properties --------------------------------------------------------
    @classmethod
    def property_descriptors(cls) -> dict:
        """All :class:`Property` descriptors of this class, by name, base classes first."""
        found = {}
        for klass in reversed(cls.__mro__):
            for name, value in vars(klass).items():
                if isinstance(value, Property):
                    found[name] = value
        return found

    def properties(self) -> dict:
        """Current property values, by snake_case name."""
        return {name: getattr(self, name) for name in self.property_descriptors()}

    def set_properties(self, **values: Value) -> AxialMaterial:
        """Set several properties at once; all are checked before any is changed."""
        descriptors = self.property_descriptors()
        checked = {}
        for name, value in values.items():
            if name not in descriptors:
                raise ValueError(f"{type(self).__name__} has no property {name!r}; "
                                 f"properties are {sorted(descriptors)}")
            checked[name] = descriptors[name].check(type(self).__name__, value)
        for name, value in checked.items():
            setattr(self, name, value)
        return self

    def _property_changed(self, name):
        self._function = None
        self._constants = {}

    def _constant(self, key: str, build):
        """``build()``, computed once per property set (what depends on the
        properties only: curves, bounds); an exception is raised each time."""
        constants = self.__dict__.setdefault("_constants", {})
        if key not in constants:
            constants[key] = build()
        return constants[key]

    def has_symbolic_properties(self) -> bool:
        """True when a property is a CasADi symbol (parameter estimation)."""
        return any(is_symbolic(v) for v in self.properties().values())

    def check_properties(self) -> None:
        """Check relations between properties (each property's own range is
        checked when it is set).  Raises ``ValueError``."""

    def require_positive(self, name: str, purpose: str) -> None:
        """``ValueError`` unless property ``name`` is > 0 (symbols pass), for ``purpose``."""
        value = getattr(self, name)
        if not is_symbolic(value) and value <= 0:
            raise ValueError(f"{type(self).__name__}.{name} must be in (0, inf) {purpose}, "
                             f"got {value!r}")

    def require_greater(self, larger: str, smaller: str) -> None:
        """``ValueError`` unless property ``larger`` exceeds property ``smaller``."""
        big, small = getattr(self, larger), getattr(self, smaller)
        if not (is_symbolic(big) or is_symbolic(small)) and big <= small:
            raise ValueError(f"{type(self).__name__}.{larger} must be greater than {smaller} "
                             f"(got {larger}={big!r}, {smaller}={small!r})")

    # -- the law -----------------------------------------------------------
    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        """The tension as a CasADi expression of scalar symbols."""
        raise NotImplementedError

    def _outputs(self, l, ldot, l0, excitation):
        f = self.force(l, ldot, l0, excitation)
        return [f, elementwise_derivative(f, l), elementwise_derivative(f, ldot)]

    def _evaluate(self, l, ldot, l0, excitation):
        args = (l, ldot, l0, excitation)
        self.check_properties()
        if self.has_symbolic_properties() or any(is_symbolic(a) for a in args):
            return evaluate_symbolic(self._outputs, args, ARGUMENT_NAMES,
                                     self.properties().values())
        return evaluate_numeric(self.function(), args, ARGUMENT_NAMES)

    def compute_f(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                  excitation: Value = 0.0) -> Value:
        """Tension F(l, ldot, l0, excitation)."""
        return self._evaluate(l, ldot, l0, excitation)[0]

    def compute_dfdl(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                     excitation: Value = 0.0) -> Value:
        """dF/dl, by automatic differentiation of :meth:`force`."""
        return self._evaluate(l, ldot, l0, excitation)[1]

    def compute_dfdldot(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0,
                        excitation: Value = 0.0) -> Value:
        """dF/dldot, by automatic differentiation of :meth:`force`."""
        return self._evaluate(l, ldot, l0, excitation)[2]

    def compute_passive_f(self, l: Value, ldot: Value = 0.0, l0: Value = 0.0) -> Value:
        """The force with zero excitation (ArtiSynth's ``computePassiveF``)."""
        return self.compute_f(l, ldot, l0, 0.0)

    def function(self) -> ca.Function:
        """``casadi.Function`` (l, ldot, l0, excitation) -> (F, dF/dl, dF/dldot),
        with the current property values built in (cached until a property
        changes)."""
        if self.has_symbolic_properties():
            raise ValueError(
                f"{type(self).__name__}.function() needs numeric properties; with symbolic "
                "properties call compute_f() on symbols instead")
        if self._function is None:
            self.check_properties()
            symbols = [ca.SX.sym(n) for n in ARGUMENT_NAMES]
            self._function = guarded_function(type(self).__name__, symbols,
                                              self._outputs(*symbols), list(ARGUMENT_NAMES),
                                              ["F", "dFdl", "dFdldot"])
        return self._function

    # -- housekeeping ------------------------------------------------------
    def copy(self) -> AxialMaterial:
        """An independent copy (what ``set_material`` stores)."""
        duplicate = copy.copy(self)
        duplicate.__dict__ = dict(self.__dict__)
        duplicate._function = None
        duplicate._constants = {}
        return duplicate

    def __eq__(self, other):
        return type(self) is type(other) and self.properties() == other.properties()

    __hash__ = object.__hash__

    def __repr__(self):
        body = ", ".join(f"{k}={v!r}" for k, v in self.properties().items())
        return f"{type(self).__name__}({body})"


class ScaledMuscleMaterial(AxialMaterial):
    """Base of ConstantAxialMuscle, LinearAxialMuscle and PeckAxialMuscle, which
    share ArtiSynth's ``AxialMuscleMaterialBase`` properties.

    ``force_scaling`` is deprecated, as in ArtiSynth.  Here every constructor
    and factory gives it the value 1 (some ArtiSynth constructors leave 1000);
    setting any other value warns with ``DeprecationWarning``.
    """

    max_force = Property(1.0, "maximum contractile force", Range(0.0))
    opt_length = Property(0.0, "optimal length", Range(0.0))
    max_length = Property(1.0, "length of maximum passive force", Range(0.0))
    passive_fraction = Property(0.0, "passive force as a fraction of max_force", Range(0.0))
    tendon_ratio = Property(0.0, "tendon to fibre length ratio", Range(0.0, 1.0, high_open=True))
    damping = Property(0.0, "damping coefficient", Range(0.0))
    force_scaling = Property(1.0, "deprecated uniform force scale", Range(0.0, low_open=True))

    def _property_changed(self, name):
        super()._property_changed(name)
        if name == "force_scaling" and self.force_scaling != 1.0:
            warnings.warn(f"{type(self).__name__}.force_scaling is deprecated; keep it at 1 and "
                          "scale max_force and damping instead", DeprecationWarning, stacklevel=3)

    def normalized_passive_length(self, l: Value) -> Value:
        """r = (l - lopt)/(lmax - lopt) limited to [0, 1] (manual eqs. 4.3, 4.6)."""
        lopt, lmax = self.opt_length, self.max_length
        ramp = (l - lopt) / (lmax - lopt)
        return ca.if_else(l <= lopt, 0, ca.if_else(l <= lmax, ramp, 1))
