"""Ready-made controllers for the demo models (the ``codegen`` command, the
examples and the benchmark): :func:`make_controller`."""

from __future__ import annotations

import math

import numpy as np

from ..model import MechModel
from .base import ModelController

from .inverse_force import InverseForceController
from .models import build_model, figure_eight
from .mpc import MPCController
from .tracking import TrackingController

CONTROLLERS = {"inverse": InverseForceController, "tracking": TrackingController,
               "mpc": MPCController}


def line_target(t: float, centre: float = 0.3, amplitude: float = 0.02,
                period: float = 1.0) -> np.ndarray:
    """A sine along x around ``centre`` (the compliant model's target)."""
    return np.array([centre + amplitude * math.sin(2 * math.pi * t / period), 0.0, 0.0])


def default_targets(model_name: str) -> dict:
    """The target trajectories of the demo models' particle "mass"."""
    return {"mass": figure_eight if model_name == "demo" else line_target}


def default_forces(model: MechModel) -> dict:
    """Desired tensions for the inverse controller: 5 N + 2 N sin(2 pi t) for
    the first muscle, 5 N for the others."""
    names = [s.name for s in model.axial_springs()]
    forces = {name: 5.0 for name in names}
    forces[names[0]] = lambda t: 5.0 + 2.0 * math.sin(2 * math.pi * t)
    return forces


def make_controller(kind: str, model: str | MechModel = "demo", h: float = 0.01,
                    **options: object) -> ModelController:
    """A controller of ``kind`` (``"inverse"``, ``"tracking"``, ``"mpc"``) for
    ``model`` (a name of :data:`~symmuscle.controllers.models.MODELS` or a
    MechModel), with the default targets or forces; ``options`` go to the
    controller's constructor.  The controller is not added to the model."""
    if kind not in CONTROLLERS:
        raise ValueError(f"kind must be one of {sorted(CONTROLLERS)}, got {kind!r}")
    mech = build_model(model) if isinstance(model, str) else model
    if kind == "inverse":
        return InverseForceController(mech, options.pop("forces", default_forces(mech)), h,
                                      **options)
    targets = options.pop("targets", default_targets(mech.name))
    return CONTROLLERS[kind](mech, targets, h, **options)
