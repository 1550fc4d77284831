"""Mechanical components and the model residual.

``MechModel`` holds particles, rigid bodies, joints with named coordinates,
frame markers, axial springs, multi-point springs and muscles, actuators,
tabulated external loads (:mod:`symmuscle.model.external_forces`) and
controllers; ``MechModel.dae()`` turns it into one implicit DAE residual, a
:class:`symmuscle.dae.ImplicitDAE`
(:mod:`symmuscle.model.residual`; jointed bodies: :mod:`symmuscle.model.multibody`).
"""

from .actuators import CoordinateActuator, PointToPointActuator
from .axial_spring import AxialSpring, Muscle
from .coordinate_forces import CoordinateLimitForce
from .coordinates import Coordinate, CoordinateCoupler
from .external_forces import BodyFrame, ExternalForce
from .joints import (CustomJoint, FreeJoint, HingeJoint, Joint, PlanarJoint, SliderJoint,
                     SolidJoint, SphericalJoint, TransformAxis, UniversalJoint, opensim_joint)
from .controllers import Controller, ExcitationController
from .mech_model import MechModel
from .path_functions import (Constant, LinearFunction, MultiplierFunction, NaturalCubicSpline,
                             PiecewiseLinearFunction, PolynomialFunction, SimmSpline)
from .paths import (ConditionalPathPoint, MovingPathPoint, MultiPointMuscle, MultiPointSpring,
                    PathPoint, moment_arms)
from .points import FrameMarker, Particle, Point
from .residual import build_dae, equilibrium_muscle_length
from .rigid_body import RigidBody, quaternion_from_rotation, rotation_matrix
from .wrapping_ellipsoid import RigidEllipsoid
from .wrapping import RigidCylinder, RigidSphere
from .description import build_model  # noqa: E402  (needs the classes above)

__all__ = [
    "AxialSpring", "Muscle", "MechModel", "Point", "Particle", "FrameMarker", "RigidBody",
    "Controller", "ExcitationController", "build_dae",
    "equilibrium_muscle_length",
    "rotation_matrix", "quaternion_from_rotation",
    "MultiPointSpring", "MultiPointMuscle", "PathPoint", "ConditionalPathPoint",
    "MovingPathPoint", "moment_arms", "Constant", "LinearFunction", "PolynomialFunction",
    "SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction", "MultiplierFunction",
    "RigidEllipsoid",
    "RigidCylinder", "RigidSphere",
    "Coordinate", "CoordinateCoupler", "Joint", "HingeJoint", "SliderJoint", "UniversalJoint", "PlanarJoint",
    "SphericalJoint", "FreeJoint", "SolidJoint", "CustomJoint", "TransformAxis", "opensim_joint", "CoordinateActuator", "PointToPointActuator",
    "CoordinateLimitForce", "build_model", "ExternalForce", "BodyFrame",
]
