"""What each kind of model component contributes to the model DAE: one protocol.

The residual builder (:mod:`symmuscle.model.residual`) knows no component
kind; it calls the hooks of :class:`ComponentGroup` on every group, in the
order of :func:`component_groups` (which is also the order of the state
vector and of the residual rows):

1. ``check(b)``: reject bad input with a clear error;
2. ``allocate(b)``: declare state, input and parameter blocks
   (``b.add_state``, ``b.add_input``, ``b.add_parameter``);
3. ``rates(b, positions, accelerations, parameter_rates)``: fill in the time
   derivatives of the group's position-level states and parameters (for the
   forward-mode derivatives of kinematic expressions);
4. ``kinematics(b)``: poses of bodies (``b.pose``) and points (``b.point``) and
   their outputs;
5. ``forces(b)``: forces of force components (on bodies and points, or as
   virtual power ``b.path_powers``), their outputs and implicit rows;
6. ``loads(b)``: body loads such as gravity, after all forces;
7. ``reactions(b, on_states)``: the generalized forces of the virtual-power
   product on the group's own velocity states (paths on particles and free
   bodies, jointed children on free parents);
8. ``rows(b)``: the residual rows of the group's state blocks, in order;
9. ``energy(b)``: ``(kinetic, potential)`` contributions;
10. ``initial_state(b, dae, x0)``: initial values no component stores.

A new kind of component is a new group; no hook switches on names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .actuators import CoordinateActuator, PointToPointActuator
from .axial_spring import Muscle
from .paths import moment_arms
from .rigid_body import quaternion_rate, rotation_matrix

if TYPE_CHECKING:
    from ..materials.base import AxialMaterial
    from .axial_spring import AxialSpring
    from .mech_model import MechModel
    from .multibody import TreeDynamics
    from ..dae import ImplicitDAE
    from .residual import _Builder as Builder

#: 5-point Gauss-Legendre nodes and weights on [0, 1] (elastic potential by quadrature).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(5)
_GL_NODES, _GL_WEIGHTS = (_GL_NODES + 1) / 2, _GL_WEIGHTS / 2


def is_path(spring: object) -> bool:
    """True for springs whose length comes from a path (``path_length(kinematics)``)."""
    return callable(getattr(spring, "path_length", None))


class ComponentGroup:
    """The protocol (see the module docstring); every hook does nothing by default."""

    def check(self, b: Builder) -> None:
        """Reject bad input with a clear error."""

    def allocate(self, b: Builder) -> None:
        """Declare the group's state, input and parameter blocks."""

    def rates(self, b: Builder, positions: ca.SX, accelerations: ca.SX,
              parameter_rates: ca.SX) -> None:
        """Fill in the time derivatives of the group's position-level states and
        parameters (entries of the state- and parameter-sized vectors)."""

    def kinematics(self, b: Builder) -> None:
        """Poses of bodies (``b.pose``) and points (``b.point``), and their outputs."""

    def forces(self, b: Builder) -> None:
        """Forces of force components, their outputs and implicit rows."""

    def loads(self, b: Builder) -> None:
        """Body loads such as gravity, after all forces."""

    def reactions(self, b: Builder, on_states: ca.SX) -> None:
        """The virtual-power product's generalized forces on the group's own
        velocity states."""

    def rows(self, b: Builder) -> list:
        """The residual rows of the group's state blocks, in order."""
        return []

    def energy(self, b: Builder) -> tuple:
        """``(kinetic, potential)`` contributions."""
        return 0, 0

    def initial_state(self, b: Builder, dae: ImplicitDAE, x0: np.ndarray) -> None:
        """Initial values no component stores, written into ``x0``."""


