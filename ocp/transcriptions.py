"""Direct transcriptions of an implicit DAE ``F(xdot, x, z, u, p, t) = 0``.

Each transcription turns the continuous problem on a mesh of N equal intervals
into decision variables, equality constraints and a list of
:class:`Point`s: the times at which the trajectory is represented, each with
expressions for ``x``, ``xdot``, ``z``, ``u`` and a quadrature weight, so
that goals can integrate any expression the same way the dynamics are
integrated.

* :class:`Trapezoidal`: variables at the mesh nodes, trapezoidal defects.
* :class:`HermiteSimpson`: nodes and interval midpoints (separated form, as
  Moco), Simpson defects and Hermite interpolation of the midpoint state;
  midpoint controls are the mean of their neighbours unless
  ``interpolate_control_midpoints=False``.
* :class:`Radau`: Radau IIA collocation of a given degree (3 by default).
* :class:`MultipleShooting`: the simulator's implicit step (backward Euler or
  Radau IIA, solved by Newton inside the NLP) from node to node, with controls
  held constant over each interval.

The residual ``F = 0`` holds at every point that has ``xdot``, as one
mapped call of the DAE's residual function.  The NLP is built from
``casadi.SX`` symbols (the call inlines the residual: one flat graph, fast to
evaluate, slow to build when large) or ``casadi.MX`` ones (one node calls
the residual function for all points: cheap to build whatever the mesh).
``Transcription.symbol_type`` chooses: ``symbols='auto'`` (default) takes SX
while points x residual instructions stay below :data:`SX_LIMIT`, measured
on the hanging muscle (138 instructions) and the Millard antagonists (679);
multiple shooting, whose step is a rootfinder, always uses MX.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from symmuscle.evaluation import Symbolic, Value

if TYPE_CHECKING:
    from symmuscle.dae import ImplicitDAE


@dataclass
class Point:
    """One time point of a transcribed trajectory."""

    t: object                     # float, or an expression of a free final time
    x: object                     # casadi.SX or casadi.MX
    xdot: object | None
    z: object | None
    u: object | None
    weight: object                # quadrature weight of the point (0 if none)
    is_node: bool                 # a mesh node (as opposed to an interior point)
    tau: float                    # normalized time in [0, 1] over the horizon


def map_over_points(function: ca.Function, points: list[Point], p: Value
                    ) -> list[Symbolic]:
    """``function(xdot, x, z, u, p, t)`` at every point, as one mapped call;
    returns its outputs, one column per point (SX or MX, as ``p``)."""
    mapped = function.map(len(points), "serial")
    values = mapped(*point_inputs(points, p))
    return list(values) if isinstance(values, (list, tuple)) else [values]


def point_inputs(points: list[Point], p: Value) -> list[Symbolic]:
    """The inputs ``xdot, x, z, u, p, t`` at ``points``, one column per
    point (SX or MX, as ``p``)."""
    kind = type(p) if isinstance(p, (ca.SX, ca.MX)) else ca.MX
    stack = lambda parts: ca.horzcat(*[kind(part) for part in parts])  # noqa: E731
    return [stack(pt.xdot for pt in points), stack(pt.x for pt in points),
            stack(pt.z for pt in points), stack(pt.u for pt in points),
            ca.repmat(p, 1, len(points)), stack(pt.t for pt in points)]


@dataclass
class Discretization:
    """Decision variables (blocks with a kind for bounds and guesses),
    constraints and points."""

    variables: list = field(default_factory=list)   # [(kind, symbol, tau)]
    constraints: list = field(default_factory=list)  # [expression] equalities
    points: list = field(default_factory=list)
    residual_points: list = field(default_factory=list)  # points where F = 0 holds
    symbols: type = ca.SX                            # casadi.SX or casadi.MX
    #: the residual's constraint (one of ``constraints``), its values (one
    #: column per point), the function and parameters it was mapped with
    #: (:mod:`ocp.pointwise` differentiates it)
    residual: object = None
    residual_values: object = None
    residual_function: object = None
    residual_parameters: object = None

    def residual_rows(self) -> tuple[int, int] | None:
        """The first and one-past-last rows of the residual's constraint among
        the stacked ``constraints`` (points after points, each point's
        equations together); ``None`` without residual points."""
        if self.residual is None:
            return None
        index = next(i for i, c in enumerate(self.constraints) if c is self.residual)
        start = sum(c.numel() for c in self.constraints[:index])
        return start, start + self.residual.numel()

    def variable(self, kind: str, n: int, tau: float, name: str) -> Symbolic:
        """A new block of ``n`` decision variables of ``kind`` at normalized time ``tau``."""
        symbol = self.symbols.sym(name, n)
        self.variables.append((kind, symbol, tau))
        return symbol

    def equal(self, expr: Symbolic) -> None:
        """Require ``expr == 0``."""
        self.constraints.append(expr)

    def residual_constraints(self, dae: ImplicitDAE, p: Symbolic) -> None:
        """``F = 0`` at every residual point, as one mapped call of the DAE's
        residual function (one node in the NLP graph, whatever the mesh)."""
        points = self.residual_points
        if not points:
            return
        self.residual_function, self.residual_parameters = dae.residual_function(), p
        self.residual_values = map_over_points(self.residual_function, points, p)[0]
        self.residual = ca.vec(self.residual_values)
        self.equal(self.residual)


#: Largest (points x residual instructions) for which ``symbols='auto'`` builds in SX.
SX_LIMIT = 20000


class Transcription:
    """Base class: ``discretize(dae, intervals, t0, duration, p)`` builds the
    NLP from symbols of the type of ``p`` (:meth:`symbol_type`)."""

    name = "transcription"
    symbols = "auto"             # 'auto', 'SX' or 'MX'
    points_per_interval = 1

    def symbol_type(self, dae: ImplicitDAE, intervals: int) -> type:
        """``casadi.SX`` or ``casadi.MX`` for this DAE and mesh."""
        if self.symbols == "auto":
            size = (intervals * self.points_per_interval + 1) * \
                dae.residual_function().n_instructions()
            return ca.SX if size <= SX_LIMIT else ca.MX
        return {"SX": ca.SX, "MX": ca.MX}[self.symbols]

    def _set_symbols(self, symbols):
        if symbols not in ("auto", "SX", "MX"):
            raise ValueError(f"symbols must be 'auto', 'SX' or 'MX', got {symbols!r}")
        self.symbols = symbols

    def discretize(self, dae: ImplicitDAE, intervals: int, t0: float, duration: Value,
                   p: Symbolic) -> Discretization:
        """The decision variables, constraints and points of the transcribed problem."""
        raise NotImplementedError

    @staticmethod
    def _point_variables(disc, dae, tau, label):
        x = disc.variable("x", dae.nx, tau, f"x_{label}")
        xdot = disc.variable("xdot", dae.nx, tau, f"xdot_{label}")
        z = disc.variable("z", dae.nz, tau, f"z_{label}")
        u = disc.variable("u", dae.nu, tau, f"u_{label}")
        return x, xdot, z, u

    @staticmethod
    def _residual(disc, dae, point, p):
        """Require ``F = 0`` at ``point`` (stacked by :meth:`Discretization.residual_constraints`)."""
        disc.residual_points.append(point)

    def __repr__(self):
        return f"{type(self).__name__}()"


class Trapezoidal(Transcription):
    """Trapezoidal collocation: x_{k+1} = x_k + h/2 (xdot_k + xdot_{k+1})."""

    name = "trapezoidal"

    def __init__(self, symbols="auto"):
        self._set_symbols(symbols)

    def discretize(self, dae: ImplicitDAE, intervals: int, t0: float, duration: Value,
                   p: Symbolic) -> Discretization:
        """Trapezoidal defects between the mesh nodes."""
        disc = Discretization(symbols=type(p))
        h = duration / intervals
        for k in range(intervals + 1):
            tau = k / intervals
            x, xdot, z, u = self._point_variables(disc, dae, tau, str(k))
            weight = h / 2 if k in (0, intervals) else h
            point = Point(t0 + tau * duration, x, xdot, z, u, weight, True, tau)
            self._residual(disc, dae, point, p)
            if k > 0:
                prev = disc.points[-1]
                disc.equal(x - prev.x - h / 2 * (prev.xdot + xdot))
            disc.points.append(point)
        return disc


class HermiteSimpson(Transcription):
    """Hermite-Simpson collocation in separated form (midpoint states are
    variables): Simpson defects, Hermite midpoint interpolation, and the
    residual at nodes and midpoints."""

    name = "hermite_simpson"

    points_per_interval = 2

    def __init__(self, interpolate_control_midpoints=True, symbols="auto"):
        self.interpolate_control_midpoints = interpolate_control_midpoints
        self._set_symbols(symbols)

    def discretize(self, dae: ImplicitDAE, intervals: int, t0: float, duration: Value,
                   p: Symbolic) -> Discretization:
        """Simpson defects with Hermite midpoint states, node to node."""
        disc = Discretization(symbols=type(p))
        h = duration / intervals
        x, xdot, z, u = self._point_variables(disc, dae, 0.0, "0")
        node = Point(t0, x, xdot, z, u, h / 6, True, 0.0)
        self._residual(disc, dae, node, p)
        disc.points.append(node)
        for k in range(intervals):
            tau_m, tau_e = (k + 0.5) / intervals, (k + 1) / intervals
            mid = Point(t0 + tau_m * duration, *self._point_variables(disc, dae, tau_m, f"{k}m"),
                        4 * h / 6, False, tau_m)
            end_weight = h / 6 if k == intervals - 1 else 2 * h / 6
            end = Point(t0 + tau_e * duration, *self._point_variables(disc, dae, tau_e, str(k + 1)),
                        end_weight, True, tau_e)
            for point in (mid, end):
                self._residual(disc, dae, point, p)
            disc.equal(end.x - node.x - h / 6 * (node.xdot + 4 * mid.xdot + end.xdot))
            disc.equal(mid.x - (node.x + end.x) / 2 - h / 8 * (node.xdot - end.xdot))
            if self.interpolate_control_midpoints and dae.nu:
                disc.equal(mid.u - (node.u + end.u) / 2)
            disc.points += [mid, end]
            node = end
        return disc

    def __repr__(self):
        return (f"HermiteSimpson(interpolate_control_midpoints="
                f"{self.interpolate_control_midpoints}, symbols={self.symbols!r})")


class Radau(Transcription):
    """Radau IIA collocation of degree ``degree`` (order 2 degree - 1).

    Each interval has collocation points at the Radau roots tau_1 < ... <
    tau_d = 1; the state polynomial passes through the interval's start and
    the collocation states, and F = 0 holds at the collocation points.  The
    initial point carries a state and, for endpoint goals, the polynomial's
    slope there as its rate (no controls, no residual).
    """

    name = "radau"

    def __init__(self, degree=3, symbols="auto"):
        if int(degree) != degree or degree < 1:
            raise ValueError(f"Radau degree must be an integer >= 1, got {degree!r}")
        self.degree = int(degree)
        self.points_per_interval = self.degree
        self._set_symbols(symbols)
        self.tau = np.append(0.0, ca.collocation_points(self.degree, "radau"))
        self.derivative, self.weights = self._coefficients(self.tau)

    @staticmethod
    def _coefficients(tau):
        """D[i, j] = d l_i/d tau at tau_j (Lagrange basis l_i); quadrature weights."""
        n = len(tau)
        derivative = np.zeros((n, n))
        weights = np.zeros(n)
        for i in range(n):
            basis = np.poly1d([1.0])
            for j in range(n):
                if j != i:
                    basis *= np.poly1d([1.0, -tau[j]]) / (tau[i] - tau[j])
            slope = np.polyder(basis)
            derivative[i] = slope(tau)
            weights[i] = np.polyint(basis)(1.0)
        return derivative, weights

    def _slope(self, states, j):
        """d x / d tau of the interval's state polynomial at its j-th point."""
        return sum(self.derivative[i, j] * states[i] for i in range(self.degree + 1))

    def discretize(self, dae: ImplicitDAE, intervals: int, t0: float, duration: Value,
                   p: Symbolic) -> Discretization:
        """Radau IIA collocation on every interval."""
        disc = Discretization(symbols=type(p))
        h = duration / intervals
        x0 = disc.variable("x", dae.nx, 0.0, "x_0")
        start = Point(t0, x0, None, None, None, 0.0, True, 0.0)
        disc.points.append(start)
        for k in range(intervals):
            states = [start.x]
            points = []
            first_interval = k == 0
            for j in range(1, self.degree + 1):
                tau = (k + self.tau[j]) / intervals
                label = f"{k}_{j}"
                point = Point(t0 + tau * duration, *self._point_variables(disc, dae, tau, label),
                              h * self.weights[j], j == self.degree, tau)
                states.append(point.x)
                points.append(point)
            for j, point in enumerate(points, start=1):
                disc.equal(h * point.xdot - self._slope(states, j))
                self._residual(disc, dae, point, p)
            if first_interval:     # the initial rate: the state polynomial's slope at t0
                disc.points[0].xdot = self._slope(states, 0) / h
            disc.points += points
            start = points[-1]
        return disc

    def __repr__(self):
        return f"Radau(degree={self.degree}, symbols={self.symbols!r})"


