"""The implicit DAE a model turns into: ``F(xdot, x, z, u, p, t) = 0``.

This is the one place where a model's physics lives, and :class:`ImplicitDAE`
is its one container: ``MechModel.dae()`` returns one, a hand-written DAE is
one, and the simulator, the optimal-control transcriptions, the controllers
and the code generator all take it.

* ``x``    differential states (positions, velocities, muscle lengths, ...)
* ``xdot`` their time derivatives (free symbols: the residual is implicit)
* ``z``    algebraic variables
* ``u``    inputs (excitations, actuator controls, ...)
* ``p``    parameters
* ``t``    time

The residual has ``len(x) + len(z)`` rows.  Named outputs (muscle forces,
lengths, ...) are expressions in the same symbols; an output of several
entries (a position) is also read entry by entry (``mass.position.x``).

One set of names, for every DAE:

======================  =====================================================
symbols                 ``x``, ``xdot``, ``z``, ``u``, ``p``, ``t``
expressions             ``residual``; ``outputs`` (name -> expression);
                        ``constraint_forces``, ``joint_reactions`` (models)
names (scalar entries)  ``state_names``, ``algebraic_names``, ``input_names``,
                        ``parameter_names``, ``output_names``
layouts (named blocks)  ``states``, ``algebraics``, ``inputs``, ``parameters``
values                  ``x0``, ``z0``, ``u0``, ``p0``
bounds                  ``state_bounds``, ``input_bounds`` (name -> (lo, hi))
functions (cached)      ``residual_function()``, ``output_function(names)``,
                        ``projection_function()``,
                        ``constraint_force_function()``,
                        ``joint_reaction_function()``
======================  =====================================================

A DAE built from a model also reads and writes the model's components
(:meth:`ImplicitDAE.read_inputs`, :meth:`~ImplicitDAE.read_parameters`,
:meth:`~ImplicitDAE.read_state`, :meth:`~ImplicitDAE.write_state`); a
hand-written one reads its own ``u0``, ``p0`` and ``x0``.
"""

from __future__ import annotations

from typing import Callable, Iterable, Mapping, Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

#: Entry labels of 3-vectors and quaternions (``NAME.x``, ``NAME.w``); other
#: vectors get ``NAME[i]``.
VECTOR_LABELS = {3: ("x", "y", "z"), 4: ("w", "x", "y", "z")}

ARGUMENT_NAMES = ["xdot", "x", "z", "u", "p", "t"]


def entry_names(name: str, size: int) -> list[str]:
    """The names of the scalar entries of a named block of ``size`` entries."""
    if size == 1:
        return [name]
    labels = VECTOR_LABELS.get(size)
    return [f"{name}.{labels[i]}" if labels else f"{name}[{i}]" for i in range(size)]


def _joined(owner: str, field: str | None) -> str:
    return owner if field is None else f"{owner}.{field}"


class Layout:
    """Named blocks ``(owner, field)`` of a flat vector (a model's states: the
    block ``("mass", "position")`` is ``mass.position.x``, ``.y``, ``.z``)."""

    def __init__(self):
        self._blocks = {}
        self.names = []

    @classmethod
    def of_names(cls, names: Iterable[str]) -> Layout:
        """One scalar block per name (the layout of a hand-written DAE)."""
        layout = cls()
        for name in names:
            layout.add(name, None, 1)
        return layout

    def add(self, owner: str, field: str | None, size: int) -> slice:
        """A block named ``owner.field`` (just ``owner`` when ``field`` is None);
        two blocks with one name are refused (two components whose variables
        would be confused)."""
        if (owner, field) in self._blocks:
            raise ValueError(f"two model variables are named {_joined(owner, field)!r}; "
                             "rename one of the components")
        start = len(self.names)
        self.names += entry_names(_joined(owner, field), size)
        block = slice(start, start + size)
        self._blocks[(owner, field)] = block
        return block

    def slice(self, owner: str, field: str | None) -> slice:
        """The slice of the block ``owner.field``."""
        return self._blocks[(owner, field)]

    def blocks(self) -> list:
        """``((owner, field), slice)`` pairs in vector order."""
        return list(self._blocks.items())

    @property
    def size(self) -> int:
        """Length of the vector."""
        return len(self.names)

    def __contains__(self, key):
        return key in self._blocks