class Particles(ComponentGroup):
    """Point masses: ``position``/``velocity`` states when dynamic, parameters when
    fixed or moved by a Python controller, functions of time when prescribed."""

    def __init__(self, particles):
        self.particles = particles
        self.dynamic = [p for p in particles if p.is_dynamic()]

    def check(self, b: Builder) -> None:
        for particle in self.dynamic:
            if particle.mass <= 0:
                raise ValueError(f"dynamic particle {particle.name!r} needs mass in (0, inf), "
                                 f"got {particle.mass!r}")

    def allocate(self, b: Builder) -> None:
        for particle in self.particles:
            if particle.is_dynamic():
                b.add_state(particle, "position", 3, particle.get_position,
                            particle.set_position)
                b.add_state(particle, "velocity", 3, particle.get_velocity,
                            particle.set_velocity)
            elif not particle.has_prescribed_motion():
                b.add_parameter(particle, "position", 3, particle.get_position)
                b.add_parameter(particle, "velocity", 3, particle.get_velocity)

    def rates(self, b: Builder, positions: ca.SX, accelerations: ca.SX,
              parameter_rates: ca.SX) -> None:
        for particle in self.particles:
            if particle.is_dynamic():
                velocity = b.states.slice(particle.name, "velocity")
                positions[b.states.slice(particle.name, "position")] = b.x[velocity]
                accelerations[velocity] = b.xdot[velocity]
            elif not particle.has_prescribed_motion():
                parameter_rates[b.parameters.slice(particle.name, "position")] = \
                    b.parameter(particle, "velocity")

    def kinematics(self, b: Builder) -> None:
        for particle in self.particles:
            if particle.is_dynamic():
                kin = (b.state(particle, "position"), b.state(particle, "velocity"))
            elif particle.has_prescribed_motion():
                kin = particle.prescribed_motion(b.t)
            else:
                kin = (b.parameter(particle, "position"), b.parameter(particle, "velocity"))
            b.point[id(particle)] = kin
            b.add_outputs(particle, position=kin[0], velocity=kin[1])

    def loads(self, b: Builder) -> None:
        for particle in self.particles:
            b.force[id(particle)] += particle.mass * b.gravity

    def reactions(self, b: Builder, on_states: ca.SX) -> None:
        for particle in self.dynamic:
            b.force[id(particle)] -= on_states[b.states.slice(particle.name, "velocity")]

    def rows(self, b: Builder) -> list:
        rows = []
        for particle in self.dynamic:
            rows += [b.state(particle, "position", True) - b.state(particle, "velocity"),
                     particle.mass * b.state(particle, "velocity", True)
                     - b.force[id(particle)]]
        return rows

    def energy(self, b: Builder) -> tuple:
        kinetic, potential = 0, 0
        for particle in self.dynamic:
            v = b.state(particle, "velocity")
            kinetic += 0.5 * particle.mass * ca.dot(v, v)
            potential -= particle.mass * ca.dot(b.gravity, b.state(particle, "position"))
        return kinetic, potential