class MultipleShooting(Transcription):
    """Multiple shooting with the simulator's implicit step
    (:func:`symmuscle.simulation.integrators.build_step_function`):
    ``steps_per_interval`` steps of ``integrator`` ('backward_euler' or
    'radau_iia') carry each node's state to the next, with that interval's
    controls held constant; continuity is the constraint.  Derivatives of the
    step come from the implicit function theorem.  The final node reuses the
    last interval's controls; node rates are secants of the node states;
    integrals use the rectangle rule on the nodes (exact for the held controls).
    """

    name = "multiple_shooting"
    symbols = "MX"

    def __init__(self, integrator="backward_euler", steps_per_interval=1, stages=None):
        from symmuscle.simulation.integrators import check_integrator

        self.integrator = integrator
        self.stages = check_integrator(integrator, stages)
        if int(steps_per_interval) != steps_per_interval or steps_per_interval < 1:
            raise ValueError(f"steps_per_interval must be an integer >= 1, "
                             f"got {steps_per_interval!r}")
        self.steps_per_interval = int(steps_per_interval)

    def discretize(self, dae: ImplicitDAE, intervals: int, t0: float, duration: Value,
                   p: Symbolic) -> Discretization:
        """The simulator's implicit step from node to node."""
        from symmuscle.simulation.integrators import build_step_function

        if dae.nz:
            raise ValueError("multiple shooting needs a DAE without algebraic variables")
        step = build_step_function(dae.residual_function(), dae.nx, dae.nu, dae.np, self.stages,
                                   tol=1e-12, max_iter=50, name="shooting_step")
        disc = Discretization(symbols=ca.MX)
        h = duration / intervals
        substep = h / self.steps_per_interval
        nodes = [disc.variable("x", dae.nx, k / intervals, f"x_{k}") for k in range(intervals + 1)]
        controls = [disc.variable("u", dae.nu, k / intervals, f"u_{k}") for k in range(intervals)]
        for k in range(intervals):
            x = nodes[k]
            for j in range(self.steps_per_interval):
                t = t0 + k * h + j * substep
                x = step(x, t, substep, controls[k], p, p)[0]
            disc.equal(nodes[k + 1] - x)
        z = ca.MX(0, 1)
        for k in range(intervals + 1):
            left, right = (k, k + 1) if k < intervals else (k - 1, k)
            rate = (nodes[right] - nodes[left]) / h
            weight = h if k < intervals else 0.0     # exact for the held controls
            disc.points.append(Point(t0 + k / intervals * duration, nodes[k], rate, z,
                                     controls[min(k, intervals - 1)], weight, True,
                                     k / intervals))
        return disc

    def __repr__(self):
        return (f"MultipleShooting(integrator={self.integrator!r}, "
                f"steps_per_interval={self.steps_per_interval})")


