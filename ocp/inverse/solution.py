"""The solution of a :class:`~ocp.inverse.problem.MuscleRedundancyProblem`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .problem import MuscleRedundancyProblem


class InverseSolution:
    """Values at the Hermite-Simpson points (``time``; ``is_node`` marks the
    mesh nodes), by symmuscle name: ``solution['soleus_r.activation']``,
    ``['soleus_r.normalized_tendon_force']``, ``['soleus_r.tendon_force_rate']``,
    ``['soleus_r.excitation']``, ``['soleus_r.tension']`` (N), the actuator and
    reserve controls (``['reserve_jointset_knee_r_knee_angle_r.control']``)
    and the prescribed ``COORD.value``/``COORD.speed``/``COORD.acceleration``.

    ``objective`` and ``objective_terms`` (``excitation_effort``,
    ``activation_effort``, ``tendon_force_rates``: weighted, as Moco names
    them), ``iterations``, ``status``, ``success``, ``timings`` (build and
    solve wall seconds), ``motion_residual``: the largest violation of the
    equations of motion over all points (N m or N)."""

    def __init__(self, time, is_node, series, objective, objective_terms, iterations, status,
                 success, timings, motion_residual, model, muscles, coordinates):
        self.time, self.is_node, self.series = time, is_node, series
        self.objective, self.objective_terms = objective, objective_terms
        self.iterations, self.status, self.success = iterations, status, success
        self.timings, self.motion_residual = timings, motion_residual
        self._model, self.muscles, self.coordinates = model, muscles, coordinates

    @classmethod
    def from_nlp(cls, problem: MuscleRedundancyProblem, built: dict, w: np.ndarray,
                 objective: float, stats: dict, timings: dict) -> InverseSolution:
        """Unpack the NLP's optimum ``w`` (solver ``stats``)."""
        values = dict(zip(built["variables"], (np.asarray(x) for x in built["unpack"](w))))
        muscles = [m.name for m in problem.muscles]
        mech = built["mechanics"]
        series = {}
        for kind in ("activation", "normalized_tendon_force", "tendon_force_rate",
                     "excitation"):
            for i, name in enumerate(muscles):
                series[f"{name}.{kind}"] = values[kind][i]
        tension = np.asarray(built["tension"](w))
        for i, name in enumerate(muscles):
            series[f"{name}.tension"] = tension[i]
        for i, name in enumerate(built["controls"]):
            series[name] = values["control"][i]
        for i, name in enumerate(problem.coordinates):
            for kind, array in (("value", mech.q), ("speed", mech.qdot),
                                ("acceleration", mech.qddot)):
                series[f"{name}.{kind}"] = array[:, i]
        terms = dict(zip(built["term_names"],
                         (float(t) for t in np.asarray(built["terms"](w)).ravel())))
        residual = np.asarray(built["motion_residual"](w))
        is_node = np.zeros(len(mech.times), dtype=bool)
        is_node[::2] = True
        return cls(time=mech.times, is_node=is_node, series=series, objective=objective,
                   objective_terms=terms, iterations=int(stats.get("iter_count", -1)),
                   status=str(stats.get("return_status", "")),
                   success=bool(stats.get("success", False)), timings=timings,
                   motion_residual=float(np.max(np.abs(residual))) if residual.size else 0.0,
                   model=problem.model, muscles=muscles, coordinates=problem.coordinates)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.series:
            raise KeyError(f"no {name!r} in the solution; names are {list(self.series)}")
        return self.series[name]

    def names(self) -> list:
        """The names :meth:`__getitem__` accepts."""
        return list(self.series)

    def summary(self) -> str:
        """A line: status, iterations, objective and its terms."""
        terms = ", ".join(f"{k} {v:.6g}" for k, v in self.objective_terms.items())
        return f"{self.status}: {self.iterations} iterations, objective {self.objective:.6g} " \
               f"({terms}); largest motion residual {self.motion_residual:.2e}"

    def write_sto(self, path: str | os.PathLike) -> Path:
        """A MocoTrajectory ``.sto`` with OpenSim paths, at all points: the
        coordinates' values and speeds and the muscle states, then the
        excitations and actuator controls."""
        from symmuscle.opensim_io import opensim_paths, write_storage
        from symmuscle.opensim_io.trajectory import _moco_metadata

        states = [f"{c}.{k}" for c in self.coordinates for k in ("value", "speed")] + \
            [f"{m}.{k}" for m in self.muscles for k in ("activation", "normalized_tendon_force")]
        controls = [f"{m}.excitation" for m in self.muscles] + \
            [n for n in self.series if n.endswith(".control")]
        paths = opensim_paths(states + controls, self._model)
        missing = [n for n in states + controls if n not in paths]
        if missing:
            raise ValueError(f"no OpenSim path for {missing}")
        columns = {paths[n]: self.series[n] for n in states + controls}
        metadata = {**_moco_metadata(len(states), len(controls)),
                    "objective": repr(self.objective),
                    "success": "true" if self.success else "false", "status": self.status}
        return write_storage(path, self.time, columns, metadata=metadata)
