"""Fixed-step implicit simulation of a model's DAE residual.

``simulate(model, t_final, h=0.01, integrator="backward_euler")`` returns a
:class:`SimulationResult` (NumPy arrays, CSV export, PNG plots).  Integrators:
``"backward_euler"`` and ``"radau_iia"`` (:mod:`symmuscle.simulation.integrators`).
"""

from .integrators import INTEGRATORS, Stepper, radau_iia_tableau
from .results import OutputProbe, SimulationResult, read_csv, write_csv
from .simulate import SimulationError, Simulator, simulate

__all__ = ["simulate", "Simulator", "SimulationError", "SimulationResult", "OutputProbe",
           "Stepper", "INTEGRATORS", "radau_iia_tableau", "read_csv", "write_csv"]
