"""Tree-shaped jointed bodies in generalized coordinates, as inverse dynamics.

The residual of a joint's speeds is ``ID(q, u, udot) - Q``: the generalized
force the motion needs minus the applied one, so neither a simulation step nor
a collocation point forms or inverts a mass matrix.  It is the recursive
Newton-Euler algorithm with both sweeps done by algorithmic differentiation
of the forward kinematics:

* forward sweep: each body's world pose composed from its parent's and its
  joint's transform (one pass over the tree, in topological order); world
  velocities ``v, omega`` and accelerations are forward-mode directional
  derivatives (``casadi.jtimes``) of the poses along ``qdot(q, u)`` and
  ``udot`` - one pass over the same expression graph;
* backward sweep: with ``V`` the stacked body velocities (linear in the
  speeds ``u``) and ``W`` each body's Newton-Euler wrench
  ``(m a - f, I alpha + omega x I omega - tau)``, the generalized forces are
  ``(dV/du)^T W``, one reverse-mode product (``casadi.jtimes(..., True)``):
  each joint gets ``S_j^T`` times the wrench transmitted through it.

Both sweeps cost one pass over the tree, so the residual grows linearly with
the number of bodies (``benchmarks/bench_multibody.py`` measures it).  Forces
of paths (lengths ``l(q)``) enter by virtual power: ``ldot`` is also a
directional derivative and is linear in ``u``, so a tension ``T`` adds
``T d(ldot)/du`` to the same reverse-mode product.  The reaction of a jointed
child on a free (unjointed) parent body, and path forces on particles and free
bodies, come from that product too.

The kinematics are written with one symbol per coordinate (value, speed,
acceleration); at the end each symbol is replaced by its state, its
prescribed function of time, or its locked value.  The dependent coordinate
of a :class:`~symmuscle.model.coordinates.CoordinateCoupler` has no symbols:
its value, speed and acceleration are expressions of the independent
coordinate's symbols, so the body velocities are functions of the
independent speeds only and ``(dV/du)^T W`` puts the generalized force of the
dependent direction on the independent coordinate.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

from ..evaluation import Symbolic

if TYPE_CHECKING:
    from .coordinates import Coordinate
    from .residual import _Builder


class TreeDynamics:
    """The jointed part of a model (used by the residual builder).

    ``joints`` in any order; they must form a forest (each body the child of
    at most one joint, no cycles), else ``ValueError``.  With ``reactions``
    each joint also gets a virtual relative motion in all six directions
    (zero in the model), whose generalized forces are the joint's reaction
    wrench.
    """

    def __init__(self, model, joints, reactions=False):
        self.model, self.reactions = model, bool(reactions)
        self.joints = self._topological(joints)
        self.children = {id(j.child) for j in self.joints}
        self.coordinates = [c for j in self.joints for c in j.coordinates]
        self.couplers = self._check_couplers(model.coordinate_couplers())

    def _check_couplers(self, couplers):
        """``{id(dependent): coupler}`` after checking each coupler against the tree."""
        known = {id(c) for c in self.coordinates}
        for coupler in couplers:
            for coordinate in (coupler.dependent, coupler.independent):
                if id(coordinate) not in known:
                    raise ValueError(f"CoordinateCoupler {coupler.name!r}: coordinate "
                                     f"{coordinate.name!r} belongs to no joint of model "
                                     f"{self.model.name!r}")
            if coupler.dependent.locked or coupler.dependent.has_prescribed_motion():
                raise ValueError(f"CoordinateCoupler {coupler.name!r}: the dependent coordinate "
                                 f"{coupler.dependent.name!r} is locked or prescribed; unlock it "
                                 "or remove the coupler")
        return {id(coupler.dependent): coupler for coupler in couplers}

    def is_dependent(self, coordinate: Coordinate) -> bool:
        """True for the dependent coordinate of a coupler (it has no symbols)."""
        return id(coordinate) in self.couplers

    def _topological(self, joints):
        bodies = {id(b) for b in self.model.rigid_bodies()}
        by_child = {}
        for joint in joints:
            kind = type(joint).__name__
            if id(joint.child) not in bodies:
                raise ValueError(f"{kind} {joint.name!r}: child {joint.child.name!r} is not a "
                                 f"rigid body of model {self.model.name!r}")
            if joint.parent is not None and id(joint.parent) not in bodies:
                raise ValueError(f"{kind} {joint.name!r}: parent {joint.parent.name!r} is not a "
                                 f"rigid body of model {self.model.name!r}")
            if not joint.child.is_dynamic():
                raise ValueError(f"{kind} {joint.name!r}: child {joint.child.name!r} must be "
                                 "dynamic (set_dynamic(True)); a fixed body needs no joint")
            if id(joint.child) in by_child:
                raise ValueError(
                    f"body {joint.child.name!r} is the child of two joints "
                    f"({by_child[id(joint.child)].name!r} and {joint.name!r}): closed kinematic "
                    "loops are not supported; models must be trees")
            by_child[id(joint.child)] = joint
        ordered, placed, pending = [], set(), list(joints)
        while pending:
            ready = [j for j in pending if j.parent is None or id(j.parent) not in by_child
                     or id(j.parent) in placed]
            if not ready:
                names = [j.name for j in pending]
                raise ValueError(f"joints {names} form a closed kinematic loop (a cycle of "
                                 "parents); models must be trees")
            for joint in ready:
                ordered.append(joint)
                placed.add(id(joint.child))
                pending.remove(joint)
        return ordered

    # -- states ----------------------------------------------------------------------
    def allocate(self, builder: _Builder) -> None:
        """State blocks: ``c.value``, ``c.speed`` of each free coordinate, and
        ``JOINT.orientation``, ``JOINT.angular_velocity`` of quaternion joints."""
        for joint in self.joints:
            for c in joint.coordinates:
                if c.is_free and not self.is_dependent(c):
                    builder.add_state(c, "value", 1, c.get_value,
                                      lambda v, c=c: c.set_value(float(v[0])))
                    builder.add_state(c, "speed", 1, c.get_speed,
                                      lambda v, c=c: c.set_speed(float(v[0])))
            if joint.HAS_QUATERNION:
                builder.add_state(joint, "orientation", 4, joint.get_orientation,
                                  joint.set_orientation)
                builder.add_state(joint, "angular_velocity", 3, joint.get_angular_velocity,
                                  joint.set_angular_velocity)

    def symbols(self) -> None:
        """One symbol per coordinate value, speed and acceleration (and a
        4-vector / 3-vector for a quaternion and its angular velocity)."""
        self.q, self.qdot, self.u, self.udot = [], [], [], []
        self.joint_values, self._index = {}, {}
        for joint in self.joints:
            values = []
            for c in joint.coordinates:
                if self.is_dependent(c):
                    values.append(None)         # filled below, from the independent symbols
                    continue
                self._index[id(c)] = len(self.q)
                values.append(ca.SX.sym(f"{c.name}_q"))
                speed = ca.SX.sym(f"{c.name}_u")
                self.q.append(values[-1])
                self.qdot.append(speed)
                self.u.append(speed)
                self.udot.append(ca.SX.sym(f"{c.name}_udot"))
            quaternion = None
            if joint.HAS_QUATERNION:
                self._index[id(joint)] = len(self.q)
                quaternion = ca.SX.sym(f"{joint.name}_quaternion", 4)
                omega = ca.SX.sym(f"{joint.name}_omega", 3)
                self.q.append(quaternion)
                self.qdot.append(joint.quaternion_rate(quaternion, omega))
                self.u.append(omega)
                self.udot.append(ca.SX.sym(f"{joint.name}_omegadot", 3))
            displacement = None
            if self.reactions:
                # a virtual relative motion of M in all six directions (rotation, then
                # translation, in M): zero in the model, its generalized forces are the
                # reaction wrench the joint transmits
                self._index[("reaction", id(joint))] = len(self.q)
                displacement = ca.SX.sym(f"{joint.name}_virtual_displacement", 6)
                twist = ca.SX.sym(f"{joint.name}_virtual_twist", 6)
                self.q.append(displacement)
                self.qdot.append(twist)
                self.u.append(twist)
                self.udot.append(ca.SX.sym(f"{joint.name}_virtual_twist_rate", 6))
            self.joint_values[id(joint)] = (values, quaternion, displacement)
        self._dependent = {key: coupler.motion(*self.coordinate_symbols(coupler.independent))
                           for key, coupler in self.couplers.items()}
        for joint in self.joints:
            values = self.joint_values[id(joint)][0]
            for k, c in enumerate(joint.coordinates):
                if self.is_dependent(c):
                    values[k] = self._dependent[id(c)][0]
        self.q_vector = ca.vertcat(ca.SX(0, 1), *self.q)
        self.u_vector = ca.vertcat(ca.SX(0, 1), *self.u)
        self.qdot_vector = ca.vertcat(ca.SX(0, 1), *self.qdot)
        self.udot_vector = ca.vertcat(ca.SX(0, 1), *self.udot)

    def coordinate_value(self, coordinate: Coordinate) -> Symbolic:
        """The symbol of a coordinate's value (replaced at the end, see
        :meth:`substitution`); for a coupled dependent coordinate, its expression."""
        if self.is_dependent(coordinate):
            return self._dependent[id(coordinate)][0]
        try:
            return self.q[self._index[id(coordinate)]]
        except KeyError:
            raise ValueError(f"coordinate {getattr(coordinate, 'name', coordinate)!r} belongs "
                             "to no joint of the model") from None

    # -- time derivatives ------------------------------------------------------------
    def set_rates(self, x: Symbolic, position_rates: Symbolic, acceleration_rates: Symbolic,
                  p: Symbolic, parameter_rates: Symbolic, t: Symbolic) -> None:
        """The rates used by :meth:`velocity` and :meth:`acceleration`: of the
        model's states (kinematic rates of the positions; for accelerations also
        ``xdot`` of the velocities) and of its parameters (set point velocities)."""
        self.x, self.p, self.t = x, p, t
        self._position_rates, self._acceleration_rates = position_rates, acceleration_rates
        self._parameter_rates = parameter_rates

    def velocity(self, expression: Symbolic) -> Symbolic:
        """d/dt of an expression of positions (q, x, p, t): a function of (q, u, x, p, t)."""
        return ca.jtimes(expression, ca.vertcat(self.q_vector, self.x, self.p, self.t),
                         ca.vertcat(self.qdot_vector, self._position_rates,
                                    self._parameter_rates, 1))

    def acceleration(self, expression: Symbolic) -> Symbolic:
        """d/dt of an expression of (q, u, x, p, t), with ``udot`` and ``xdot``."""
        return ca.jtimes(expression,
                         ca.vertcat(self.q_vector, self.u_vector, self.x, self.p, self.t),
                         ca.vertcat(self.qdot_vector, self.udot_vector,
                                    self._acceleration_rates, self._parameter_rates, 1))

    # -- forward sweep -----------------------------------------------------------------
    def kinematics(self, pose: dict) -> None:
        """Fill ``pose[id(child)] = (p, R, v, omega_world)`` for every jointed
        body; ``pose`` already holds the free and fixed bodies."""
        self.world = {}
        for joint in self.joints:
            if joint.parent is None:
                p_parent, R_parent = ca.SX.zeros(3), ca.SX.eye(3)
            else:
                p_parent, R_parent = pose[id(joint.parent)][:2]
            values, quaternion, displacement = self.joint_values[id(joint)]
            p_FM, R_FM = joint.transform(values, quaternion)
            if displacement is not None:
                # the virtual displacement, to first order (it is zero)
                p_FM = p_FM + ca.mtimes(R_FM, displacement[3:])
                R_FM = R_FM + ca.mtimes(R_FM, ca.skew(displacement[:3]))
            R_F = ca.mtimes(R_parent, ca.DM(joint.rotation_in_parent))
            p_F = p_parent + ca.mtimes(R_parent, ca.DM(joint.location_in_parent))
            R = ca.mtimes(ca.mtimes(R_F, R_FM), ca.DM(joint.rotation_in_child.T))
            p = p_F + ca.mtimes(R_F, p_FM) - ca.mtimes(R, ca.DM(joint.location_in_child))
            self.world[id(joint.child)] = (p, R)
            pose[id(joint.child)] = (p, R, None, None)
        # velocities of all jointed bodies in one forward-mode pass
        stacked = ca.vertcat(*[ca.vertcat(p, ca.reshape(R, 9, 1))
                               for p, R in self.world.values()])
        rates = self.velocity(stacked)
        for k, joint in enumerate(self.joints):
            p, R = self.world[id(joint.child)]
            block = rates[12 * k:12 * (k + 1)]
            v, Rdot = block[:3], ca.reshape(block[3:], 3, 3)
            W = ca.mtimes(Rdot, R.T)            # skew(omega_world)
            omega = 0.5 * ca.vertcat(W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1])
            pose[id(joint.child)] = (p, R, v, omega)

    # -- backward sweep ----------------------------------------------------------------
    def generalized_forces(self, pose: dict, force: dict, torque: dict, path_powers: list
                           ) -> tuple[Symbolic, Symbolic]:
        """``(dV/du)^T W`` and the same product's components on the model's
        states (see the module docstring).

        ``force``/``torque``: applied world force and torque (about the centre
        of mass) of every jointed body; ``path_powers``: ``(ldot, T)`` pairs of
        path forces.  Returns ``(per_speed, on_states)``: the generalized
        forces of the joint speeds (one SX column, order of :attr:`u`) and the
        gradient with respect to the state vector ``x`` (path and reaction
        forces on particles and free bodies, to be subtracted from their
        applied forces).
        """
        velocities, wrenches = [], []
        for joint in self.joints:
            velocities += list(pose[id(joint.child)][2:])
        # accelerations of all bodies in one forward-mode pass (per-body passes would
        # each walk the whole chain above the body: quadratic in the number of bodies)
        accelerations = self.acceleration(ca.vertcat(*velocities)) if velocities else None
        for k, joint in enumerate(self.joints):
            body = joint.child
            p, R, v, omega = pose[id(body)]
            a, alpha = accelerations[6 * k:6 * k + 3], accelerations[6 * k + 3:6 * k + 6]
            inertia = ca.mtimes(ca.mtimes(R, ca.DM(body.inertia)), R.T)
            wrenches += [body.mass * a - force[id(body)],
                         ca.mtimes(inertia, alpha) + ca.cross(omega, ca.mtimes(inertia, omega))
                         - torque[id(body)]]
        for ldot, tension in path_powers:
            velocities.append(ldot)
            wrenches.append(tension)
        if not velocities:
            return ca.SX.zeros(self.u_vector.numel()), ca.SX.zeros(self.x.numel())
        gradient = ca.jtimes(ca.vertcat(*velocities), ca.vertcat(self.u_vector, self.x),
                             ca.vertcat(*wrenches), True)
        n = self.u_vector.numel()
        return gradient[:n], gradient[n:]

    def kinetic_energy(self, pose: dict) -> Symbolic:
        """The kinetic energy of the jointed bodies at their poses and velocities."""
        total = 0
        for joint in self.joints:
            body = joint.child
            p, R, v, omega = pose[id(body)]
            omega_body = ca.mtimes(R.T, omega)
            total += body.kinetic_energy(v, omega_body)
        return total

    # -- substitution of the coordinate symbols ----------------------------------------
    def substitution(self, builder: _Builder) -> tuple[list, list]:
        """``(symbols, values)``: each coordinate symbol and its state, its
        prescribed function of time, or its locked value."""
        symbols, values = [], []
        for joint in self.joints:
            for c in joint.coordinates:
                if self.is_dependent(c):
                    continue
                q, u, udot = self.coordinate_symbols(c)
                if c.is_free:
                    value, speed = builder.state(c, "value"), builder.state(c, "speed")
                    acceleration = builder.state(c, "speed", rate=True)
                elif c.locked:
                    value, speed, acceleration = ca.SX(c.get_value()), ca.SX(0), ca.SX(0)
                else:
                    value, speed, acceleration = c.prescribed_motion(builder.t)
                symbols += [q, u, udot]
                values += [value, speed, acceleration]
            if joint.HAS_QUATERNION:
                k = self._quaternion_index(joint)
                symbols += [self.q[k], self.u[k], self.udot[k]]
                values += [builder.state(joint, "orientation"),
                           builder.state(joint, "angular_velocity"),
                           builder.state(joint, "angular_velocity", rate=True)]
            if self.reactions:
                k = self._index[("reaction", id(joint))]
                symbols += [self.q[k], self.u[k], self.udot[k]]
                values += [ca.SX.zeros(6)] * 3
        return symbols, values

    def coordinate_symbols(self, coordinate: Coordinate) -> tuple[Symbolic, Symbolic, Symbolic]:
        """The (value, speed, acceleration) symbols of a coordinate (expressions
        of the independent coordinate's for a coupled dependent one)."""
        if self.is_dependent(coordinate):
            return self._dependent[id(coordinate)]
        k = self._index[id(coordinate)]
        return self.q[k], self.u[k], self.udot[k]

    def _quaternion_index(self, joint):
        return self._index[id(joint)]

    def speed_slices(self) -> list[tuple]:
        """``(joint, kind, coordinate, slice into u_vector)`` per speed block;
        ``kind`` is ``"coordinate"`` (``coordinate`` its Coordinate),
        ``"quaternion"`` (the angular velocity of a quaternion joint) or
        ``"reaction"`` (with ``reactions``: the virtual twist, whose generalized
        forces are the reaction: torque about the origin of M, then force, both
        in M)."""
        out, start = [], 0
        for joint in self.joints:
            for c in (c for c in joint.coordinates if not self.is_dependent(c)):
                out.append((joint, "coordinate", c, slice(start, start + 1)))
                start += 1
            if joint.HAS_QUATERNION:
                out.append((joint, "quaternion", None, slice(start, start + 3)))
                start += 3
            if self.reactions:
                out.append((joint, "reaction", None, slice(start, start + 6)))
                start += 6
        return out

