"""A MechModel as ONE continuous implicit DAE residual ``F(xdot, x, z, u, p, t) = 0``.

Vectors (all CasADi SX columns):

* ``x`` states, in component order: each dynamic particle's ``position`` and
  ``velocity``; each dynamic rigid body's ``position``, ``orientation``
  (quaternion), ``velocity`` and ``angular_velocity`` (body frame); each
  spring's internal states (``AxialSpring.internal_states``): a muscle's
  ``activation`` when it has activation dynamics, and a compliant equilibrium
  muscle's ``muscle_length`` (or ``normalized_tendon_force``).  ``xdot`` their
  rates.
* ``z`` algebraic variables: none so far (the muscle length enters as a
  differential state of an implicit equation, which covers the case where
  its rate does not appear).
* ``u`` inputs: every Muscle's ``excitation``.
* ``p`` parameters: position and velocity of every non-dynamic point that is
  not driven symbolically (fixed, or moved by a Python controller), and the
  pose and velocities (world frame) of non-dynamic bodies; then every distinct
  material property symbol (a plain ``casadi.SX`` symbol, e.g.
  ``material.max_iso_force = ca.SX.sym("Fo_left")``), named like the symbol,
  with its value from ``MechModel.set_parameter(name, value)``.
* ``t`` time: symbolic prescribed motions are functions of it.

The residual has one block of rows per state block (same order, same size):
``pdot - v`` and ``m vdot - f`` for particles, the Newton-Euler rows for
bodies (:mod:`symmuscle.model.rigid_body`), and the implicit equations of
the springs' internal states (``AxialSpring.tension``).

Named outputs (functions of ``x, u, p, t``): ``NAME.position`` and
``NAME.velocity`` of every particle, marker and body (bodies also
``orientation`` and world-frame ``angular_velocity``); ``length``,
``length_rate``, ``force`` (tension) and ``force_norm`` of every spring;
``excitation`` of muscles; ``muscle_length`` of compliant equilibrium muscles;
and ``MODEL.kinetic_energy``, ``MODEL.potential_energy`` (gravity plus the
elastic energy of springs without a muscle-length state, by 5-point
Gauss-Legendre quadrature of F(s, 0) from the rest length: exact for linear
springs) and ``MODEL.energy``.

:func:`build_dae` returns a :class:`ModelDAE` holding the residual function,
the layouts, the initial state, named outputs and the quaternion projection.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..evaluation import is_symbolic
from .actuators import CoordinateActuator, PointToPointActuator
from .axial_spring import Muscle
from .multibody import TreeDynamics
from .points import Particle
from .rigid_body import quaternion_rate, rotation_matrix

VECTOR_LABELS = {3: ("x", "y", "z"), 4: ("w", "x", "y", "z")}

#: 5-point Gauss-Legendre nodes and weights on [0, 1] (elastic potential by quadrature).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(5)
_GL_NODES, _GL_WEIGHTS = (_GL_NODES + 1) / 2, _GL_WEIGHTS / 2


class Layout:
    """Named blocks ``(owner, field)`` of a flat vector."""

    def __init__(self):
        self._blocks = {}
        self.names = []

    def add(self, owner: str, field: str | None, size: int) -> slice:
        """A block named ``owner.field`` (just ``owner`` when ``field`` is None)."""
        start = len(self.names)
        labels = VECTOR_LABELS.get(size) if size > 1 else None
        head = owner if field is None else f"{owner}.{field}"
        for i in range(size):
            suffix = f".{labels[i]}" if labels else (f"[{i}]" if size > 1 else "")
            self.names.append(f"{head}{suffix}")
        block = slice(start, start + size)
        self._blocks[(owner, field)] = block
        return block

    def slice(self, owner: str, field: str) -> slice:
        return self._blocks[(owner, field)]

    def blocks(self):
        """``((owner, field), slice)`` pairs in vector order."""
        return list(self._blocks.items())

    @property
    def size(self) -> int:
        return len(self.names)

    def __contains__(self, key):
        return key in self._blocks


@dataclass
class ModelDAE:
    """The implicit DAE of a model and everything needed to use it.

    Functions (``casadi.Function``, SX):

    * ``residual(xdot, x, z, u, p, t) -> F``;
    * ``outputs(x, u, p, t) -> y``, the named outputs stacked
      (``output_slices[name]`` locates each, e.g. ``"mus1.force_norm"``);
    * ``project(x) -> x`` with each quaternion normalized;
    * ``constraint_forces(xdot, x, z, u, p, t) -> Q``: the generalized force
      each locked or prescribed coordinate needs (``constraint_force_names``,
      ``COORD.constraint_force``); it depends on accelerations, so it is not
      among the outputs.

    ``x0`` is the initial state (muscle lengths at their zero-velocity
    equilibrium unless set), ``u0`` / ``p0`` the current inputs and
    parameters.  :meth:`read_inputs` and :meth:`read_parameters` read the
    current values from the components (after controllers ran);
    :meth:`write_state` stores a state back into them.
    """

    name: str
    residual: ca.Function
    outputs: ca.Function
    project: ca.Function
    states: Layout
    inputs: Layout
    parameters: Layout
    output_slices: dict
    x0: np.ndarray
    symbols: dict = field(repr=False)
    expressions: dict = field(repr=False)
    _readers: list = field(repr=False)
    _writers: list = field(repr=False)
    input_bounds: dict = field(default_factory=dict)
    constraint_forces: ca.Function | None = field(default=None, repr=False)
    constraint_force_names: list = field(default_factory=list)
    state_bounds: dict = field(default_factory=dict)

    @property
    def state_names(self):
        return list(self.states.names)

    @property
    def input_names(self):
        return list(self.inputs.names)

    @property
    def parameter_names(self):
        return list(self.parameters.names)

    @property
    def output_names(self):
        return list(self.output_slices)

    @property
    def u0(self) -> np.ndarray:
        return self.read_inputs()

    @property
    def p0(self) -> np.ndarray:
        return self.read_parameters()

    def read_inputs(self) -> np.ndarray:
        u = np.zeros(self.inputs.size)
        for target, block, read in self._readers:
            if target == "u":
                u[block] = read()
        return u

    def read_parameters(self) -> np.ndarray:
        p = np.zeros(self.parameters.size)
        for target, block, read in self._readers:
            if target == "p":
                p[block] = read()
        return p

    def read_state(self) -> np.ndarray:
        """The current state, read from the components (as written by
        :meth:`write_state`, e.g. by the simulator before each step); internal
        states that no component stores keep their initial value."""
        x = self.x0.copy()
        for target, block, read in self._readers:
            value = read() if target == "x" else None
            if value is not None:
                x[block] = value
        return x

    def write_state(self, x):
        """Store state ``x`` into the components (positions, velocities, muscle lengths)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        for block, write in self._writers:
            write(x[block])

    def evaluate_outputs(self, x, u=None, p=None, t=0.0) -> dict:
        """All named outputs at one point, as floats or NumPy vectors."""
        u = self.read_inputs() if u is None else u
        p = self.read_parameters() if p is None else p
        y = np.asarray(self.outputs(x, u, p, t)).reshape(-1)
        return {name: (float(y[s][0]) if s.stop - s.start == 1 else y[s].copy())
                for name, s in self.output_slices.items()}

    def state(self, x, owner: str, field: str) -> np.ndarray:
        """The block ``owner.field`` of a state vector (or of rows of states)."""
        return np.asarray(x)[..., self.states.slice(owner, field)]

    def to_implicit_dae(self):
        """The same residual as a :class:`symmuscle.dae.ImplicitDAE` (the
        optimal-control layer's container); excitations are bounded to [0, 1],
        actuator controls to their ``control_bounds``, coordinate values to
        their ranges."""
        from ..dae import ImplicitDAE

        s = self.symbols
        return ImplicitDAE(
            x=s["x"], xdot=s["xdot"], residual=self.expressions["residual"], z=s["z"],
            u=s["u"], p=s["p"], t=s["t"], state_names=self.state_names,
            control_names=self.input_names, parameter_names=self.parameter_names,
            outputs=dict(self.expressions["outputs"]), initial_state=self.x0,
            parameter_values=self.read_parameters(),
            control_bounds={name: self.input_bounds.get(name, (0.0, 1.0))
                            for name in self.input_names},
            state_bounds=dict(self.state_bounds))