class FreeBodies(ComponentGroup):
    """Rigid bodies on no joint: Newton-Euler states when dynamic (angular velocity
    in the body frame), their world pose and velocities as parameters when not."""

    FIELDS = ("position", "orientation", "velocity", "angular_velocity")

    def __init__(self, bodies):
        self.bodies = bodies
        self.dynamic = [body for body in bodies if body.is_dynamic()]

    def allocate(self, b: Builder) -> None:
        for body in self.bodies:
            if body.is_dynamic():
                b.add_state(body, "position", 3, body.get_position, body.set_position)
                b.add_state(body, "orientation", 4, body.get_orientation, body.set_orientation)
                b.add_state(body, "velocity", 3, body.get_velocity, body.set_velocity)
                b.add_state(body, "angular_velocity", 3,
                            lambda body=body: body.get_rotation().T @ body.get_angular_velocity(),
                            lambda w, body=body: body.set_angular_velocity(
                                body.get_rotation() @ w))
            else:
                for name, getter in zip(self.FIELDS, (body.get_position, body.get_orientation,
                                                      body.get_velocity,
                                                      body.get_angular_velocity)):
                    b.add_parameter(body, name, 4 if name == "orientation" else 3, getter)

    def rates(self, b: Builder, positions: ca.SX, accelerations: ca.SX,
              parameter_rates: ca.SX) -> None:
        for body in self.bodies:
            if body.is_dynamic():
                q, w = b.state(body, "orientation"), b.state(body, "angular_velocity")
                positions[b.states.slice(body.name, "position")] = b.state(body, "velocity")
                positions[b.states.slice(body.name, "orientation")] = quaternion_rate(q, w)
                for name in ("velocity", "angular_velocity"):
                    block = b.states.slice(body.name, name)
                    accelerations[block] = b.xdot[block]
            else:
                parameter_rates[b.parameters.slice(body.name, "position")] = \
                    b.parameter(body, "velocity")

    def kinematics(self, b: Builder) -> None:
        for body in self.bodies:
            source = b.state if body.is_dynamic() else b.parameter
            p, q, v = (source(body, f) for f in ("position", "orientation", "velocity"))
            R = rotation_matrix(q)
            w = source(body, "angular_velocity")  # body frame in a state, world in a parameter
            w_world = ca.mtimes(R, w) if body.is_dynamic() else w
            b.pose[id(body)] = (p, R, v, w_world)
            b.add_outputs(body, position=p, orientation=q, velocity=v, angular_velocity=w_world)

    def loads(self, b: Builder) -> None:
        for body in self.bodies:
            b.force[id(body)] += body.mass * b.gravity

    def reactions(self, b: Builder, on_states: ca.SX) -> None:
        for body in self.dynamic:
            R = b.pose[id(body)][1]
            b.force[id(body)] -= on_states[b.states.slice(body.name, "velocity")]
            b.torque[id(body)] -= ca.mtimes(
                R, on_states[b.states.slice(body.name, "angular_velocity")])

    def rows(self, b: Builder) -> list:
        return [body.newton_euler_residual(tuple(b.state(body, f, True) for f in self.FIELDS),
                                           tuple(b.state(body, f) for f in self.FIELDS),
                                           b.force[id(body)], b.torque[id(body)])
                for body in self.dynamic]

    def energy(self, b: Builder) -> tuple:
        kinetic, potential = 0, 0
        for body in self.dynamic:
            kinetic += body.kinetic_energy(b.state(body, "velocity"),
                                           b.state(body, "angular_velocity"))
            potential -= body.mass * ca.dot(b.gravity, b.state(body, "position"))
        return kinetic, potential


class Joints(ComponentGroup):
    """The jointed bodies (:class:`~symmuscle.model.multibody.TreeDynamics`):
    coordinate states, poses composed along the tree, inverse-dynamics rows."""

    def __init__(self, tree):
        self.tree = tree

    def allocate(self, b: Builder) -> None:
        self.tree.allocate(b)

    def kinematics(self, b: Builder) -> None:
        self.tree.kinematics(b.pose)
        for joint in self.tree.joints:
            p, R, v, w_world = b.pose[id(joint.child)]
            b.add_outputs(joint.child, position=p, rotation=ca.reshape(R.T, 9, 1),
                          velocity=v, angular_velocity=w_world)
        for c in self.tree.coordinates:
            q, u, _ = self.tree.coordinate_symbols(c)
            b.add_outputs(c, value=q, speed=u)
        for joint in (j for j in self.tree.joints if j.HAS_QUATERNION):
            b.add_outputs(joint, orientation=b.state(joint, "orientation"),
                          angular_velocity=b.state(joint, "angular_velocity"))

    def loads(self, b: Builder) -> None:
        for joint in self.tree.joints:
            b.force[id(joint.child)] += joint.child.mass * b.gravity

    def rows(self, b: Builder) -> list:
        """Per free coordinate ``qdot - u`` and its inverse-dynamics row; per
        quaternion joint the quaternion kinematics and three rows."""
        rows = []
        for joint, kind, coordinate, block in self.tree.speed_slices():
            if kind == "quaternion":
                q, w = b.state(joint, "orientation"), b.state(joint, "angular_velocity")
                rows += [b.state(joint, "orientation", True) - quaternion_rate(q, w),
                         b.speed_rows[block]]
            elif kind == "coordinate" and coordinate.is_free:
                rows += [b.state(coordinate, "value", True) - b.state(coordinate, "speed"),
                         b.speed_rows[block]]
        return rows

    def energy(self, b: Builder) -> tuple:
        potential = 0
        for joint in self.tree.joints:
            potential -= joint.child.mass * ca.dot(b.gravity, b.pose[id(joint.child)][0])
        return self.tree.kinetic_energy(b.pose), potential


