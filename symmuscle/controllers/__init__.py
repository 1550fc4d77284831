"""Controllers that run in Python and as generated C with the same results.

* :class:`InverseForce` / :class:`InverseForceController`: the excitation
  giving a desired tension (:mod:`.inverse_force`);
* :class:`TrackingController`: one-step QP tracking of target points
  (:mod:`.tracking`);
* :class:`MPCController`: short-horizon model-predictive tracking solved by
  SQP (:mod:`.mpc`).

Each wraps one code-generable ``casadi.Function`` (``controller.function``);
``symmuscle.codegen.generate(controller.function, directory)`` writes its C.
"""

from .base import ControllerError, ModelController, muscles_of, read_state
from .catalog import CONTROLLERS, make_controller
from .discretization import backward_euler_residual, backward_euler_step
from .inverse_force import InverseForce, InverseForceController
from .models import MODELS, build_compliant_model, build_demo_model, build_model, figure_eight
from .mpc import MPCController
from .tracking import TargetController, TrackingController

__all__ = ["ControllerError", "ModelController", "muscles_of", "read_state",
           "InverseForce", "InverseForceController", "TargetController", "TrackingController",
           "MPCController",
           "backward_euler_step", "backward_euler_residual",
           "CONTROLLERS", "make_controller",
           "MODELS", "build_model", "build_demo_model", "build_compliant_model", "figure_eight"]
