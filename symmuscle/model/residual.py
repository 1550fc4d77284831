"""A MechModel as ONE continuous implicit DAE residual ``F(xdot, x, z, u, p, t) = 0``.

Vectors (all CasADi SX columns):

* ``x`` states, in component order: each dynamic particle's ``position`` and
  ``velocity``; each dynamic free rigid body's ``position``, ``orientation``
  (quaternion), ``velocity`` and ``angular_velocity`` (body frame); each free
  joint coordinate's ``value`` and ``speed`` (and a quaternion joint's
  ``orientation`` and ``angular_velocity``); each spring's internal states
  (``AxialSpring.internal_states``): a muscle's ``activation`` when it has
  activation dynamics, and a compliant equilibrium muscle's ``muscle_length``
  (or ``normalized_tendon_force``).  ``xdot`` their rates.
* ``z`` algebraic variables: none so far (the muscle length enters as a
  differential state of an implicit equation, which covers the case where
  its rate does not appear).
* ``u`` inputs: every Muscle's ``excitation``, every actuator's ``control``.
* ``p`` parameters: position and velocity of every non-dynamic point that is
  not driven symbolically (fixed, or moved by a Python controller), and the
  pose and velocities (world frame) of non-dynamic bodies; then every distinct
  material property symbol (a plain ``casadi.SX`` symbol, e.g.
  ``material.max_iso_force = ca.SX.sym("Fo_left")``), named like the symbol,
  with its value from ``MechModel.set_parameter(name, value)``.
* ``t`` time: symbolic prescribed motions are functions of it.

The residual has one block of rows per state block (same order, same size):
``pdot - v`` and ``m vdot - f`` for particles, the Newton-Euler rows for
free bodies (:mod:`symmuscle.model.rigid_body`), ``qdot - u`` and the
inverse-dynamics rows for joint coordinates (:mod:`symmuscle.model.multibody`),
and the implicit equations of the springs' internal states
(``AxialSpring.tension``).  Each kind of component contributes through one
protocol (:mod:`symmuscle.model.components`).

Named outputs (functions of ``x, u, p, t``): ``NAME.position`` and
``NAME.velocity`` of every particle, marker and body (free bodies also
``orientation``, jointed ones ``rotation``, and world-frame
``angular_velocity``); ``value`` and ``speed`` of coordinates; ``length``,
``length_rate``, ``force`` (tension, N) and ``force_norm`` (ArtiSynth's
``forceNorm``: |F| in N, not F/Fo) of every spring, and
``lengthening_speed`` and ``moment_arm.COORD`` in jointed models or along
paths; ``excitation`` of muscles, and ``normalized_force`` (F/Fo) of muscles
whose material has a ``max_iso_force``; ``muscle_length`` of compliant equilibrium
muscles; ``control`` and ``force`` of actuators; and
``MODEL.kinetic_energy``, ``MODEL.potential_energy`` (gravity plus the
elastic energy of springs without a muscle-length state, by 5-point
Gauss-Legendre quadrature of F(s, 0) from the rest length: exact for linear
springs; and of coordinate limit forces) and ``MODEL.energy``.

Named expressions that depend on accelerations, so not among the outputs:
``constraint_forces``, the generalized force each locked or prescribed
coordinate needs (``COORD.constraint_force``), and, with
``model.dae(joint_reactions=True)``, ``joint_reactions``: per joint the
wrench it transmits from the parent to the child, at the origin of the
child's joint frame M and in M's axes, ``JOINT.reaction_torque`` (3) and
``JOINT.reaction_force`` (3).  Along a joint's free directions it is the
generalized force of coordinate actuators and coordinate forces there.

:func:`build_dae` returns the :class:`~symmuscle.dae.ImplicitDAE` (the one
DAE container) holding the residual, the layouts, the initial state (muscle
lengths at their zero-velocity equilibrium unless set), the named outputs,
the quaternion projection and the readers and writers of the components'
values.  All its expressions share each repeated subexpression
(``casadi.cse``), so every user of the DAE evaluates and differentiates
fewer operations (``benchmarks/bench_cse.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..dae import ImplicitDAE, Layout
from ..evaluation import is_symbolic
from .components import (component_groups, equilibrium_muscle_length,  # noqa: F401
                         initial_internal_states, initial_muscle_length, is_path)
from .multibody import TreeDynamics
from .points import Particle

if TYPE_CHECKING:
    from .mech_model import MechModel

class _Builder:
    """Assembles the :class:`~symmuscle.dae.ImplicitDAE` of a MechModel (used by
    :func:`build_dae`).

    It knows no component kind: the groups of :mod:`symmuscle.model.components`
    declare their states, inputs, parameters, kinematics, forces, rows and
    energies through one protocol, and this class offers them the shared
    pieces (layouts, symbols, poses and points, forces, the kinematics a path
    reads) and assembles the functions.
    """

    def __init__(self, model, joint_reactions=False, share_subexpressions=True):
        self.model = model
        self.share = share_subexpressions
        self.tree = TreeDynamics(model, model.joints(), joint_reactions)
        self.groups = component_groups(model, self.tree)
        self.states, self.inputs, self.parameters = Layout(), Layout(), Layout()
        self.input_bounds = {}
        self.state_bounds = {}
        self.readers, self.writers = [], []
        self.outputs = {}
        self.property_symbols = {}      # symbol name -> SX symbol (material properties)
        self.numeric_materials = {}     # id(spring) -> material copy with numeric values
        self.gravity = ca.DM(model.get_gravity())

    def _each(self, hook, *args):
        for group in self.groups:
            getattr(group, hook)(self, *args)

    # -- declarations (used by the groups) ---------------------------------------
    def add_state(self, owner, field, size, read, write, bounds=None):
        """A state block ``owner.field``; ``read()`` gives its current value
        (``None``: computed by a group's ``initial_state``), ``write(v)`` stores one;
        ``bounds``: default optimal-control bounds of a scalar state."""
        block = self.states.add(owner.name, field, size)
        if bounds is not None:
            self.state_bounds[f"{owner.name}.{field}"] = tuple(bounds)
        self.readers.append(("x", block, read))
        self.writers.append((block, write))

    def add_input(self, owner, field, read, bounds):
        """A scalar input ``owner.field`` with its optimal-control bounds."""
        block = self.inputs.add(owner.name, field, 1)
        self.readers.append(("u", block, read))
        self.input_bounds[f"{owner.name}.{field}"] = tuple(bounds)

    def add_parameter(self, owner, field, size, read):
        block = self.parameters.add(owner.name, field, size)
        self.readers.append(("p", block, read))

    def add_outputs(self, owner, **values):
        for name, value in values.items():
            key = f"{owner.name}.{name}"
            if key in self.outputs:
                raise ValueError(f"two model outputs are named {key!r}; rename one of the "
                                 "components")
            self.outputs[key] = value

    def numeric_material(self, spring):
        """The spring's material with each property symbol replaced by its value
        (``MechModel.set_parameter``); the symbols are recorded for ``p``."""
        material = spring.material
        symbolic = {k: v for k, v in material.properties().items() if is_symbolic(v)}
        for prop, value in symbolic.items():
            if not (isinstance(value, ca.SX) and value.is_symbolic()):
                raise ValueError(f"spring {spring.name!r}: property {prop!r} must be a number or "
                                 f"a plain casadi.SX symbol, got the expression {value}")
            name = value.name()
            known = self.property_symbols.setdefault(name, value)
            if not ca.is_equal(known, value):
                raise ValueError(f"two different symbols are named {name!r} (spring "
                                 f"{spring.name!r}, property {prop!r}); symbol names must be "
                                 "unique")
        if not symbolic:
            return material
        numeric = material.copy()
        for prop, value in symbolic.items():
            try:
                numeric.set_properties(**{prop: self.model.get_parameter(value.name())})
            except ValueError as error:
                raise ValueError(f"spring {spring.name!r}, parameter {value.name()!r}: "
                                 f"{error}") from None
        numeric.check_properties()
        return numeric

    def allocate(self):
        self._each("allocate")
        for name in self.property_symbols:
            if name in self.parameters.names:
                raise ValueError(f"the symbol name {name!r} is already a parameter of the "
                                 "model; choose another name")
            self.add_parameter(_Named(name), None, 1, lambda n=name: self.model.get_parameter(n))

    # -- symbols -----------------------------------------------------------------
    def symbols(self):
        self.x = ca.SX.sym("x", self.states.size)
        self.xdot = ca.SX.sym("xdot", self.states.size)
        self.z = ca.SX.sym("z", 0)
        self.u = ca.SX.sym("u", self.inputs.size)
        # fixed-point parameters, then the material property symbols themselves
        self.property_vector = ca.vertcat(ca.SX(0, 1), *self.property_symbols.values())
        self.p = ca.vertcat(
            ca.SX.sym("p", self.parameters.size - self.property_vector.numel()),
            self.property_vector)
        self.t = ca.SX.sym("t")
        self.tree.symbols()
        # rates for time derivatives of kinematic expressions: kinematic rates of the
        # position-level states (and, for accelerations, xdot of the velocity states)
        positions, accelerations = ca.SX.zeros(self.states.size), ca.SX.zeros(self.states.size)
        parameter_rates = ca.SX.zeros(self.p.numel())
        self._each("rates", positions, accelerations, parameter_rates)
        self.tree.set_rates(self.x, positions, positions + accelerations, self.p,
                            parameter_rates, self.t)

    def state(self, owner, field, rate=False):
        return (self.xdot if rate else self.x)[self.states.slice(owner.name, field)]

    def parameter(self, owner, field):
        return self.p[self.parameters.slice(owner.name, field)]

    def input(self, owner, field):
        return self.u[self.inputs.slice(owner.name, field)]

    # -- the kinematics a path reads ---------------------------------------------
    def frame_pose(self, frame):
        """World position of ``frame``'s origin and its rotation (``None``: ground);
        with :meth:`point_position` and :meth:`coordinate_value` this is the
        kinematics a path's ``path_length`` reads."""
        if frame is None:
            return ca.SX.zeros(3), ca.SX.eye(3)
        if id(frame) not in self.pose:
            raise ValueError(f"frame {getattr(frame, 'name', frame)!r} is not a rigid body of "
                             f"model {self.model.name!r}")
        return self.pose[id(frame)][:2]

    def point_position(self, point):
        if id(point) not in self.point:
            raise ValueError(f"point {getattr(point, 'name', point)!r} is not a particle or "
                             f"frame marker of model {self.model.name!r}")
        return self.point[id(point)][0]

    def coordinate_value(self, coordinate):
        return self.tree.coordinate_value(coordinate)

    # -- forces ------------------------------------------------------------------
    def apply_force(self, point, f):
        """Add the world force ``f`` at a particle or a frame marker."""
        if isinstance(point, Particle):
            self.force[id(point)] += f
            return
        body = point.get_frame()
        _, R, _, _ = self.pose[id(body)]
        self.apply_body_force(body, ca.mtimes(R, ca.DM(point.get_location())), f)

    def apply_body_force(self, body, arm, f, torque=0):
        """Add the world force ``f`` on rigid ``body`` at the world offset
        ``arm`` from its mass centre, and a free world ``torque``."""
        self.force[id(body)] += f
        self.torque[id(body)] += ca.cross(arm, f) + torque

    def forces(self):
        bodies = self.model.rigid_bodies()
        self.force = {id(c): ca.SX.zeros(3) for c in self.model.particles() + bodies}
        self.torque = {id(body): ca.SX.zeros(3) for body in bodies}
        self.elastic_energy = 0
        self.path_powers = []           # (ldot, tension) of forces that act by virtual power
        self._each("forces")
        self._each("loads")
        # inverse dynamics of the jointed bodies and the virtual-power product
        # (:meth:`TreeDynamics.generalized_forces`)
        self.speed_rows, on_states = self.tree.generalized_forces(
            self.pose, self.force, self.torque, self.path_powers)
        self._each("reactions", on_states)
        self.constraint_forces, self.reactions = {}, {}
        for joint, kind, coordinate, block in self.tree.speed_slices():
            if kind == "coordinate" and not coordinate.is_free:
                self.constraint_forces[f"{coordinate.name}.constraint_force"] = \
                    self.speed_rows[block]
            elif kind == "reaction":
                self.reactions[f"{joint.name}.reaction_torque"] = self.speed_rows[block][:3]
                self.reactions[f"{joint.name}.reaction_force"] = self.speed_rows[block][3:]

    def energy_outputs(self):
        kinetic, potential = 0, self.elastic_energy
        for group in self.groups:
            group_kinetic, group_potential = group.energy(self)
            kinetic += group_kinetic
            potential += group_potential
        name = self.model.name
        self.outputs[f"{name}.kinetic_energy"] = kinetic
        self.outputs[f"{name}.potential_energy"] = potential
        self.outputs[f"{name}.energy"] = kinetic + potential

    # -- assembly ------------------------------------------------------------------
    def kinematics(self) -> None:
        """Checks, layouts, symbols and the bodies' and points' kinematics: all a
        path's ``path_length`` reads (the first steps of :meth:`build`)."""
        self._each("check")
        self.allocate()
        self.symbols()
        self.pose, self.point = {}, {}
        self._each("kinematics")

    def build(self) -> ImplicitDAE:
        self.kinematics()
        self.forces()
        rows = [row for group in self.groups for row in group.rows(self)]
        residual = ca.vertcat(*rows) if rows else ca.SX.zeros(0)
        self.energy_outputs()
        residual = self.substitute_coordinates(residual)
        if self.share:
            residual = self.share_subexpressions(residual)
        dae = ImplicitDAE(
            self.x, self.xdot, residual, self.z, self.u, self.p, self.t, name=self.model.name,
            state_names=self.states, input_names=self.inputs, parameter_names=self.parameters,
            outputs=self.outputs, input_bounds=self.input_bounds,
            state_bounds={**self.state_bounds,
                          **{f"{c.name}.value": c.range for c in self.tree.coordinates
                             if c.is_free and c.range != (-np.inf, np.inf)}},
            projection=self.projection(), constraint_forces=self.constraint_forces,
            joint_reactions=self.reactions, readers=self.readers, writers=self.writers)
        dae.x0 = dae.read_state()           # the values the components store, then
        dae.complete_x0_on_first_read(      # the ones they compute, when first read
            lambda x0: self._each("initial_state", dae, x0))
        return dae

    def substitute_coordinates(self, residual):
        """Replace the coordinate symbols of the kinematics by states, prescribed
        functions of time or locked values, in the residual and all outputs."""
        symbols, values = self.tree.substitution(self)
        if not symbols:
            return residual
        return self.transform_expressions(
            residual, lambda expressions: ca.substitute(expressions, symbols, values))

    def share_subexpressions(self, residual):
        """The residual, outputs, constraint forces and joint reactions with
        every repeated subexpression made one shared node (``casadi.cse``, over
        all of them at once, so a function of several shares them too).

        The expressions are built by the components independently, so the
        same kinematics (a body's pose, a path's length and its rate, a
        muscle's normalized length) appears once per reader; merging the
        copies cuts the residual's operations and, more, the work of its
        derivatives.  Only identical operations on identical arguments merge;
        values stay bitwise equal on the chain, star and arm models of
        ``benchmarks/bench_cse.py`` and within 1e-14 relative on the
        squat-to-stand model, derivatives within rounding (their sums
        accumulate in another order).

        Expressions with more than :data:`CSE_CALL_LIMIT` calls of functions
        (the ellipsoid wraps' solves, :meth:`RigidEllipsoid.wrap_function`)
        are left as they are: ``casadi.cse``'s time grows with the call nodes
        (arm26, 269 calls: 60 s instead of 2 s to build) while the calls, not
        the shared arithmetic, dominate evaluating them (0.30 s against
        0.29 s).  A few calls (tabulated external loads) cost it little."""
        return self.transform_expressions(
            residual, lambda expressions: expressions
            if _function_calls(expressions) > CSE_CALL_LIMIT else ca.cse(expressions))

    def transform_expressions(self, residual, transform):
        """Apply ``transform`` (list of SX -> list of SX, one call) to the
        residual and every output, constraint force and joint reaction; the
        tables are updated in place and the new residual is returned."""
        tables = [self.outputs, self.constraint_forces, self.reactions]
        names = [list(table) for table in tables]
        expressions = transform(
            [ca.SX(residual)] + [ca.SX(table[n]) for table, keys in zip(tables, names)
                                 for n in keys])
        start = 1
        for table, keys in zip(tables, names):
            table.update(zip(keys, expressions[start:start + len(keys)]))
            start += len(keys)
        return expressions[0]

    def projection(self) -> ca.SX:
        """The state with each quaternion normalized."""
        projected = ca.SX(self.x)
        for (owner, field_name), block in self.states.blocks():
            if field_name == "orientation":
                projected[block] = self.x[block] / ca.norm_2(self.x[block])
        return projected


#: Most function calls in a model's expressions for which ``casadi.cse`` is
#: still applied (see :meth:`_Builder.share_subexpressions`).
CSE_CALL_LIMIT = 16


def _function_calls(expressions: list) -> int:
    """How many calls of functions the SX ``expressions`` hold."""
    stacked = ca.vertcat(*[ca.vec(e) for e in expressions])
    scan = ca.Function("scan", ca.symvar(stacked), [stacked])
    return sum(scan.instruction_id(k) == ca.OP_CALL for k in range(scan.n_instructions()))


class _Named:
    """An owner with only a name (a material property symbol's parameter)."""

    def __init__(self, name):
        self.name = name


def build_dae(model: MechModel, joint_reactions: bool = False,
              share_subexpressions: bool = True) -> ImplicitDAE:
    """Turn ``model`` into its :class:`~symmuscle.dae.ImplicitDAE` (see the
    module docstring); ``joint_reactions`` adds the joints' reaction wrenches
    (``ImplicitDAE.joint_reactions``; it makes the residual's construction
    longer, not the residual); ``share_subexpressions`` False skips
    ``casadi.cse`` (:meth:`_Builder.share_subexpressions`): a quicker build
    for a DAE evaluated only a few times, numerically."""
    return _Builder(model, joint_reactions, share_subexpressions).build()