class Markers(ComponentGroup):
    """Points fixed in rigid bodies (free or jointed)."""

    def __init__(self, markers, bodies):
        self.markers, self.bodies = markers, {id(body) for body in bodies}

    def check(self, b: Builder) -> None:
        for marker in self.markers:
            frame = marker.get_frame()
            if frame is None or id(frame) not in self.bodies:
                raise ValueError(f"frame marker {marker.name!r} must be attached to a rigid body "
                                 f"of model {b.model.name!r}")

    def kinematics(self, b: Builder) -> None:
        for marker in self.markers:
            p, R, v, w_world = b.pose[id(marker.get_frame())]
            arm = ca.mtimes(R, ca.DM(marker.get_location()))
            b.point[id(marker)] = (p + arm, v + ca.cross(w_world, arm))
            b.add_outputs(marker, position=b.point[id(marker)][0],
                          velocity=b.point[id(marker)][1])


class Springs(ComponentGroup):
    """Axial springs and muscles between two points, or along a path (a
    ``path_length``); their internal states (activation, muscle length or
    normalized tendon force) and excitation inputs."""

    def __init__(self, springs, points):
        self.springs, self.points = springs, points
        self.state_rows = {}

    def check(self, b: Builder) -> None:
        for spring in self.springs:
            ends = (spring.get_first_point(), spring.get_second_point())
            if not is_path(spring) and any(p is None or id(p) not in self.points for p in ends):
                raise ValueError(f"spring {spring.name!r}: both end points must be particles or "
                                 f"frame markers added to model {b.model.name!r}")
            b.numeric_materials[id(spring)] = b.numeric_material(spring)

    def allocate(self, b: Builder) -> None:
        for spring in self.springs:
            bounds = spring.internal_state_bounds()
            for name in spring.internal_states():
                read, write = _internal_state_access(spring, name)
                b.add_state(spring, name, 1, read, write, bounds.get(name))
            if isinstance(spring, Muscle):
                b.add_input(spring, "excitation", lambda s=spring: float(s.get_excitation()),
                            (0.0, 1.0))

    def forces(self, b: Builder) -> None:
        for spring in self.springs:
            self.spring_forces(b, spring)

    def spring_forces(self, b: Builder, spring: AxialSpring) -> None:
        """One spring's tension, its outputs, its force on the model and the
        rows of its internal states."""
        if is_path(spring):
            l = ca.SX(spring.path_length(b))
            ldot = b.tree.velocity(l)
        else:
            p0, p1 = spring.get_first_point(), spring.get_second_point()
            (x0, v0), (x1, v1) = b.point[id(p0)], b.point[id(p1)]
            d = x1 - x0
            l = ca.norm_2(d)
            positive = l > 0
            direction = ca.if_else(positive, d / ca.if_else(positive, l, 1), ca.SX.zeros(3))
            ldot = ca.dot(direction, v1 - v0)
        excitation = b.input(spring, "excitation") if isinstance(spring, Muscle) else 0
        names = spring.internal_states()
        states = {name: b.state(spring, name) for name in names}
        rates = {name: b.state(spring, name, rate=True) for name in names}
        tension, rows = spring.tension(l, ldot, excitation, states, rates)
        self.state_rows[id(spring)] = rows
        b.add_outputs(spring, **states)
        if "normalized_tendon_force" in states:
            b.add_outputs(spring, muscle_length=spring.material.muscle_length_from_tendon_force(
                l, states["normalized_tendon_force"]))
        if spring.material_state() is None:
            b.elastic_energy += _elastic_potential(spring, l, excitation, b.property_vector)
        if is_path(spring):
            b.path_powers.append((ldot, tension))
        else:
            tension = ca.if_else(positive, tension, 0)
            b.apply_force(p0, tension * direction)
            b.apply_force(p1, -tension * direction)
        b.add_outputs(spring, length=l, length_rate=ldot, force=tension,
                      force_norm=ca.fabs(tension) / spring.force_scaling())
        if is_path(spring) or b.tree.coordinates:
            b.add_outputs(spring, lengthening_speed=ldot)
            coordinates = [c for c in b.tree.coordinates if not b.tree.is_dependent(c)]
            if coordinates:
                q = ca.vertcat(*[b.tree.coordinate_value(c) for c in coordinates])
                arms = moment_arms(l, q)           # one derivative for every coordinate
                columns = arms.sparsity().colind()
                for k, c in enumerate(coordinates):
                    if columns[k + 1] > columns[k]:             # l depends on q_k
                        b.outputs[f"{spring.name}.moment_arm.{c.name}"] = arms[:, k]
        if isinstance(spring, Muscle):
            b.add_outputs(spring, excitation=excitation)
            if spring.max_iso_force() is not None:
                b.add_outputs(spring, normalized_force=tension / spring.max_iso_force())

    def rows(self, b: Builder) -> list:
        return [row for spring in self.springs for row in self.state_rows[id(spring)]]

    def initial_state(self, b: Builder, dae: ImplicitDAE, x0: np.ndarray) -> None:
        springs = [s for s in self.springs if s.internal_states()]
        if not springs:
            return
        values = dae.evaluate_outputs(x0, dae.read_inputs(), dae.read_parameters(), 0.0)
        for spring in springs:
            for name, value in initial_internal_states(
                    spring, values[f"{spring.name}.length"],
                    b.numeric_materials[id(spring)]).items():
                x0[b.states.slice(spring.name, name)] = value


