"""Controllers: Python objects whose ``apply(t0, t1)`` runs at the start of every
simulation step, before the state advances (ArtiSynth's ``ControllerBase``).

A controller may move non-dynamic points (``set_position`` / ``set_velocity``,
to their values at ``t1``) or set muscle excitations.  Motions known in closed
form are better given symbolically with ``Particle.set_prescribed_motion``:
then the step needs no Python at all.
"""

from __future__ import annotations


class Controller:
    """Base class: override :meth:`apply`."""

    name = None

    def apply(self, t0: float, t1: float) -> None:
        """Set the model's inputs for the step from ``t0`` to ``t1``."""
        raise NotImplementedError


class ExcitationController(Controller):
    """Sets ``muscle``'s excitation to ``excitation(t1)`` each step.

    ``excitation`` is a number or a function of time returning a number (it
    may be written with CasADi operations; it is called with a float).  The
    value is clamped to [0, 1] by ``Muscle.set_excitation``.
    """

    def __init__(self, muscle, excitation, name=None):
        if not hasattr(muscle, "set_excitation"):
            raise ValueError(f"ExcitationController needs a Muscle, got {type(muscle).__name__}")
        self.muscle = muscle
        self.excitation = excitation
        self.name = name

    def value(self, t: float) -> float:
        """The excitation at time ``t``."""
        value = self.excitation(t) if callable(self.excitation) else self.excitation
        return float(value)

    def apply(self, t0: float, t1: float) -> None:
        """Set the muscle's excitation to its value at ``t1``."""
        self.muscle.set_excitation(self.value(t1))
