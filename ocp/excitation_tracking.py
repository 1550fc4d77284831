"""Excitation tracking round trip: simulate a model with known excitations,
then recover the excitations from the simulated motion and forces alone.

The model is a mass between two antagonist Millard2012 muscles with
compliant tendons (their muscle lengths are states of the DAE, the
equilibrium residual is a path constraint).  The simulator
(:mod:`symmuscle.simulation`) produces the "measured" data; an
:class:`~ocp.OptimalControlProblem` on the same model's DAE tracks the
mass's position and both tendon forces and finds the excitations.  Both use
the one residual of :meth:`symmuscle.model.MechModel.dae`.

``python -m symmuscle track --out DIR`` runs :func:`run` and writes plots.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from symmuscle.materials import EquilibriumAxialMuscle, Millard2012AxialMuscle
from symmuscle.model import (ExcitationController, MechModel, Muscle, Particle,
                             equilibrium_muscle_length)
from symmuscle.simulation import SimulationResult, simulate

from .problem import OptimalControlProblem
from .solution import Solution
from .transcriptions import Transcription

#: Known excitation histories of the two muscles (smooth, within (0, 1)).
TRUE_EXCITATIONS = {
    "left": lambda t: 0.35 + 0.25 * math.sin(2 * math.pi * t),
    "right": lambda t: 0.35 - 0.25 * math.sin(2 * math.pi * t + 0.6),
}
WIDTH = 0.6            # distance between the two anchors (m)
MASS = 1.0             # the moving mass (kg)


def antagonist_muscle(name: str) -> Muscle:
    """A Millard2012 muscle with a compliant tendon: Fo 100 N, lo 0.1 m, T 0.2 m."""
    muscle = Muscle(name)
    muscle.set_material(Millard2012AxialMuscle(100.0, 0.1, 0.2, 0.0))
    return muscle


def build_model(excitations: Mapping[str, Callable[[float], float]] | None = None
                ) -> MechModel:
    """A 1 kg particle between fixed anchors at x = 0 and x = 0.6, pulled left
    by muscle "left" and right by muscle "right"; no gravity.  With
    ``excitations`` (name -> function of time) controllers drive the muscles."""
    mech = MechModel("antagonists")
    mech.set_gravity(0, 0, 0)
    left_anchor = mech.add_particle(Particle("left_anchor", 1.0, 0.0, 0, 0))
    right_anchor = mech.add_particle(Particle("right_anchor", 1.0, WIDTH, 0, 0))
    left_anchor.set_dynamic(False)
    right_anchor.set_dynamic(False)
    mass = mech.add_particle(Particle("mass", MASS, WIDTH / 2, 0, 0))
    for name, anchor in (("left", left_anchor), ("right", right_anchor)):
        muscle = antagonist_muscle(name)
        mech.attach_axial_spring(anchor, mass, muscle)
        excitation = (excitations or {}).get(name)
        if excitation is not None:
            mech.add_controller(ExcitationController(muscle, excitation, name=f"{name}_input"))
            muscle.set_excitation(excitation(0.0))
        muscle.set_muscle_length(equilibrium_muscle_length(
            muscle.material, WIDTH / 2, muscle.get_excitation()))
    return mech


def measure(t_final: float = 1.0, h: float = 0.0005, noise: float = 0.0,
            seed: int = 0) -> tuple[np.ndarray, dict, SimulationResult]:
    """Simulate with :data:`TRUE_EXCITATIONS` (Radau IIA); returns the sample
    times and the 'measured' mass position and tendon forces, with relative
    Gaussian noise of standard deviation ``noise`` (0.01 = 1 %)."""
    result = simulate(build_model(TRUE_EXCITATIONS), t_final, h, "radau_iia")
    data = {"mass.position.x": result["mass.position"][:, 0],
            "left.force": result["left.force"], "right.force": result["right.force"]}
    return result.t, add_noise(data, noise, seed), result


def add_noise(data: Mapping[str, np.ndarray], noise: float, seed: int = 0) -> dict:
    """``data`` with relative Gaussian noise of standard deviation ``noise``
    (of the position's spread, of each force's magnitude)."""
    rng = np.random.default_rng(seed)
    noisy = {}
    for name, values in data.items():
        scale = np.std(values) if name.startswith("mass") else np.abs(values)
        noisy[name] = values + noise * scale * rng.standard_normal(values.shape)
    return noisy


def recover(times: ArrayLike, data: Mapping[str, ArrayLike], intervals: int = 100,
            transcription: str | Transcription = "hermite_simpson", quiet: bool = True,
            effort_weight: float = 1e-6, scaling: str = "nominal") -> Solution:
    """Find excitations reproducing ``data`` (position and tendon forces);
    returns the solution of the tracking problem.  ``scaling`` goes to
    :meth:`~ocp.OptimalControlProblem.solve`: with the variables divided by
    their nominal values (a position moving a few millimetres, forces of
    tens of newtons) the 1 %-noise data take 33 Ipopt iterations instead of
    526 unscaled, to the same optimum."""
    problem = tracking_problem(times, data, intervals, transcription, effort_weight)
    return problem.solve(quiet=quiet, scaling=scaling)


def tracking_problem(times: ArrayLike, data: Mapping[str, ArrayLike], intervals: int = 100,
                     transcription: str | Transcription = "hermite_simpson",
                     effort_weight: float = 1e-6) -> OptimalControlProblem:
    """The problem :func:`recover` solves; :func:`set_data` gives it other
    data of the same sample times without rebuilding it."""
    model = build_model()
    dae = model.dae()
    problem = OptimalControlProblem(dae, t_final=float(times[-1]), intervals=intervals,
                                    transcription=transcription, t_initial=float(times[0]))
    position_scale = 1.0 / 0.01 ** 2      # a 1 cm error weighs like a 1 N force error
    problem.track("mass.position.x", times, data["mass.position.x"], weight=position_scale)
    for name in ("left", "right"):
        problem.track(f"{name}.force", times, data[f"{name}.force"], weight=1.0)
    problem.minimize_effort(weight=effort_weight)
    for coordinate in ("y", "z"):          # the motion stays on the x axis
        problem.set_initial(f"mass.position.{coordinate}", 0.0)
        problem.set_initial(f"mass.velocity.{coordinate}", 0.0)
    problem.set_initial("mass.velocity.x", 0.0)
    guess_states_from_data(problem, model, times, data)
    return problem


def set_data(problem: OptimalControlProblem, times: ArrayLike,
             data: Mapping[str, ArrayLike]) -> None:
    """New measurements (same sample times) for a :func:`tracking_problem`:
    references and state guesses."""
    problem.set_reference("mass.position.x", data["mass.position.x"])
    for name in ("left", "right"):
        problem.set_reference(f"{name}.force", data[f"{name}.force"])
    guess_states_from_data(problem, build_model(), times, data)
    return problem


def guess_states_from_data(problem: OptimalControlProblem, model: MechModel, times: ArrayLike,
                           data: Mapping[str, ArrayLike]) -> None:
    """Initial guess from the measurements: the position, its finite-difference
    velocity, and each muscle length from its force (inverting the tendon curve)."""
    x = np.asarray(data["mass.position.x"])
    problem.set_guess("mass.position.x", x, times)
    problem.set_guess("mass.velocity.x", np.gradient(x, times), times)
    for name, length in (("left", x), ("right", WIDTH - x)):
        material = model.find(name).material
        problem.set_guess(f"{name}.muscle_length",
                          length - tendon_length_from_force(material, data[f"{name}.force"]),
                          times)


def tendon_length_from_force(material: EquilibriumAxialMuscle, force: ArrayLike) -> np.ndarray:
    """Tendon length carrying ``force`` (numerical inverse of the rising tendon curve)."""
    stretch = np.linspace(1.0, 1.2, 2001)
    curve = material.max_iso_force * np.asarray(material.tendon_force_length(stretch), float)
    return material.tendon_slack_length * np.interp(np.asarray(force), curve, stretch)


def excitation_error(solution: Solution) -> dict[str, float]:
    """RMS error of the recovered excitations against the true ones, per muscle."""
    errors = {}
    for name, truth in TRUE_EXCITATIONS.items():
        t = solution.time_of(f"{name}.excitation")
        recovered = solution[f"{name}.excitation"]
        errors[name] = float(np.sqrt(np.mean((recovered - np.array([truth(x) for x in t])) ** 2)))
    return errors


def run(out_dir: str | os.PathLike = "tracking", noise: float = 0.01, intervals: int = 100,
        quiet: bool = True) -> dict:
    """The whole round trip, noise-free and with ``noise``; writes plots and CSV."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = {}
    for label, level in (("noise_free", 0.0), (f"noise_{noise:g}", noise)):
        times, data, _ = measure(noise=level)
        solution = recover(times, data, intervals=intervals, quiet=quiet)
        errors = excitation_error(solution)
        references = {f"{n}.excitation": (times, [TRUE_EXCITATIONS[n](t) for t in times])
                      for n in TRUE_EXCITATIONS}
        references.update({name: (times, values) for name, values in data.items()})
        png = out / f"excitation_tracking_{label}.png"
        noise_label = "noise-free data" if level == 0 else f"{100 * level:g} % noise"
        solution.plot(png, ["left.excitation", "right.excitation", "mass.position.x",
                            "left.force", "right.force"], references,
                      title=f"Excitations recovered from motion and tendon forces "
                            f"({noise_label})\nRMS excitation error: left {errors['left']:.1e}, "
                            f"right {errors['right']:.1e}")
        solution.to_csv(out / f"excitation_tracking_{label}.csv")
        report[label] = {"rms_error": errors, "iterations": solution.iterations,
                         "wall_time": solution.stats["wall_time"], "plot": str(png)}
    return report
