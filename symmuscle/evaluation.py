"""Evaluate symbolic laws on floats, NumPy arrays or CasADi expressions.

Every law in symmuscle is written once, with CasADi operations on scalar
expressions.  This module turns such a law into something a user can call with
whatever they have:

* Python floats give a float, NumPy arrays give an array (broadcast
  elementwise), ``casadi.DM`` gives a ``DM``: all of these run through one
  cached ``casadi.Function``, so numbers and symbols follow the very same
  expression graph;
* ``casadi.SX`` / ``casadi.MX`` give an expression of the same type, built by
  substituting the arguments into the law.

Bad input never turns into a plausible number:

* a NaN argument gives NaN in every output at that element (numbers and
  symbols alike; in symbolic and generated code through :func:`propagate_nan`,
  since ``if_else``, ``fmin`` and ``fmax`` would otherwise swallow it);
* a number outside the range of a bounded argument (:data:`BOUNDED_ARGUMENTS`:
  the excitation, in [0, 1]) raises ``ValueError``; symbols are not checked;
* arguments that are not numbers, or arrays of mismatched shapes, raise
  ``ValueError`` naming the argument.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable, Sequence, Union

import casadi as ca
import numpy as np

SYMBOLIC_TYPES = (ca.SX, ca.MX)

#: Arguments with a bounded range, by name: numbers outside it raise ``ValueError``.
BOUNDED_ARGUMENTS = {"excitation": (0.0, 1.0)}

#: What a law accepts and returns: a float, a NumPy array, or a CasADi DM, SX or MX.
Value = Union[float, np.ndarray, ca.DM, ca.SX, ca.MX]

#: A CasADi expression (conditions, symbolic solves): SX or MX.
Symbolic = Union[ca.SX, ca.MX]


def is_symbolic(value: Any) -> bool:
    """True for CasADi SX or MX values (symbols or expressions)."""
    return isinstance(value, SYMBOLIC_TYPES)


def symbol_type(values: Iterable[Any]) -> type | None:
    """The CasADi symbol class that can hold all ``values`` (MX wins over SX).

    Returns ``None`` when every value is numeric.
    """
    found = None
    for value in values:
        if isinstance(value, ca.MX):
            return ca.MX
        if isinstance(value, ca.SX):
            found = ca.SX
    return found


def defined(*args: Value) -> Value:
    """Condition (elementwise): no argument is NaN (nor are +inf and -inf mixed).

    The arguments' sum is NaN exactly then, and ``x <= inf`` is false only for
    NaN; CasADi does not simplify it away (unlike ``x == x``)."""
    total = args[0]
    for arg in args[1:]:
        total = total + arg
    return total <= ca.inf


def nan_unless(condition: Value, value: Value) -> Value:
    """``value`` where ``condition`` holds, NaN elsewhere (symbolic, code-generable):
    ``value + if_else(condition, 0, nan)``, one addition per element."""
    return value + ca.if_else(condition, 0, math.nan)


def propagate_nan(outputs: Sequence[Value], arguments: Sequence[Value]) -> list:
    """``outputs`` (a list of expressions) made NaN wherever an argument is NaN."""
    condition = defined(*arguments)
    return [nan_unless(condition, out) for out in outputs]


def all_defined(value: Value) -> Value:
    """Condition: no entry of the (vector or matrix) expression ``value`` is NaN
    (nor are +inf and -inf mixed): their sum is NaN exactly then."""
    return ca.sum1(ca.vec(value)) <= ca.inf


def guarded_function(name: str, inputs: Sequence[Symbolic], outputs: Sequence[Symbolic],
                     name_in: Sequence[str], name_out: Sequence[str],
                     valid: Symbolic | None = None) -> ca.Function:
    """``casadi.Function(name, inputs, outputs, name_in, name_out)`` with every
    output NaN unless all inputs are free of NaN and the optional condition
    ``valid`` (an expression of the inputs) holds; code-generable."""
    condition = all_defined(ca.vertcat(*[ca.vec(i) for i in inputs]))
    if valid is not None:
        condition = ca.logic_and(condition, valid)
    return ca.Function(name, inputs, [nan_unless(condition, out) for out in outputs],
                       name_in, name_out)


def nan_guarded(function: ca.Function,
                valid: Callable[[list], Symbolic] | None = None) -> ca.Function:
    """``function`` wrapped by :func:`guarded_function`: every output NaN unless
    all inputs are free of NaN and ``valid(inputs)`` (an optional condition on
    the list of MX inputs) holds.  Same name, inputs and outputs.  (Building
    the function with :func:`guarded_function` avoids the extra call.)"""
    inputs = function.mx_in()
    return guarded_function(function.name(), inputs, function.call(inputs),
                            function.name_in(), function.name_out(),
                            None if valid is None else valid(inputs))


def check_bounded_arguments(args: Sequence[Value], names: Sequence[str]) -> None:
    """``ValueError`` when a numeric argument named in :data:`BOUNDED_ARGUMENTS`
    has a value outside its range (NaN passes: it propagates)."""
    for arg, name in zip(args, names):
        bounds = BOUNDED_ARGUMENTS.get(name)
        if bounds is None or is_symbolic(arg):
            continue
        values = _as_float_array(arg, name)
        low, high = bounds
        outside = (values < low) | (values > high)
        if np.any(outside):
            raise ValueError(f"{name} must be in [{low:g}, {high:g}] (NaN propagates), got "
                             f"{float(values[outside].flat[0])!r}")


def _as_float_array(value, name) -> np.ndarray:
    """``value`` (float, sequence, NumPy array or DM) as a float array, or a
    ``ValueError`` naming the argument."""
    if value is None or isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got "
                         f"{value!r}") from None
    if array.dtype == object:
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
    return array


def elementwise_derivative(expr: ca.SX | ca.MX, wrt: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """d expr / d wrt for an elementwise law (the diagonal of the Jacobian)."""
    return ca.jtimes(expr, wrt, ca.DM.ones(wrt.shape))


def _symbolic_shape(args):
    shapes = {a.shape for a in args if is_symbolic(a) or isinstance(a, ca.DM)}
    shapes.discard((1, 1))
    for a in args:
        if isinstance(a, np.ndarray) and a.size != 1:
            shapes.add((a.size, 1) if a.ndim == 1 else a.shape)
    if len(shapes) > 1:
        raise ValueError(f"arguments have incompatible shapes {sorted(shapes)}; "
                         "use scalars or expressions of one common shape")
    return shapes.pop() if shapes else (1, 1)


def evaluate_symbolic(build: Callable, args: Sequence[Value], names: Sequence[str],
                      parameters: Sequence[Any] = (), per_output_guard: bool = False) -> list:
    """Evaluate ``build`` on symbolic arguments.

    ``build(*symbols)`` returns a list of expressions; the arguments are
    substituted into them.  Arguments of mixed kinds (floats with SX, say) are
    promoted to the symbolic type, which is MX if any argument or any of the
    ``parameters`` (symbolic properties used inside ``build``) is MX, else SX.
    Every output is NaN where any argument is NaN; with ``per_output_guard``
    each output is guarded only by the arguments it depends on (for laws that
    return several quantities, e.g. a residual of a rate and a tension that
    must stay a function of the state alone).
    """
    check_bounded_arguments(args, names)
    kind = symbol_type(list(args) + list(parameters)) or ca.SX
    shape = _symbolic_shape(args)
    symbols = [kind.sym(name, *shape) for name in names]
    outputs = build(*symbols)
    values = []
    for a, name in zip(args, names):
        if not (isinstance(a, (SYMBOLIC_TYPES, ca.DM, np.ndarray))):
            a = _as_float_array(a, name)
        v = a if isinstance(a, kind) else kind(np.asarray(a, dtype=float).reshape(-1, 1)
                                                if isinstance(a, np.ndarray) else a)
        if v.shape != shape:
            v = ca.repmat(v, shape[0] // v.shape[0], shape[1] // v.shape[1])
        values.append(v)
    # NaN guards on the symbolic arguments (and on numbers that are NaN)
    guarded = [i for i, a in enumerate(args)
               if is_symbolic(a) or np.isnan(np.asarray(a, dtype=float)).any()]
    uses = [[i for i in guarded if not per_output_guard or ca.depends_on(out, symbols[i])]
            for out in outputs]
    outputs = ca.substitute(outputs, symbols, values)
    return [propagate_nan([out], [values[i] for i in used])[0] if used else out
            for out, used in zip(outputs, uses)]


def evaluate_numeric(function: ca.Function, args: Sequence[Value],
                     names: Sequence[str] | None = None) -> list:
    """Evaluate a scalar-input ``casadi.Function`` elementwise on numbers.

    Returns a list with one result per output: floats for scalar inputs,
    NumPy arrays of the broadcast shape for array inputs, ``DM`` for ``DM``.
    Every output is NaN where an input is NaN; arguments named in
    :data:`BOUNDED_ARGUMENTS` are checked; arrays with the same number of
    elements must have the same shape (a column (n, 1) and a vector (n,)
    would broadcast to an n x n grid).  ``names`` are the argument names
    (default: the function's input names).
    """
    names = function.name_in() if names is None else names
    if all(type(a) is float or type(a) is int for a in args):
        return _evaluate_floats(function, args, names)
    if any(isinstance(a, ca.DM) for a in args):
        plain = [np.asarray(a) if isinstance(a, ca.DM) else a for a in args]
        return [ca.DM(r) for r in evaluate_numeric(function, plain, names)]
    values = [_as_float_array(a, name) for a, name in zip(args, names)]
    check_bounded_arguments(values, names)
    _check_broadcast(values, names)
    arrays = np.broadcast_arrays(*values)
    shape = arrays[0].shape
    results = function(*[a.reshape(1, -1) for a in arrays])
    results = results if isinstance(results, tuple) else (results,)
    undefined = np.zeros(shape, dtype=bool)
    for a in arrays:
        undefined |= np.isnan(a)
    if shape == () and not any(isinstance(a, np.ndarray) for a in args):
        return [math.nan if undefined else float(r) for r in results]
    outputs = [np.asarray(r).reshape(shape) for r in results]
    if undefined.any():
        for out in outputs:
            out[undefined] = math.nan
    return outputs


def _evaluate_floats(function, args, names):
    """The common case of :func:`evaluate_numeric`: Python numbers only."""
    for arg, name in zip(args, names):
        bounds = BOUNDED_ARGUMENTS.get(name)
        if bounds is not None and not bounds[0] <= arg <= bounds[1] and arg == arg:
            raise ValueError(f"{name} must be in [{bounds[0]:g}, {bounds[1]:g}] (NaN "
                             f"propagates), got {float(arg)!r}")
    results = function(*args)
    results = results if isinstance(results, tuple) else (results,)
    if any(arg != arg for arg in args):
        return [math.nan] * len(results)
    return [float(r) for r in results]


def _check_broadcast(arrays, names):
    """``ValueError`` for arrays of equal size and different shapes (or shapes
    NumPy cannot broadcast), naming the arguments."""
    sized = [(a.shape, n) for a, n in zip(arrays, names) if a.size != 1]
    for i, (shape, name) in enumerate(sized):
        for other_shape, other in sized[i + 1:]:
            if shape != other_shape and math.prod(shape) == math.prod(other_shape):
                raise ValueError(
                    f"{name} has shape {shape} and {other} shape {other_shape}: they would "
                    "broadcast to a grid; give both the same shape")
    try:
        np.broadcast_shapes(*[a.shape for a in arrays])
    except ValueError:
        raise ValueError("arguments " + ", ".join(f"{n} {s}" for s, n in sized)
                         + " cannot be broadcast together") from None


def _is_scalar(value: Any) -> bool:
    """A 1x1 CasADi matrix or a Python / NumPy number."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        return value.shape == (1, 1)
    return np.ndim(value) == 0


class Law:
    """A law written once with CasADi operations, callable on numbers or symbols.

    ``build`` takes scalar arguments and returns one expression or a tuple of
    them.  Called with SX scalars (and numbers), the cached
    ``casadi.Function`` of the law's expression is copied onto them (the
    same expression, without Python's cost per operation); with SX vectors
    or any MX argument, the law is built directly on the arguments; called
    with numbers (floats, NumPy arrays, DM), it runs the cached function
    elementwise.
    """

    def __init__(self, build: Callable, names: Sequence[str], defaults=(),
                 name: str | None = None):
        self.build = build
        self.names = list(names)
        self.defaults = dict(defaults)
        self.name = name or build.__name__
        self._function = None
        self.__doc__ = build.__doc__
        self.__name__ = self.name

    def _bind(self, args, kwargs):
        if len(args) > len(self.names):
            raise TypeError(f"{self.name}() takes {len(self.names)} arguments")
        values = dict(zip(self.names, args))
        for key, value in kwargs.items():
            if key not in self.names or key in values:
                raise TypeError(f"{self.name}() got an unexpected argument {key!r}")
            values[key] = value
        for key in self.names:
            if key not in values:
                if key not in self.defaults:
                    raise TypeError(f"{self.name}() missing argument {key!r}")
                values[key] = self.defaults[key]
        return [values[key] for key in self.names]

    def function(self) -> ca.Function:
        """The law as a ``casadi.Function`` of scalar arguments (cached)."""
        if self._function is None:
            symbols = [ca.SX.sym(n) for n in self.names]
            out = self.build(*symbols)
            outs = list(out) if isinstance(out, tuple) else [out]
            self._function = ca.Function(self.name, symbols, outs, self.names,
                                         [f"out{i}" for i in range(len(outs))])
        return self._function

    def __call__(self, *args, **kwargs):
        values = self._bind(args, kwargs)
        kind = symbol_type(values)
        if kind is ca.SX and all(_is_scalar(v) for v in values):
            # a large model calls each law many times (class docstring)
            results = self.function().call([ca.SX(v) for v in values])
            return results[0] if len(results) == 1 else tuple(results)
        if kind is not None:
            return self.build(*values)
        results = evaluate_numeric(self.function(), values, self.names)
        return results[0] if len(results) == 1 else tuple(results)

    def __repr__(self):
        return f"<law {self.name}({', '.join(self.names)})>"


def law(build: Callable) -> Law:
    """Decorator: turn a function written with CasADi operations into a :class:`Law`."""
    import inspect

    params = inspect.signature(build).parameters
    defaults = {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty}
    return Law(build, list(params), defaults)
