"""The implicit DAE a model turns into: ``F(xdot, x, z, u, p, t) = 0``.

This is the one place where a model's physics lives.  The simulator, the
optimal-control transcriptions and the code generator all discretize the same
residual.

* ``x``   differential states (positions, velocities, muscle lengths, ...)
* ``xdot`` their time derivatives (free symbols: the residual is implicit)
* ``z``   algebraic variables
* ``u``   inputs (excitations, ...)
* ``p``   parameters
* ``t``   time

The residual has ``len(x) + len(z)`` rows.  Named outputs (muscle forces,
lengths, ...) are expressions in the same symbols.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np


def _names(prefix, n):
    return [f"{prefix}{i}" for i in range(n)]


@dataclass
class ImplicitDAE:
    """A fully implicit DAE with named variables and outputs.

    All symbols are ``casadi.SX`` column vectors.  ``initial_state`` and
    ``initial_algebraic`` are numeric guesses (or consistent values) for
    ``x`` and ``z``; ``parameter_values`` the numeric value of ``p``.
    """

    x: ca.SX
    xdot: ca.SX
    residual: ca.SX
    z: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    u: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    p: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    t: ca.SX = field(default_factory=lambda: ca.SX.sym("t"))
    state_names: list = None
    algebraic_names: list = None
    control_names: list = None
    parameter_names: list = None
    outputs: dict = field(default_factory=dict)
    initial_state: np.ndarray = None
    initial_algebraic: np.ndarray = None
    parameter_values: np.ndarray = None
    control_bounds: dict = field(default_factory=dict)
    #: name -> (lower, upper) of states (e.g. joint coordinate ranges)
    state_bounds: dict = field(default_factory=dict)

    def __post_init__(self):
        self.state_names = list(self.state_names or _names("x", self.nx))
        self.algebraic_names = list(self.algebraic_names or _names("z", self.nz))
        self.control_names = list(self.control_names or _names("u", self.nu))
        self.parameter_names = list(self.parameter_names or _names("p", self.np))
        for names, n, what in ((self.state_names, self.nx, "state_names"),
                               (self.algebraic_names, self.nz, "algebraic_names"),
                               (self.control_names, self.nu, "control_names"),
                               (self.parameter_names, self.np, "parameter_names")):
            if len(names) != n:
                raise ValueError(f"{what} has {len(names)} entries for {n} variables")
        if self.xdot.numel() != self.nx:
            raise ValueError(f"xdot has {self.xdot.numel()} entries for {self.nx} states")
        if self.residual.numel() != self.nx + self.nz:
            raise ValueError(f"the residual has {self.residual.numel()} rows; "
                             f"states + algebraics = {self.nx + self.nz}")
        all_names = self.state_names + self.algebraic_names + self.control_names
        if len(set(all_names)) != len(all_names):
            raise ValueError("state, algebraic and control names must be unique")
        self.outputs = self._scalar_outputs(self.outputs)
        self.initial_state = self._vector(self.initial_state, self.nx, "initial_state")
        self.initial_algebraic = self._vector(self.initial_algebraic, self.nz, "initial_algebraic")
        self.parameter_values = self._vector(self.parameter_values, self.np, "parameter_values")

    @staticmethod
    def _scalar_outputs(outputs):
        """Vector outputs split into scalar entries: ``NAME.x``, ``NAME.y``,
        ``NAME.z`` for 3-vectors, ``NAME.w`` ... for quaternions, else ``NAME[i]``."""
        labels = {3: ("x", "y", "z"), 4: ("w", "x", "y", "z")}
        scalar = {}
        for name, expr in outputs.items():
            expr = ca.SX(expr)
            n = expr.numel()
            if n == 1:
                scalar[name] = expr
                continue
            flat = ca.reshape(expr, n, 1)
            for i in range(n):
                suffix = f".{labels[n][i]}" if n in labels else f"[{i}]"
                scalar[name + suffix] = flat[i]
        return scalar

    @staticmethod
    def _vector(value, n, what):
        if value is None:
            return np.zeros(n)
        value = np.asarray(value, dtype=float).reshape(-1)
        if value.size != n:
            raise ValueError(f"{what} must have {n} entries, got {value.size}")
        return value

    # -- sizes ------------------------------------------------------------------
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
        """Number of controls."""
        return self.u.numel()

    @property
    def np(self) -> int:
        """Number of parameters."""
        return self.p.numel()

    # -- functions ----------------------------------------------------------------
    @property
    def arguments(self) -> list:
        """The symbols ``[xdot, x, z, u, p, t]`` of the residual's arguments."""
        return [self.xdot, self.x, self.z, self.u, self.p, self.t]

    ARGUMENT_NAMES = ["xdot", "x", "z", "u", "p", "t"]

    def residual_function(self) -> ca.Function:
        """``F(xdot, x, z, u, p, t)`` (cached)."""
        if getattr(self, "_residual_function", None) is None:
            self._residual_function = ca.Function(
                "residual", self.arguments, [self.residual], self.ARGUMENT_NAMES, ["F"])
        return self._residual_function

    def output_function(self, names: Sequence[str] | None = None) -> ca.Function:
        """Named outputs as one function of ``(xdot, x, z, u, p, t)``, one output
        each (cached per list of names)."""
        names = tuple(self.outputs) if names is None else tuple(names)
        for name in names:
            if name not in self.outputs:
                raise ValueError(f"unknown output {name!r}; outputs are {sorted(self.outputs)}")
        cache = self.__dict__.setdefault("_output_functions", {})
        if names not in cache:
            cache[names] = ca.Function("outputs", self.arguments,
                                       [self.outputs[n] for n in names],
                                       self.ARGUMENT_NAMES, list(names))
        return cache[names]

    def index(self, name: str) -> tuple:
        """``(kind, i)`` of a named variable, kind in 'x', 'z', 'u', 'output'."""
        return variable_index(self, name)


def variable_index(variables: object, name: str) -> tuple:
    """``(kind, i)`` of the variable ``name`` of anything with ``state_names``,
    ``algebraic_names``, ``control_names`` and ``outputs`` (a DAE, or the names
    a solution keeps): kind in 'x', 'z', 'u' (i its index) or 'output' (i the
    name); ``ValueError`` listing the known names otherwise."""
    for kind, names in (("x", variables.state_names), ("z", variables.algebraic_names),
                        ("u", variables.control_names)):
        if name in names:
            return kind, names.index(name)
    if name in variables.outputs:
        return "output", name
    raise ValueError(f"unknown variable {name!r}; states {variables.state_names}, algebraics "
                     f"{variables.algebraic_names}, controls {variables.control_names}, "
                     f"outputs {sorted(variables.outputs)}")
