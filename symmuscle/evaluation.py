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
"""

from __future__ import annotations

from typing import Any, Callable, Iterable, Sequence, Union

import casadi as ca
import numpy as np

SYMBOLIC_TYPES = (ca.SX, ca.MX)

#: What a law accepts and returns: a float, a NumPy array, or a CasADi DM, SX or MX.
Value = Union[float, np.ndarray, ca.DM, ca.SX, ca.MX]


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
                      parameters: Sequence[Any] = ()) -> list:
    """Evaluate ``build`` on symbolic arguments.

    ``build(*symbols)`` returns a list of expressions; the arguments are
    substituted into them.  Arguments of mixed kinds (floats with SX, say) are
    promoted to the symbolic type, which is MX if any argument or any of the
    ``parameters`` (symbolic properties used inside ``build``) is MX, else SX.
    """
    kind = symbol_type(list(args) + list(parameters)) or ca.SX
    shape = _symbolic_shape(args)
    symbols = [kind.sym(name, *shape) for name in names]
    outputs = build(*symbols)
    values = []
    for a in args:
        v = a if isinstance(a, kind) else kind(np.asarray(a, dtype=float).reshape(-1, 1)
                                                if isinstance(a, np.ndarray) else a)
        if v.shape != shape:
            v = ca.repmat(v, shape[0] // v.shape[0], shape[1] // v.shape[1])
        values.append(v)
    return ca.substitute(outputs, symbols, values)


def evaluate_numeric(function: ca.Function, args: Sequence[Value]) -> list:
    """Evaluate a scalar-input ``casadi.Function`` elementwise on numbers.

    Returns a list with one result per output: floats for scalar inputs,
    NumPy arrays of the broadcast shape for array inputs, ``DM`` for ``DM``.
    """
    if any(isinstance(a, ca.DM) for a in args):
        plain = [np.asarray(a) if isinstance(a, ca.DM) else a for a in args]
        return [ca.DM(r) for r in evaluate_numeric(function, plain)]
    arrays = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in args])
    shape = arrays[0].shape
    results = function(*[a.reshape(1, -1) for a in arrays])
    results = results if isinstance(results, tuple) else (results,)
    if shape == () and not any(isinstance(a, np.ndarray) for a in args):
        return [float(r) for r in results]
    return [np.asarray(r).reshape(shape) for r in results]


class Law:
    """A law written once with CasADi operations, callable on numbers or symbols.

    ``build`` takes scalar arguments and returns one expression or a tuple of
    them.  Called with any CasADi SX/MX argument, the law is built directly on
    the arguments; called with numbers (floats, NumPy arrays, DM), it runs a
    cached ``casadi.Function`` of the same expression elementwise.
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
        if symbol_type(values) is not None:
            return self.build(*values)
        results = evaluate_numeric(self.function(), values)
        return results[0] if len(results) == 1 else tuple(results)

    def __repr__(self):
        return f"<law {self.name}({', '.join(self.names)})>"


def law(build: Callable) -> Law:
    """Decorator: turn a function written with CasADi operations into a :class:`Law`."""
    import inspect

    params = inspect.signature(build).parameters
    defaults = {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty}
    return Law(build, list(params), defaults)
