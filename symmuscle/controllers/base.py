"""What the model-level controllers share.

A :class:`ModelController` is an ArtiSynth-style controller (``apply(t0, t1)``
at the start of each simulation step) around one code-generable
``casadi.Function`` :attr:`~ModelController.function`.  Each step it reads
the model's state from its components, evaluates the function and sets the
muscles' excitations.  The evaluation goes through
:attr:`~ModelController.evaluator`, by default the CasADi function itself;
:meth:`~ModelController.use` swaps in any callable with the same inputs and
outputs, e.g. the generated C loaded by :mod:`symmuscle.codegen`, so the very
same controller runs in Python or in C.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Callable

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..attributes import CheckedAttributes
from ..model import Controller, MechModel, Muscle

if TYPE_CHECKING:
    from ..dae import ImplicitDAE


class ControllerError(RuntimeError):
    """A controller solve that failed; ``result`` holds what it had (a dict of
    the function's outputs by name) and ``time`` the step's start."""

    def __init__(self, message, time, result):
        super().__init__(message)
        self.time = time
        self.result = result


def muscles_of(model: MechModel) -> list:
    """The model's muscles, in the order of the DAE inputs (excitations)."""
    return [s for s in model.axial_springs() if isinstance(s, Muscle)]


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_positive(name: str, value: float) -> float:
    """``value`` as a float in (0, inf), or ``ValueError`` naming ``name``."""
    if not (_is_real(value) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be in (0, inf), got {value!r}")
    return float(value)


def check_nonnegative(name: str, value: float) -> float:
    """``value`` as a float in [0, inf), or ``ValueError`` naming ``name``."""
    if not (_is_real(value) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be in [0, inf), got {value!r}")
    return float(value)


def check_count(name: str, value: int) -> int:
    """``value`` as an int in [1, inf) (not a bool), or ``ValueError`` naming ``name``."""
    if not (isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))
            and value >= 1):
        raise ValueError(f"{name} must be an integer in [1, inf), got {value!r}")
    return int(value)


def check_finite(name: str, values: ArrayLike) -> np.ndarray:
    """``values`` as a float array without NaN or infinity, or ``ValueError``."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()!r}")
    return array


def read_state(dae: ImplicitDAE, model: MechModel) -> np.ndarray:
    """The model's current state vector, read from its components (the
    simulator writes each step's start state into them before calling the
    controllers)."""
    return dae.read_state()


def _as_array(value) -> np.ndarray:
    """A function output as a NumPy array: columns and scalars 1-D, matrices 2-D."""
    array = np.array(value, dtype=float)
    if array.ndim == 0:
        return array.reshape(1)
    if array.ndim == 2 and array.shape[1] == 1:
        return array[:, 0]
    return array


class ModelController(CheckedAttributes, Controller):
    """Base of the model-level controllers (see the module documentation).

    Subclasses build :attr:`function` (inputs starting with the state ``x``
    and the time ``t``, first output the excitations) and define
    :meth:`inputs` and optionally :meth:`record` and :meth:`check`.
    ``h`` is the step the controller plans with; :meth:`apply` raises
    ``ValueError`` when the simulator's step differs or the state, the times
    or the targets are not finite.  The subclasses' functions return NaN in
    every output for an input with NaN (also as generated C).
    """

    def __init__(self, model, h, name):
        self.model = model
        self.name = name
        self.h = check_positive("h", h)
        self.dae = model.dae()
        self.muscles = muscles_of(model)
        if not self.muscles:
            raise ValueError(f"model {model.name!r} has no muscles to control")
        self.muscle_names = [m.name for m in self.muscles]
        self.parameters = self.dae.read_parameters()
        self.function = None
        self.evaluator = None
        self.history = []

    # -- evaluation ------------------------------------------------------------
    def use(self, evaluator: Callable | None = None) -> ModelController:
        """Evaluate through ``evaluator`` (a callable with :attr:`function`'s
        inputs and outputs, e.g. ``GeneratedCode.load()[function.name()]``);
        ``None`` goes back to the CasADi function.  Returns ``self``."""
        self.evaluator = self.function if evaluator is None else evaluator
        return self

    def evaluate(self, *inputs: ArrayLike | ca.DM) -> list:
        """The outputs of :attr:`evaluator` at ``inputs`` as NumPy arrays: vectors
        (and scalars) 1-D, matrices 2-D."""
        outputs = self.evaluator(*inputs)
        if not isinstance(outputs, (tuple, list)):
            outputs = [outputs]
        return [_as_array(v) for v in outputs]

    def output_dict(self, outputs: list) -> dict:
        """The outputs by the names of :attr:`function`'s outputs."""
        return dict(zip(self.function.name_out(), outputs))

    # -- the controller protocol -------------------------------------------------
    def state(self) -> np.ndarray:
        """The model's current state vector (:func:`read_state`)."""
        return read_state(self.dae, self.model)

    def inputs(self, x: np.ndarray, t0: float, t1: float) -> list:
        """The inputs of :attr:`function` for the step [t0, t1] from state x."""
        raise NotImplementedError

    def example_inputs(self, t: float = 0.0) -> list:
        """The inputs of :attr:`function` at the model's current state at time t."""
        return self.inputs(self.state(), t, t + self.h)

    def record(self, t1: float, outputs: list) -> dict:
        """Extra values to keep in :attr:`history` (besides t and excitations)."""
        return {}

    def check(self, t0: float, outputs: list) -> None:
        """Raise :class:`ControllerError` when the solve failed (default: never)."""

    def apply(self, t0: float, t1: float) -> np.ndarray:
        """Set the muscles' excitations for the step [t0, t1]; returns them."""
        check_finite("t0 and t1", [t0, t1])
        step = t1 - t0
        if abs(step - self.h) > 1e-9 * self.h:
            raise ValueError(f"{type(self).__name__} plans with h = {self.h!r}; the simulator "
                             f"step t1 - t0 must equal it, got {step!r}")
        x = check_finite(f"{type(self).__name__}: the model state at t0 = {t0!r}", self.state())
        outputs = self.evaluate(*self.inputs(x, t0, t1))
        self.check(t0, outputs)
        excitations = outputs[0]
        for muscle, value in zip(self.muscles, excitations):
            muscle.set_excitation(float(value))
        entry = {"t": t1, "excitation": excitations.copy()}
        entry.update(self.record(t1, outputs))
        self.history.append(entry)
        return excitations
