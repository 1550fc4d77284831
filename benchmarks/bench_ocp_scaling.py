"""How the optimal-control solve time grows with the mesh and the number of muscles.

The model: a 1 kg particle at the centre of ``n`` Millard2012 muscles with
compliant tendons (muscle-length states) and fibre damping 0.1 (OpenSim's
default, which keeps the equilibrium regular at zero activation), anchored
around it in the x-y plane at equal angles, and a linear spring (200 N/m) to
a point at -x (so that even one muscle has an antagonist); no gravity.  The problem: track a small circle of the
particle (1 cm radius, 1 s) with a small effort term, Hermite-Simpson.
``star_model(n, muscle="degroote")`` (used by ``bench_ocp_many_muscles.py``)
builds the same star of DeGrooteFregly2016 muscles with De Groote's
normalized tendon-force states instead, ``muscle="millard_ft"`` the Millard2012
star with those tendon-force states.

Sweeps: mesh intervals 25-400 with 2 muscles, and 1-32 muscles on 50
intervals.  Each point is the median of ``--repeat`` solves (build + solve
wall time); the growth exponent is the slope of log(time) against
log(size), fitted by least squares, for the whole solve and per Ipopt
iteration (iteration counts vary from problem to problem).

Variants (measured for the README's table): ``--guess midrange`` starts
the excitations at 0.5 instead of the model's 0.2 (at which the initial
muscle lengths are in equilibrium), ``--hessian limited-memory`` uses
Ipopt's L-BFGS instead of the exact Hessian.

Usage: ``python benchmarks/bench_ocp_scaling.py [--repeat 3] [--quick]
[--meshes 25 50] [--muscles 1 2 4]``; writes
``benchmarks/results/ocp_scaling.json``.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

from common import write_json
from ocp import OptimalControlProblem
from symmuscle.materials import (DeGrooteFregly2016AxialMuscle, LinearAxialMaterial,
                                 Millard2012AxialMuscle)
from symmuscle.model import AxialSpring, MechModel, Muscle, Particle

RADIUS = 0.3          # anchor distance from the centre (m)


#: The star's muscle materials by name: the material class and the settings
#: that differ from its defaults.  Millard2012 with its muscle-length state
#: (``millard``) or De Groote's implicit normalized-tendon-force state
#: (``millard_ft``; ``millard_ft_plain``: the plain tendon curve, 0 below
#: slack, instead of the model DAE's slack regularization); DeGrooteFregly2016
#: with that tendon-force state (``degroote``), with the muscle-length state
#: (``degroote_lm``), or with its tendon curve clipped at 0 below slack as
#: ArtiSynth's tendons are (``degroote_clip``; ``degroote_lm_clip`` with the
#: muscle-length state and the model DAE's slack regularization).
STAR_MUSCLES = {
    "millard": (Millard2012AxialMuscle, {}),
    "millard_ft": (Millard2012AxialMuscle, {"tendon_force_state": True}),
    "millard_ft_plain": (Millard2012AxialMuscle, {"tendon_force_state": True,
                                                  "slack_transition_strain": 0.0}),
    "degroote": (DeGrooteFregly2016AxialMuscle, {"tendon_force_state": True}),
    "degroote_lm": (DeGrooteFregly2016AxialMuscle, {}),
    "degroote_clip": (DeGrooteFregly2016AxialMuscle, {"tendon_force_state": True,
                                                      "clip_negative_tendon_force": True}),
    "degroote_lm_clip": (DeGrooteFregly2016AxialMuscle, {"clip_negative_tendon_force": True}),
}
MUSCLES = tuple(STAR_MUSCLES)


def star_material(muscle: str = "millard"):
    """One muscle of the star (:data:`STAR_MUSCLES`): Fo 100 N, optimal fibre
    0.1 m, tendon slack 0.2 m, no pennation, fibre damping 0.1."""
    if muscle not in STAR_MUSCLES:
        raise ValueError(f"muscle must be one of {MUSCLES}, got {muscle!r}")
    kind, settings = STAR_MUSCLES[muscle]
    material = kind(100.0, 0.1, 0.2, 0.0)
    material.set_properties(**settings)
    material.fibre_damping = 0.1        # regularizes the equilibrium at low activation
    return material


def star_model(muscles: int, muscle: str = "millard") -> MechModel:
    """A particle at the origin pulled by ``muscles`` radial muscles of
    ``muscle`` (:data:`MUSCLES`)."""
    mech = MechModel("star")
    mech.set_gravity(0, 0, 0)
    mass = mech.add_particle(Particle("mass", 1.0, 0, 0, 0))
    holder = mech.add_particle(Particle("holder", 1.0, -RADIUS, 0, 0))
    holder.set_dynamic(False)
    spring = AxialSpring("holder_spring", rest_length=RADIUS)
    spring.set_material(LinearAxialMaterial(200.0, 2.0))   # an antagonist for one muscle
    mech.attach_axial_spring(holder, mass, spring)
    for i in range(muscles):
        angle = 2 * math.pi * i / muscles
        anchor = mech.add_particle(Particle(f"anchor{i}", 1.0, RADIUS * math.cos(angle),
                                            RADIUS * math.sin(angle), 0))
        anchor.set_dynamic(False)
        component = Muscle(f"m{i}")
        component.set_material(star_material(muscle))
        component.set_excitation(EXCITATION)
        mech.attach_axial_spring(anchor, mass, component)
    return mech


EXCITATION = 0.2      # the model's excitation: its muscle lengths are in equilibrium there


def circle_problem(muscles: int, intervals: int, guess="model",
                   muscle: str = "millard") -> OptimalControlProblem:
    """The tracking problem; ``guess='model'`` starts the excitations at the
    model's 0.2, consistent with the initial muscle states (equilibrium at
    that excitation), ``'midrange'`` at 0.5."""
    dae = star_model(muscles, muscle).dae()
    problem = OptimalControlProblem(dae, t_final=1.0, intervals=intervals)
    if guess == "model":
        for i in range(muscles):
            problem.set_guess(f"m{i}.excitation", EXCITATION)
    t = np.linspace(0, 1, 201)
    problem.track("mass.position.x", t, 0.01 * np.sin(2 * np.pi * t), weight=1e4)
    problem.track("mass.position.y", t, 0.01 * (1 - np.cos(2 * np.pi * t)), weight=1e4)
    problem.minimize_effort(weight=1e-3)
    for coordinate in "xyz":
        problem.set_initial(f"mass.position.{coordinate}", 0.0)
        problem.set_initial(f"mass.velocity.{coordinate}", 0.0)
    return problem


def timed_solve(muscles, intervals, repeat, guess="model", hessian="exact"):
    times, iterations = [], None
    options = {"ipopt": {"hessian_approximation": hessian}} if hessian != "exact" else None
    for _ in range(repeat):
        start = time.perf_counter()
        solution = circle_problem(muscles, intervals, guess).solve(quiet=True, tolerance=1e-6,
                                                                   options=options)
        times.append(time.perf_counter() - start)
        iterations = solution.iterations
    return {"muscles": muscles, "intervals": intervals, "guess": guess, "hessian": hessian,
            "median_s": statistics.median(times),
            "times_s": times, "iterations": iterations,
            "build_s": solution.stats["build_time"], "status": solution.stats["return_status"]}


def growth_exponent(sizes, times):
    if len(sizes) < 2:
        return float("nan")
    slope, _ = np.polyfit(np.log(sizes), np.log(times), 1)
    return float(slope)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="smaller sweeps (for a smoke run)")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results",
                                                      "ocp_scaling.json"))
    parser.add_argument("--meshes", type=int, nargs="*", help="interval counts (2 muscles)")
    parser.add_argument("--muscles", type=int, nargs="*", help="muscle counts (50 intervals)")
    parser.add_argument("--guess", choices=["model", "midrange"], default="model",
                        help="initial excitation guess (default: the model's, consistent)")
    parser.add_argument("--hessian", choices=["exact", "limited-memory"], default="exact")
    args = parser.parse_args()
    meshes = args.meshes or ([25, 50, 100] if args.quick else [25, 50, 100, 200, 400])
    counts = args.muscles or ([1, 2, 4] if args.quick else [1, 2, 4, 8, 16, 32])
    mesh_rows, muscle_rows = [], []
    for n in meshes:
        mesh_rows.append(timed_solve(2, n, args.repeat, args.guess, args.hessian))
        print(f"2 muscles, {n:4d} intervals: {mesh_rows[-1]['median_s']:8.3f} s "
              f"({mesh_rows[-1]['iterations']} iterations, {mesh_rows[-1]['status']})", flush=True)
    for m in counts:
        muscle_rows.append(timed_solve(m, 50, args.repeat, args.guess, args.hessian))
        print(f"{m:2d} muscles,   50 intervals: {muscle_rows[-1]['median_s']:8.3f} s "
              f"({muscle_rows[-1]['iterations']} iterations, {muscle_rows[-1]['status']})",
              flush=True)
    result = {
        "mesh_sweep": mesh_rows, "muscle_sweep": muscle_rows, "repeat": args.repeat,
        "guess": args.guess, "hessian": args.hessian, "load_average": os.getloadavg(),
        "mesh_growth_exponent": growth_exponent(meshes, [r["median_s"] for r in mesh_rows]),
        "muscle_growth_exponent": growth_exponent(counts, [r["median_s"] for r in muscle_rows]),
        "mesh_growth_exponent_per_iteration": growth_exponent(
            meshes, [r["median_s"] / r["iterations"] for r in mesh_rows]),
        "muscle_growth_exponent_per_iteration": growth_exponent(
            counts, [r["median_s"] / r["iterations"] for r in muscle_rows]),
    }
    print(f"growth exponents: time ~ intervals^{result['mesh_growth_exponent']:.2f}, "
          f"time ~ muscles^{result['muscle_growth_exponent']:.2f}; per Ipopt iteration: "
          f"intervals^{result['mesh_growth_exponent_per_iteration']:.2f}, "
          f"muscles^{result['muscle_growth_exponent_per_iteration']:.2f}")
    write_json(args.out, result)


if __name__ == "__main__":
    main()