def _internal_state_access(spring, name):
    """(read, write) of a spring's internal state in its component; states no
    component stores read ``None`` (then the initial value is computed)."""
    access = {"muscle_length": (spring.get_muscle_length,
                                lambda v: spring.set_muscle_length(float(v[0]))),
              "activation": (spring.get_activation,
                             lambda v: spring.set_activation(float(v[0])))}
    return access.get(name, (lambda: None, lambda v: None))


def _elastic_potential(spring, l, excitation, properties):
    """Integral of F(s, 0) ds from the rest length to l (5-point Gauss-Legendre:
    exact for polynomial laws up to degree 9); ``properties`` are the material
    property symbols (extra inputs of the law)."""
    l0 = spring.rest_length
    s, a = ca.SX.sym("s"), ca.SX.sym("a")
    law = ca.Function("elastic", [s, a, properties], [spring.material.force(s, 0, l0, a)])
    total = 0
    for node, weight in zip(_GL_NODES, _GL_WEIGHTS):
        total += float(weight) * law(l0 + float(node) * (l - l0), excitation, properties)
    return total * (l - l0)


# -- initialization of internal states -------------------------------------------------
def initial_internal_states(spring: AxialSpring, l: float,
                            material: AxialMaterial | None = None) -> dict:
    """Initial values of a spring's internal states at length ``l``: the set
    activation (by default the excitation); the muscle length (or the normalized
    tendon force it implies) is the set one, else the zero-velocity equilibrium
    at the initial activation (the excitation without activation dynamics), the
    activation the force is made with.  ``material`` (default the spring's)
    must have numeric properties."""
    material = spring.material if material is None else material
    states = spring.internal_states()
    activation = float(spring.get_activation() if "activation" in states
                       else spring.get_excitation())
    values = {}
    for name in states:
        if name == "activation":
            values[name] = activation
        elif name == "muscle_length":
            values[name] = initial_muscle_length(spring, l, activation, material)
        elif name == "normalized_tendon_force":
            lm = initial_muscle_length(spring, l, activation, material)
            values[name] = float(material.tendon_force(l, ca.DM(lm))) / material.max_iso_force
    return values