def _layout(names: Sequence[str] | Layout | None, size: int, prefix: str, what: str) -> Layout:
    if isinstance(names, Layout):
        layout = names
    else:
        layout = Layout.of_names(names if names is not None
                                 else [f"{prefix}{i}" for i in range(size)])
    if layout.size != size:
        raise ValueError(f"{what} has {layout.size} entries for {size} variables")
    return layout


def _vector(value, n, what):
    if value is None:
        return np.zeros(n)
    value = np.asarray(value, dtype=float).reshape(-1)
    if value.size != n:
        raise ValueError(f"{what} must have {n} entries, got {value.size}")
    return value


def _column(expression) -> ca.SX:
    if not isinstance(expression, ca.SX):
        expression = ca.SX(expression)
    return expression if expression.size2() == 1 else \
        ca.reshape(expression, expression.numel(), 1)


class ImplicitDAE:
    """A fully implicit DAE ``F(xdot, x, z, u, p, t) = 0`` with named
    variables and outputs (see the module docstring for the names).

    The symbols are ``casadi.SX`` columns; ``residual`` an SX expression in
    them.  ``state_names`` ... ``parameter_names`` name the scalar entries
    (or are :class:`Layout` objects of named blocks; default ``x0``, ``x1``,
    ...).  ``outputs`` maps names to expressions (scalars or vectors).
    ``x0`` / ``z0`` are initial (or guessed) values, ``u0`` / ``p0`` the
    values of the inputs and parameters.  ``input_bounds`` and
    ``state_bounds`` map names to ``(lower, upper)`` (defaults for optimal
    control).  ``projection`` is ``x`` with each quaternion normalized (the
    simulator applies it after each step; default ``x``).
    ``constraint_forces`` and ``joint_reactions`` are named expressions that
    depend on the rates (a model's locked-coordinate forces and joint
    wrenches).  ``readers`` / ``writers`` bind the DAE to a model's
    components (set by ``MechModel.dae()``).
    """

    def __init__(self, x: ca.SX, xdot: ca.SX, residual: ca.SX, z: ca.SX | None = None,
                 u: ca.SX | None = None, p: ca.SX | None = None, t: ca.SX | None = None, *,
                 name: str = "dae",
                 state_names: Sequence[str] | Layout | None = None,
                 algebraic_names: Sequence[str] | Layout | None = None,
                 input_names: Sequence[str] | Layout | None = None,
                 parameter_names: Sequence[str] | Layout | None = None,
                 outputs: Mapping[str, object] | None = None,
                 x0: ArrayLike | None = None, z0: ArrayLike | None = None,
                 u0: ArrayLike | None = None, p0: ArrayLike | None = None,
                 input_bounds: Mapping[str, tuple] | None = None,
                 state_bounds: Mapping[str, tuple] | None = None,
                 projection: ca.SX | None = None,
                 constraint_forces: Mapping[str, object] | None = None,
                 joint_reactions: Mapping[str, object] | None = None,
                 readers: Sequence[tuple] = (), writers: Sequence[tuple] = ()):
        self.name = name
        self.x, self.xdot, self.residual = x, xdot, ca.SX(residual)
        self.z = ca.SX(0, 1) if z is None else z
        self.u = ca.SX(0, 1) if u is None else u
        self.p = ca.SX(0, 1) if p is None else p
        self.t = ca.SX.sym("t") if t is None else t
        self.states = _layout(state_names, self.nx, "x", "state_names")
        self.algebraics = _layout(algebraic_names, self.nz, "z", "algebraic_names")
        self.inputs = _layout(input_names, self.nu, "u", "input_names")
        self.parameters = _layout(parameter_names, self.np, "p", "parameter_names")
        if self.xdot.numel() != self.nx:
            raise ValueError(f"xdot has {self.xdot.numel()} entries for {self.nx} states")
        if self.residual.numel() != self.nx + self.nz:
            raise ValueError(f"the residual has {self.residual.numel()} rows; "
                             f"states + algebraics = {self.nx + self.nz}")
        variables = self.state_names + self.algebraic_names + self.input_names
        if len(set(variables)) != len(variables):
            raise ValueError("state, algebraic and input names must be unique")
        self.outputs = {key: _column(value) for key, value in (outputs or {}).items()}
        #: scalar entry name -> (output name, index)
        self._output_entries = {entry: (key, i) for key, value in self.outputs.items()
                                for i, entry in enumerate(entry_names(key, value.numel()))}
        self._complete_x0 = None
        self.x0 = _vector(x0, self.nx, "x0")
        self.z0 = _vector(z0, self.nz, "z0")
        self._u0 = _vector(u0, self.nu, "u0")
        self._p0 = _vector(p0, self.np, "p0")
        self.input_bounds = dict(input_bounds or {})
        self.state_bounds = dict(state_bounds or {})
        self.projection = self.x if projection is None else projection
        self.constraint_forces = {k: _column(v) for k, v in (constraint_forces or {}).items()}
        self.joint_reactions = {k: _column(v) for k, v in (joint_reactions or {}).items()}
        self._readers, self._writers = list(readers), list(writers)
        self._functions = {}

    @property
    def x0(self) -> np.ndarray:
        """The initial (or guessed) state; a model's DAE computes the internal
        states its components do not store (muscle lengths in equilibrium,
        ...) when it is first read (:meth:`complete_x0_on_first_read`)."""
        if self._complete_x0 is not None:
            complete, self._complete_x0 = self._complete_x0, None
            complete(self._x0)
        return self._x0

    @x0.setter
    def x0(self, value: ArrayLike) -> None:
        self._complete_x0 = None
        self._x0 = _vector(value, self.nx, "x0")

    def complete_x0_on_first_read(self, complete: Callable[[np.ndarray], None]) -> None:
        """Defer ``complete(x0)`` (it fills entries of ``x0`` in place) until
        ``x0`` is first read: a DAE used without its initial state (e.g.
        evaluated along a prescribed motion) does not pay for it."""
        self._complete_x0 = complete

    def __repr__(self):
        return (f"ImplicitDAE({self.name!r}, {self.nx} states, {self.nz} algebraics, "
                f"{self.nu} inputs, {self.np} parameters, {len(self.outputs)} outputs)")

    # -- sizes and names -----------------------------------------------------------
    @property
    def nx(self) -> int:
        """Number of differential states."""
        return self.x.numel()

    @property
    def nz(self) -> int:
        """Number of algebraic variables."""
        return self.z.numel()

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return self.u.numel()

    @property
    def np(self) -> int:
        """Number of parameters."""
        return self.p.numel()

    @property
    def state_names(self) -> list[str]:
        """Names of the states, in vector order."""
        return list(self.states.names)

    @property
    def algebraic_names(self) -> list[str]:
        """Names of the algebraic variables, in vector order."""
        return list(self.algebraics.names)

    @property
    def input_names(self) -> list[str]:
        """Names of the inputs (excitations, controls), in vector order."""
        return list(self.inputs.names)

    @property
    def parameter_names(self) -> list[str]:
        """Names of the parameters, in vector order."""
        return list(self.parameters.names)

    @property
    def output_names(self) -> list[str]:
        """Names of the scalar output entries (``mass.position.x``, ...)."""
        return list(self._output_entries)

    def index(self, name: str) -> tuple:
        """``(kind, i)`` of a named variable, kind in 'x', 'z', 'u', 'output'."""
        return variable_index(self, name)

    # -- values (read from the model's components when bound to one) --------------
    @property
    def u0(self) -> np.ndarray:
        """The current inputs (:meth:`read_inputs`)."""
        return self.read_inputs()

    @property
    def p0(self) -> np.ndarray:
        """The current parameters (:meth:`read_parameters`)."""
        return self.read_parameters()

    def _read(self, target, values):
        values = values.copy()
        for kind, block, read in self._readers:
            value = read() if kind == target else None
            if value is not None:
                values[block] = value
        return values

    def read_inputs(self) -> np.ndarray:
        """The inputs as the model's components hold them now (after
        controllers ran); ``u0`` of a hand-written DAE."""
        return self._read("u", self._u0)

    def read_parameters(self) -> np.ndarray:
        """The parameters as the model's components hold them now."""
        return self._read("p", self._p0)

    def read_state(self) -> np.ndarray:
        """The current state, read from the components (as written by
        :meth:`write_state`, e.g. by the simulator before each step); internal
        states that no component stores keep their initial value."""
        return self._read("x", self.x0)

    def write_state(self, x: ArrayLike) -> None:
        """Store state ``x`` into the model's components (positions,
        velocities, muscle lengths)."""
        if not self._writers:
            raise ValueError(f"DAE {self.name!r} is not built from a model: it has no "
                             "components to write its state into")
        x = np.asarray(x, dtype=float).reshape(-1)
        for block, write in self._writers:
            write(x[block])

    def state(self, x: ArrayLike, owner: str, field: str | None = None) -> np.ndarray:
        """The block ``owner.field`` of a state vector (or of rows of states)."""
        return np.asarray(x)[..., self.states.slice(owner, field)]

    def evaluate_outputs(self, x: ArrayLike, u: ArrayLike | None = None,
                         p: ArrayLike | None = None, t: float = 0.0) -> dict:
        """All named outputs at one point, as floats or NumPy vectors (the
        rates and algebraics taken as zero: a model's outputs do not read
        them)."""
        u = self.read_inputs() if u is None else u
        p = self.read_parameters() if p is None else p
        values = self.output_function(list(self.outputs))(
            np.zeros(self.nx), x, self.z0, u, p, t)
        values = values if isinstance(values, (list, tuple)) else [values]
        result = {}
        for name, value in zip(self.outputs, values):
            value = np.asarray(value, dtype=float).reshape(-1)
            result[name] = float(value[0]) if self.outputs[name].numel() == 1 else value
        return result

    # -- functions (cached) ----------------------------------------------------------
    def _function(self, key, label, expressions, names, arguments=None):
        if key not in self._functions:
            symbols = self.arguments if arguments is None else arguments
            self._functions[key] = ca.Function(
                f"{self.name}_{label}", symbols, list(expressions),
                ARGUMENT_NAMES if arguments is None else ["x"], list(names))
        return self._functions[key]

    @property
    def arguments(self) -> list:
        """The symbols ``[xdot, x, z, u, p, t]`` of the residual's arguments."""
        return [self.xdot, self.x, self.z, self.u, self.p, self.t]

    def residual_function(self) -> ca.Function:
        """``F(xdot, x, z, u, p, t)``."""
        return self._function("residual", "residual", [self.residual], ["F"])

    def output_function(self, names: Sequence[str] | None = None) -> ca.Function:
        """Named outputs as one function of ``(xdot, x, z, u, p, t)``, one
        output each; ``names`` are outputs (``mass.position``) or their
        scalar entries (``mass.position.x``), default all scalar entries."""
        names = tuple(self._output_entries) if names is None else tuple(names)
        expressions = []
        for name in names:
            if name in self.outputs:
                expressions.append(self.outputs[name])
            elif name in self._output_entries:
                key, i = self._output_entries[name]
                expressions.append(self.outputs[key][i])
            else:
                raise ValueError(f"unknown output {name!r}; outputs are {sorted(self.outputs)}")
        return self._function(("outputs", names), "outputs", expressions, names)

    def projection_function(self) -> ca.Function:
        """``x -> x`` with each quaternion normalized."""
        return self._function("projection", "project", [self.projection], ["x_projected"],
                              arguments=[self.x])

    def constraint_force_function(self) -> ca.Function:
        """``constraint_forces`` stacked, a function of ``(xdot, x, z, u, p, t)``."""
        return self._stacked("constraint_forces", self.constraint_forces)

    def joint_reaction_function(self) -> ca.Function:
        """``joint_reactions`` stacked, a function of ``(xdot, x, z, u, p, t)``."""
        return self._stacked("joint_reactions", self.joint_reactions)

    def _stacked(self, label, table):
        return self._function(label, label, [ca.vertcat(ca.SX(0, 1), *table.values())],
                              [label])


def variable_index(variables: object, name: str) -> tuple:
    """``(kind, i)`` of the variable ``name`` of anything with ``state_names``,
    ``algebraic_names``, ``input_names`` and ``output_names`` (a DAE, or the
    names a solution keeps): kind in 'x', 'z', 'u' (i its index) or 'output'
    (i the name); ``ValueError`` listing the known names otherwise."""
    for kind, names in (("x", variables.state_names), ("z", variables.algebraic_names),
                        ("u", variables.input_names)):
        if name in names:
            return kind, names.index(name)
    if name in variables.output_names:
        return "output", name
    raise ValueError(f"unknown variable {name!r}; states {variables.state_names}, algebraics "
                     f"{variables.algebraic_names}, inputs {variables.input_names}, "
                     f"outputs {variables.output_names}")