TRANSCRIPTIONS = {
    "trapezoidal": Trapezoidal,
    "hermite_simpson": HermiteSimpson,
    "radau": Radau,
    "multiple_shooting": MultipleShooting,
}

#: Moco's spellings (``MocoCasADiSolver.set_optim_transcription_scheme``).
MOCO_ALIASES = {"hermite-simpson": "hermite_simpson", "trapezoidal": "trapezoidal"}
_MOCO_RADAU_PREFIX = "legendre-gauss-radau-"


def make_transcription(spec: str | Transcription) -> Transcription:
    """A transcription from a name or an instance.

    Names: 'trapezoidal', 'hermite_simpson', 'radau' (degree 3),
    'multiple_shooting', and Moco's spellings 'hermite-simpson' and
    'legendre-gauss-radau-N' (Radau collocation of degree N); case and
    surrounding spaces do not matter."""
    if isinstance(spec, Transcription):
        return spec
    choices = sorted(TRANSCRIPTIONS) + sorted(set(MOCO_ALIASES) - set(TRANSCRIPTIONS)) + \
        [_MOCO_RADAU_PREFIX + "N"]
    if not isinstance(spec, str):
        raise ValueError(f"unknown transcription {spec!r}; choose one of {choices} or pass a "
                         "Transcription")
    key = spec.strip().lower()
    key = MOCO_ALIASES.get(key, key)
    if key.startswith(_MOCO_RADAU_PREFIX) and key[len(_MOCO_RADAU_PREFIX):].isdigit():
        return Radau(int(key[len(_MOCO_RADAU_PREFIX):]))
    if key not in TRANSCRIPTIONS:
        raise ValueError(f"unknown transcription {spec!r}; choose one of {choices} or pass a "
                         "Transcription")
    return TRANSCRIPTIONS[key]()