class _Builder:
    """Assembles a :class:`ModelDAE` from a MechModel (used by :func:`build_dae`)."""

    def __init__(self, model):
        self.model = model
        self.particles = model.particles()
        self.bodies = model.rigid_bodies()
        self.markers = model.frame_markers()
        self.springs = model.axial_springs()
        self.actuators = model.actuators()
        self.tree = TreeDynamics(model, model.joints())
        self.free_bodies = [b for b in self.bodies if id(b) not in self.tree.children]
        self.states, self.inputs, self.parameters = Layout(), Layout(), Layout()
        self.input_bounds = {}
        self.readers, self.writers = [], []
        self.outputs = {}
        self.property_symbols = {}      # symbol name -> SX symbol (material properties)
        self.numeric_materials = {}     # id(spring) -> material copy with numeric values

    # -- layout ----------------------------------------------------------------
    def check(self):
        points = {id(p) for p in self.particles} | {id(m) for m in self.markers}
        bodies = {id(b) for b in self.bodies}
        for marker in self.markers:
            frame = marker.get_frame()
            if frame is None or id(frame) not in bodies:
                raise ValueError(f"frame marker {marker.name!r} must be attached to a rigid body "
                                 f"of model {self.model.name!r}")
        for actuator in self.actuators:
            ends = actuator.points if isinstance(actuator, PointToPointActuator) else ()
            if any(id(p) not in points for p in ends):
                raise ValueError(f"actuator {actuator.name!r}: both points must be particles or "
                                 f"frame markers added to model {self.model.name!r}")
            if isinstance(actuator, CoordinateActuator) and \
                    actuator.coordinate not in self.tree.coordinates:
                raise ValueError(f"actuator {actuator.name!r}: coordinate "
                                 f"{actuator.coordinate.name!r} belongs to no joint of model "
                                 f"{self.model.name!r}")
        for spring in self.springs:
            ends = (spring.get_first_point(), spring.get_second_point())
            if is_path(spring):
                self.numeric_materials[id(spring)] = self.numeric_material(spring)
                continue
            if any(p is None or id(p) not in points for p in ends):
                raise ValueError(f"spring {spring.name!r}: both end points must be particles or "
                                 f"frame markers added to model {self.model.name!r}")
            self.numeric_materials[id(spring)] = self.numeric_material(spring)
        for particle in self.particles:
            if particle.is_dynamic() and particle.mass <= 0:
                raise ValueError(f"dynamic particle {particle.name!r} needs mass in (0, inf), "
                                 f"got {particle.mass!r}")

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
        for particle in self.particles:
            if particle.is_dynamic():
                self._state_block(particle, "position", 3, particle.get_position,
                                  particle.set_position)
                self._state_block(particle, "velocity", 3, particle.get_velocity,
                                  particle.set_velocity)
            elif not particle.has_prescribed_motion():
                self._parameter_block(particle, "position", 3, particle.get_position)
                self._parameter_block(particle, "velocity", 3, particle.get_velocity)
        for body in self.free_bodies:
            if body.is_dynamic():
                self._state_block(body, "position", 3, body.get_position, body.set_position)
                self._state_block(body, "orientation", 4, body.get_orientation,
                                  body.set_orientation)
                self._state_block(body, "velocity", 3, body.get_velocity, body.set_velocity)
                self._state_block(
                    body, "angular_velocity", 3,
                    lambda b=body: b.get_rotation().T @ b.get_angular_velocity(),
                    lambda w, b=body: b.set_angular_velocity(b.get_rotation() @ w))
            else:
                for name, getter in (("position", body.get_position),
                                     ("orientation", body.get_orientation),
                                     ("velocity", body.get_velocity),
                                     ("angular_velocity", body.get_angular_velocity)):
                    self._parameter_block(body, name, 4 if name == "orientation" else 3, getter)
        self.tree.allocate(self)
        for spring in self.springs:
            for name in spring.internal_states():
                write = {"muscle_length": lambda v, s=spring: s.set_muscle_length(float(v[0])),
                         "activation": lambda v, s=spring: s.set_activation(float(v[0]))
                         }.get(name, lambda v: None)
                read = {"muscle_length": spring.get_muscle_length,
                        "activation": spring.get_activation}.get(name, lambda: None)
                self._state_block(spring, name, 1, read, write)
            if isinstance(spring, Muscle):
                block = self.inputs.add(spring.name, "excitation", 1)
                self.readers.append(("u", block, lambda s=spring: float(s.get_excitation())))
                self.input_bounds[f"{spring.name}.excitation"] = (0.0, 1.0)
        for actuator in self.actuators:
            block = self.inputs.add(actuator.name, "control", 1)
            self.readers.append(("u", block, actuator.get_control))
            self.input_bounds[f"{actuator.name}.control"] = actuator.control_bounds
        for name in self.property_symbols:
            if name in self.parameters.names:
                raise ValueError(f"the symbol name {name!r} is already a parameter of the "
                                 "model; choose another name")
            block = self.parameters.add(name, None, 1)
            self.readers.append(("p", block, lambda n=name: self.model.get_parameter(n)))

    def _state_block(self, owner, field, size, read, write):
        block = self.states.add(owner.name, field, size)
        self.readers.append(("x", block, read))
        self.writers.append((block, write))

    def _parameter_block(self, owner, field, size, read):
        block = self.parameters.add(owner.name, field, size)
        self.readers.append(("p", block, read))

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
        positions, accelerations = self.state_rates()
        self.tree.set_rates(self.x, positions, accelerations, self.p, self.parameter_rates(),
                            self.t)

    def state_rates(self):
        """Rates of the states for time derivatives of kinematic expressions:
        (kinematic rates of the position-level states, and the same plus
        ``xdot`` of the velocity-level states)."""
        positions, accelerations = ca.SX.zeros(self.states.size), ca.SX.zeros(self.states.size)
        for particle in (p for p in self.particles if p.is_dynamic()):
            position = self.states.slice(particle.name, "position")
            velocity = self.states.slice(particle.name, "velocity")
            positions[position] = self.x[velocity]
            accelerations[velocity] = self.xdot[velocity]
        for body in (b for b in self.free_bodies if b.is_dynamic()):
            q, w = self.state(body, "orientation"), self.state(body, "angular_velocity")
            positions[self.states.slice(body.name, "position")] = self.state(body, "velocity")
            positions[self.states.slice(body.name, "orientation")] = quaternion_rate(q, w)
            for name in ("velocity", "angular_velocity"):
                block = self.states.slice(body.name, name)
                accelerations[block] = self.xdot[block]
        return positions, positions + accelerations

    def parameter_rates(self):
        """Rates of the parameters: the set velocity of fixed or driven points."""
        rates = ca.SX.zeros(self.p.numel())
        for particle in self.particles:
            if not particle.is_dynamic() and not particle.has_prescribed_motion():
                rates[self.parameters.slice(particle.name, "position")] = \
                    self.parameter(particle, "velocity")
        for body in (b for b in self.bodies if not b.is_dynamic()):
            rates[self.parameters.slice(body.name, "position")] = self.parameter(body, "velocity")
        return rates

    def state(self, owner, field, rate=False):
        return (self.xdot if rate else self.x)[self.states.slice(owner.name, field)]

    def parameter(self, owner, field):
        return self.p[self.parameters.slice(owner.name, field)]

    # -- kinematics --------------------------------------------------------------
    def kinematics(self):
        """Symbolic position and velocity of every point, pose of every body."""
        self.pose = {}
        for body in self.free_bodies:
            source = self.state if body.is_dynamic() else self.parameter
            p, q, v = (source(body, f) for f in ("position", "orientation", "velocity"))
            R = rotation_matrix(q)
            w = source(body, "angular_velocity")  # body frame in a state, world in a parameter
            w_world = ca.mtimes(R, w) if body.is_dynamic() else w
            self.pose[id(body)] = (p, R, v, w_world)
            self._add_outputs(body, position=p, orientation=q, velocity=v,
                              angular_velocity=w_world)
        self.tree.kinematics(self.pose)
        for joint in self.tree.joints:
            p, R, v, w_world = self.pose[id(joint.child)]
            self._add_outputs(joint.child, position=p, rotation=ca.reshape(R.T, 9, 1),
                              velocity=v, angular_velocity=w_world)
        self.coordinate_outputs()
        self.point = {}
        for particle in self.particles:
            if particle.is_dynamic():
                kin = (self.state(particle, "position"), self.state(particle, "velocity"))
            elif particle.has_prescribed_motion():
                kin = particle.prescribed_motion(self.t)
            else:
                kin = (self.parameter(particle, "position"), self.parameter(particle, "velocity"))
            self.point[id(particle)] = kin
        for marker in self.markers:
            p, R, v, w_world = self.pose[id(marker.get_frame())]
            arm = ca.mtimes(R, ca.DM(marker.get_location()))
            self.point[id(marker)] = (p + arm, v + ca.cross(w_world, arm))
        for point in self.particles + self.markers:
            position, velocity = self.point[id(point)]
            self._add_outputs(point, position=position, velocity=velocity)

    def coordinate_outputs(self):
        for c in self.tree.coordinates:
            q, u, _ = self.tree._coordinate_symbols(c)
            self._add_outputs(c, value=q, speed=u)
        for joint in (j for j in self.tree.joints if j.HAS_QUATERNION):
            self._add_outputs(joint, orientation=self.state(joint, "orientation"),
                              angular_velocity=self.state(joint, "angular_velocity"))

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

    def _add_outputs(self, owner, **values):
        for name, value in values.items():
            self.outputs[f"{owner.name}.{name}"] = value

    # -- forces ------------------------------------------------------------------
    def forces(self):
        self.force = {id(c): ca.SX.zeros(3) for c in self.particles + self.bodies}
        self.torque = {id(b): ca.SX.zeros(3) for b in self.bodies}
        self.muscle_rows = {}
        self.elastic_energy = 0
        self.path_powers = []           # (ldot, tension) of forces that act by virtual power
        for spring in self.springs:
            self.spring_forces(spring)
        for actuator in self.actuators:
            self.actuator_forces(actuator)
        for effector in self.model.force_effectors():
            self.coordinate_force(effector)
        g = ca.DM(self.model.get_gravity())
        for component in self.particles + self.bodies:
            self.force[id(component)] += component.mass * g
        self.generalized_forces()

    def actuator_forces(self, actuator):
        control = self.u[self.inputs.slice(actuator.name, "control")]
        force = actuator.force(control)
        self._add_outputs(actuator, control=control, force=force)
        if isinstance(actuator, CoordinateActuator):
            _, speed, _ = self.tree._coordinate_symbols(actuator.coordinate)
            self.path_powers.append((speed, -force))
            return
        (x0, _), (x1, _) = (self.point[id(p)] for p in actuator.points)
        length = ca.norm_2(x1 - x0)
        self.path_powers.append((self.tree.velocity(length), force))
        self._add_outputs(actuator, length=length)

    def coordinate_force(self, effector):
        """A force on one coordinate (positive along it), by virtual power; its
        potential joins the elastic energy."""
        if effector.coordinate not in self.tree.coordinates:
            raise ValueError(f"force {effector.name!r}: coordinate {effector.coordinate.name!r} "
                             f"belongs to no joint of model {self.model.name!r}")
        value, speed, _ = self.tree._coordinate_symbols(effector.coordinate)
        force = effector.generalized_force(value, speed)
        self.path_powers.append((speed, -force))
        self.elastic_energy += effector.potential_energy(value)
        self._add_outputs(effector, force=force)

    def generalized_forces(self):
        """Inverse dynamics of the jointed bodies, and the forces that act by
        virtual power (paths, actuators, reactions on free parents)
        (:meth:`TreeDynamics.generalized_forces`)."""
        per_speed, on_states = self.tree.generalized_forces(self.pose, self.force, self.torque,
                                                            self.path_powers)
        self.joint_speed_rows = per_speed
        for particle in (p for p in self.particles if p.is_dynamic()):
            self.force[id(particle)] -= on_states[self.states.slice(particle.name, "velocity")]
        for body in (b for b in self.free_bodies if b.is_dynamic()):
            R = self.pose[id(body)][1]
            self.force[id(body)] -= on_states[self.states.slice(body.name, "velocity")]
            self.torque[id(body)] -= ca.mtimes(
                R, on_states[self.states.slice(body.name, "angular_velocity")])
        self.constraint_forces = {
            f"{coordinate.name}.constraint_force": per_speed[block]
            for _, coordinate, block in self.tree.speed_slices()
            if coordinate is not None and not coordinate.is_free}

    def spring_forces(self, spring):
        if is_path(spring):
            l = ca.SX(spring.path_length(self))
            ldot = self.tree.velocity(l)
        else:
            p0, p1 = spring.get_first_point(), spring.get_second_point()
            (x0, v0), (x1, v1) = self.point[id(p0)], self.point[id(p1)]
            d = x1 - x0
            l = ca.norm_2(d)
            positive = l > 0
            direction = ca.if_else(positive, d / ca.if_else(positive, l, 1), ca.SX.zeros(3))
            ldot = ca.dot(direction, v1 - v0)
        excitation = self.u[self.inputs.slice(spring.name, "excitation")] \
            if isinstance(spring, Muscle) else 0
        names = spring.internal_states()
        states = {name: self.state(spring, name) for name in names}
        rates = {name: self.state(spring, name, rate=True) for name in names}
        tension, rows = spring.tension(l, ldot, excitation, states, rates)
        self.muscle_rows[spring.name] = rows
        for name, value in states.items():
            self.outputs[f"{spring.name}.{name}"] = value
        if "normalized_tendon_force" in states:
            self.outputs[f"{spring.name}.muscle_length"] = \
                spring.material.muscle_length_from_tendon_force(
                    l, states["normalized_tendon_force"])
        if spring.material_state() is None:
            self.elastic_energy += self._elastic_potential(spring, l, excitation,
                                                           self.property_vector)
        if is_path(spring):
            self.path_powers.append((ldot, tension))
        else:
            tension = ca.if_else(positive, tension, 0)
            self.apply_force(p0, tension * direction)
            self.apply_force(p1, -tension * direction)
        scaling = spring.force_scaling()
        self._add_outputs(spring, length=l, length_rate=ldot, force=tension,
                          force_norm=ca.fabs(tension) / scaling)
        if is_path(spring) or self.tree.coordinates:
            self.outputs[f"{spring.name}.lengthening_speed"] = ldot
            for c in self.tree.coordinates:
                q = self.tree.coordinate_value(c)
                if ca.depends_on(l, q):
                    self.outputs[f"{spring.name}.moment_arm.{c.name}"] = -ca.jacobian(l, q)
        if isinstance(spring, Muscle):
            self.outputs[f"{spring.name}.excitation"] = excitation

    @staticmethod
    def _elastic_potential(spring, l, excitation, properties):
        """Integral of F(s, 0) ds from the rest length to l (5-point
        Gauss-Legendre: exact for polynomial laws up to degree 9); ``properties``
        are the material property symbols (extra inputs of the law)."""
        l0 = spring.rest_length
        s, a = ca.SX.sym("s"), ca.SX.sym("a")
        law = ca.Function("elastic", [s, a, properties],
                          [spring.material.force(s, 0, l0, a)])
        total = 0
        for node, weight in zip(_GL_NODES, _GL_WEIGHTS):
            total += float(weight) * law(l0 + float(node) * (l - l0), excitation, properties)
        return total * (l - l0)

    def apply_force(self, point, f):
        if isinstance(point, Particle):
            self.force[id(point)] += f
            return
        body = point.get_frame()
        _, R, _, _ = self.pose[id(body)]
        self.force[id(body)] += f
        self.torque[id(body)] += ca.cross(ca.mtimes(R, ca.DM(point.get_location())), f)

    # -- residual ------------------------------------------------------------------
    def residual_rows(self):
        rows = []
        for particle in (p for p in self.particles if p.is_dynamic()):
            v = self.state(particle, "velocity")
            rows += [self.state(particle, "position", True) - v,
                     particle.mass * self.state(particle, "velocity", True)
                     - self.force[id(particle)]]
        for body in (b for b in self.free_bodies if b.is_dynamic()):
            fields = ("position", "orientation", "velocity", "angular_velocity")
            rows.append(body.newton_euler_residual(
                tuple(self.state(body, f, True) for f in fields),
                tuple(self.state(body, f) for f in fields),
                self.force[id(body)], self.torque[id(body)]))
        rows += self.joint_rows()
        for spring in self.springs:
            rows += self.muscle_rows[spring.name]
        return ca.vertcat(*rows) if rows else ca.SX.zeros(0)

    def joint_rows(self):
        """Per free coordinate ``qdot - u`` and its inverse-dynamics row; per
        quaternion joint the quaternion kinematics and three rows."""
        rows = []
        for joint, coordinate, block in self.tree.speed_slices():
            if coordinate is None:
                q, w = self.state(joint, "orientation"), self.state(joint, "angular_velocity")
                rows += [self.state(joint, "orientation", True) - quaternion_rate(q, w),
                         self.joint_speed_rows[block]]
            elif coordinate.is_free:
                rows += [self.state(coordinate, "value", True) - self.state(coordinate, "speed"),
                         self.joint_speed_rows[block]]
        return rows

    def energy_outputs(self):
        kinetic, potential = 0, self.elastic_energy
        g = ca.DM(self.model.get_gravity())
        for particle in (p for p in self.particles if p.is_dynamic()):
            v = self.state(particle, "velocity")
            kinetic += 0.5 * particle.mass * ca.dot(v, v)
            potential -= particle.mass * ca.dot(g, self.state(particle, "position"))
        for body in (b for b in self.free_bodies if b.is_dynamic()):
            kinetic += body.kinetic_energy(self.state(body, "velocity"),
                                           self.state(body, "angular_velocity"))
            potential -= body.mass * ca.dot(g, self.state(body, "position"))
        kinetic += self.tree.kinetic_energy(self.pose)
        for joint in self.tree.joints:
            potential -= joint.child.mass * ca.dot(g, self.pose[id(joint.child)][0])
        name = self.model.name
        self.outputs[f"{name}.kinetic_energy"] = kinetic
        self.outputs[f"{name}.potential_energy"] = potential
        self.outputs[f"{name}.energy"] = kinetic + potential

    # -- assembly ------------------------------------------------------------------
    def build(self) -> ModelDAE:
        self.check()
        self.allocate()
        self.symbols()
        self.kinematics()
        self.forces()
        residual = self.residual_rows()
        self.energy_outputs()
        residual = self.substitute_coordinates(residual)
        x, xdot, z, u, p, t = self.x, self.xdot, self.z, self.u, self.p, self.t
        residual_fn = ca.Function(f"{self.model.name}_residual", [xdot, x, z, u, p, t],
                                  [residual], ["xdot", "x", "z", "u", "p", "t"], ["F"])
        slices, columns, start = {}, [], 0
        for name, value in self.outputs.items():
            value = ca.SX(value)
            columns.append(ca.reshape(value, value.numel(), 1))
            slices[name] = slice(start, start + value.numel())
            start += value.numel()
        outputs_fn = ca.Function(f"{self.model.name}_outputs", [x, u, p, t],
                                 [ca.vertcat(*columns)], ["x", "u", "p", "t"], ["y"])
        symbols = {"xdot": xdot, "x": x, "z": z, "u": u, "p": p, "t": t}
        forces = [ca.SX(v) for v in self.constraint_forces.values()]
        constraint_fn = ca.Function(f"{self.model.name}_constraint_forces",
                                    [xdot, x, z, u, p, t],
                                    [ca.vertcat(ca.SX(0, 1), *forces)],
                                    ["xdot", "x", "z", "u", "p", "t"], ["Q"])
        expressions = {"residual": residual,
                       "outputs": {name: ca.SX(v) for name, v in self.outputs.items()}}
        dae = ModelDAE(self.model.name, residual_fn, outputs_fn, self.projection(), self.states,
                       self.inputs, self.parameters, slices, np.zeros(self.states.size),
                       symbols, expressions, self.readers, self.writers, self.input_bounds,
                       constraint_fn, list(self.constraint_forces),
                       {f"{c.name}.value": c.range for c in self.tree.coordinates
                        if c.is_free and c.range != (-np.inf, np.inf)})
        dae.x0 = self.initial_state(dae)
        return dae

    def substitute_coordinates(self, residual):
        """Replace the coordinate symbols of the kinematics by states, prescribed
        functions of time or locked values, in the residual and all outputs."""
        symbols, values = self.tree.substitution(self)
        if not symbols:
            return residual
        names, forces = list(self.outputs), list(self.constraint_forces)
        expressions = ca.substitute(
            [ca.SX(residual)] + [ca.SX(self.outputs[n]) for n in names]
            + [ca.SX(self.constraint_forces[n]) for n in forces], symbols, values)
        self.outputs = dict(zip(names, expressions[1:1 + len(names)]))
        self.constraint_forces = dict(zip(forces, expressions[1 + len(names):]))
        return expressions[0]

    def projection(self) -> ca.Function:
        x = self.x
        projected = ca.SX(x)
        for (owner, field_name), block in self.states.blocks():
            if field_name == "orientation":
                projected[block] = x[block] / ca.norm_2(x[block])
        return ca.Function(f"{self.model.name}_project", [x], [projected], ["x"], ["x_projected"])

    def initial_state(self, dae) -> np.ndarray:
        x0 = np.zeros(self.states.size)
        for target, block, read in self.readers:
            value = read() if target == "x" else None
            if value is not None:
                x0[block] = value
        springs = [s for s in self.springs if s.internal_states()]
        if springs:
            u0, p0 = dae.read_inputs(), dae.read_parameters()
            values = dae.evaluate_outputs(x0, u0, p0, 0.0)
            for spring in springs:
                for name, value in initial_internal_states(
                        spring, values[f"{spring.name}.length"],
                        self.numeric_materials[id(spring)]).items():
                    x0[self.states.slice(spring.name, name)] = value
        return x0