def initial_muscle_length(spring: AxialSpring, l: float, activation: float,
                          material: AxialMaterial | None = None) -> float:
    """The spring's set muscle length, else :func:`equilibrium_muscle_length` at
    ``l`` and ``activation`` (of ``material``, by default the spring's)."""
    if spring.get_muscle_length() is not None:
        return spring.get_muscle_length()
    return equilibrium_muscle_length(spring.material if material is None else material, l,
                                     activation)


def equilibrium_muscle_length(material: AxialMaterial, l: float, activation: float) -> float:
    """The zero-velocity equilibrium muscle length at total length ``l`` and
    ``activation`` (ArtiSynth's ``computeLmWithConstantVm(l, 0, a)``)."""
    return float(material.compute_lm_with_constant_vm(l, 0.0, activation))


class Actuators(ComponentGroup):
    """Ideal actuators with a control input each (:mod:`symmuscle.model.actuators`)."""

    def __init__(self, actuators, points):
        self.actuators, self.points = actuators, points

    def check(self, b: Builder) -> None:
        for actuator in self.actuators:
            ends = actuator.points if isinstance(actuator, PointToPointActuator) else ()
            if any(id(p) not in self.points for p in ends):
                raise ValueError(f"actuator {actuator.name!r}: both points must be particles or "
                                 f"frame markers added to model {b.model.name!r}")
            if isinstance(actuator, CoordinateActuator) and \
                    actuator.coordinate not in b.tree.coordinates:
                raise ValueError(f"actuator {actuator.name!r}: coordinate "
                                 f"{actuator.coordinate.name!r} belongs to no joint of model "
                                 f"{b.model.name!r}")

    def allocate(self, b: Builder) -> None:
        for actuator in self.actuators:
            b.add_input(actuator, "control", actuator.get_control, actuator.control_bounds)

    def forces(self, b: Builder) -> None:
        for actuator in self.actuators:
            control = b.input(actuator, "control")
            force = actuator.force(control)
            b.add_outputs(actuator, control=control, force=force)
            if isinstance(actuator, CoordinateActuator):
                _, speed, _ = b.tree.coordinate_symbols(actuator.coordinate)
                b.path_powers.append((speed, -force))
                continue
            (x0, _), (x1, _) = (b.point[id(p)] for p in actuator.points)
            length = actuator.length(x0, x1)
            b.path_powers.append((b.tree.velocity(length), force))
            b.add_outputs(actuator, length=length)


class CoordinateForces(ComponentGroup):
    """Forces on one coordinate each (:mod:`symmuscle.model.coordinate_forces`), by
    virtual power; their potential joins the elastic energy."""

    def __init__(self, effectors):
        self.effectors = effectors

    def check(self, b: Builder) -> None:
        for effector in self.effectors:
            if effector.coordinate not in b.tree.coordinates:
                raise ValueError(f"force {effector.name!r}: coordinate "
                                 f"{effector.coordinate.name!r} belongs to no joint of model "
                                 f"{b.model.name!r}")

    def forces(self, b: Builder) -> None:
        for effector in self.effectors:
            value, speed, _ = b.tree.coordinate_symbols(effector.coordinate)
            force = effector.generalized_force(value, speed)
            b.path_powers.append((speed, -force))
            b.elastic_energy += effector.potential_energy(value)
            b.add_outputs(effector, force=force)


def component_groups(model: MechModel, tree: TreeDynamics) -> list:
    """The groups of ``model`` in state order."""
    points = {id(p) for p in model.particles()} | {id(m) for m in model.frame_markers()}
    from .external_forces import ExternalForces

    free = [body for body in model.rigid_bodies() if id(body) not in tree.children]
    return [Particles(model.particles()), FreeBodies(free), Joints(tree),
            Markers(model.frame_markers(), model.rigid_bodies()),
            Springs(model.axial_springs(), points), Actuators(model.actuators(), points),
            CoordinateForces(model.force_effectors()), ExternalForces(model.external_forces())]