def is_path(spring) -> bool:
    """True for springs whose length comes from a path (``path_length(kinematics)``)."""
    return callable(getattr(spring, "path_length", None))


def build_dae(model) -> ModelDAE:
    """Turn ``model`` into its :class:`ModelDAE` (see the module docstring)."""
    return _Builder(model).build()


# -- initialization of internal states -------------------------------------------------
def initial_internal_states(spring, l, material=None) -> dict:
    """Initial values of a spring's internal states at length ``l``: the set
    activation (by default the excitation); the muscle length (or the normalized
    tendon force it implies) is the set one, else the zero-velocity equilibrium.
    ``material`` (default the spring's) must have numeric properties."""
    material = spring.material if material is None else material
    excitation = float(spring.get_excitation())
    values = {}
    for name in spring.internal_states():
        if name == "activation":
            values[name] = float(spring.get_activation())
        elif name == "muscle_length":
            values[name] = initial_muscle_length(spring, l, excitation, material)
        elif name == "normalized_tendon_force":
            lm = initial_muscle_length(spring, l, excitation, material)
            values[name] = float(material.tendon_force(l, ca.DM(lm))) / material.max_iso_force
    return values


def initial_muscle_length(spring, l, excitation, material=None) -> float:
    """The spring's set muscle length, else :func:`equilibrium_muscle_length` at
    ``l`` (of ``material``, by default the spring's)."""
    if spring.get_muscle_length() is not None:
        return spring.get_muscle_length()
    return equilibrium_muscle_length(spring.material if material is None else material, l,
                                     excitation)


def equilibrium_muscle_length(material, l, excitation) -> float:
    """The zero-velocity equilibrium muscle length at total length ``l``
    (ArtiSynth's ``computeLmWithConstantVm(l, 0, a)``)."""
    return float(material.compute_lm_with_constant_vm(l, 0.0, excitation))
