"""The demos: ArtiSynth's tutorial models RigidBodySpring, SimpleMuscle
(manual 4.5.2) and EquilibriumMuscleDemo (manual 4.5.6), and two jointed
models, a double pendulum and the two-segment arm (``symmuscle/data/arm.json``),
built with :mod:`symmuscle.model` and run with :mod:`symmuscle.simulation`.

``build_*`` functions return the model; ``run_*`` functions simulate it and
write CSV and PNG files.  ``python -m symmuscle demo NAME`` runs one
(:data:`DEMOS`).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from .evaluation import Value
from .materials import (LinearAxialMaterial, Millard2012AxialMuscle, Millard2012AxialTendon,
                        SimpleAxialMuscle)
from .model import (AxialSpring, Controller, ExcitationController, FrameMarker, HingeJoint,
                    MechModel, Muscle, Particle, RigidBody, build_model,
                    equilibrium_muscle_length)
from .simulation import OutputProbe, simulate
from .simulation.results import write_csv


# -- RigidBodySpring and SimpleMuscle ---------------------------------------------
def _box_on_a_spring(spring) -> MechModel:
    """Fixed particle p1 at the origin, a 0.5 x 0.3 x 0.3 box (density 20)
    centred at (0.75, 0, 0), ``spring`` from p1 to a marker at box-local (-0.25, 0, 0)."""
    mech = MechModel("mech")
    p1 = Particle("p1", 2, 0, 0, 0)
    box = RigidBody.create_box("box", 0.5, 0.3, 0.3, 20)
    box.set_pose((0.75, 0, 0))
    marker = FrameMarker("mkr", -0.25, 0, 0)
    marker.set_frame(box)
    spring.set_points(p1, marker)
    mech.add_particle(p1)
    mech.add_rigid_body(box)
    mech.add_frame_marker(marker)
    mech.add_axial_spring(spring)
    p1.set_dynamic(False)
    return mech


def build_rigid_body_spring(stiffness: float = 20.0, damping: float = 10.0) -> MechModel:
    """RigidBodySpring: spring "spr", LinearAxialMaterial(20, 10), rest length 0."""
    spring = AxialSpring("spr", 0.0)
    spring.set_material(LinearAxialMaterial(stiffness, damping))
    return _box_on_a_spring(spring)


def build_simple_muscle(excitation: float = 0.0) -> MechModel:
    """SimpleMuscle: muscle "mus", SimpleAxialMuscle(20, 10, 10), rest length 0.

    ``excitation`` is a number or a function of time (then an
    :class:`~symmuscle.model.ExcitationController` sets it every step).
    """
    muscle = Muscle("mus", 0.0)
    muscle.set_material(SimpleAxialMuscle(20, 10, 10))
    mech = _box_on_a_spring(muscle)
    if callable(excitation):
        controller = ExcitationController(muscle, excitation, name="excitation")
        mech.add_controller(controller)
        muscle.set_excitation(controller.value(0.0))
    else:
        muscle.set_excitation(excitation)
    return mech


def ramp_excitation(t: Value, start: float = 1.0, stop: float = 2.0, peak: float = 0.6) -> Value:
    """0 until ``start``, rising linearly to ``peak`` at ``stop``, then held (the
    simple_muscle demo's default).

    The peak stays below 0.88: from there on the muscle's constant part
    (fmax a = 10 a N) outweighs the box (8.82 N) and draws the marker into the
    fixed point, where the force direction is undefined and an implicit step
    has no solution.
    """
    return peak * min(max((t - start) / (stop - start), 0.0), 1.0)


# -- EquilibriumMuscleDemo ------------------------------------------------------------
EQUILIBRIUM_DEMO = {"max_iso_force": 10.0, "opt_fibre_length": 0.5, "tendon_slack_length": 0.5,
                    "opt_pennation_angle": math.radians(20.0), "len0": 0.75, "run_time": 1.5,
                    "speed": 1.0}


def end_point_x(t: Value, len0: float = 0.75, run_time: float = 1.5, speed: float = 1.0) -> Value:
    """The driven end points' x(t): extend at ``speed`` until run_time/2,
    contract until run_time, then hold (CasADi ops: works on floats and symbols)."""
    return ca.if_else(t <= run_time / 2, len0 + speed * t,
                      ca.if_else(t <= run_time, len0 + speed * (run_time - t), len0))


class LengthController(Controller):
    """ArtiSynth's LengthController as a Python controller: sets pr0 and pr1
    to x(t1) with velocity +speed / -speed / 0."""

    def __init__(self, points, len0=0.75, run_time=1.5, speed=1.0):
        self.points, self.len0, self.run_time, self.speed = list(points), len0, run_time, speed
        self.name = "length_controller"

    def apply(self, t0: float, t1: float) -> None:
        """Drive the points to x(t1), with the velocity of the current phase."""
        if t1 <= self.run_time / 2:
            x, v = self.len0 + self.speed * t1, self.speed
        elif t1 <= self.run_time:
            x, v = self.len0 + self.speed * (self.run_time - t1), -self.speed
        else:
            x, v = self.len0, 0.0
        for point in self.points:
            point.set_position((x, 0.0, point.get_position()[2]))
            point.set_velocity((v, 0.0, 0.0))


def _millard(rigid_tendon=False, ignore_force_velocity=False):
    d = EQUILIBRIUM_DEMO
    material = Millard2012AxialMuscle(d["max_iso_force"], d["opt_fibre_length"],
                                      d["tendon_slack_length"], d["opt_pennation_angle"])
    material.ignore_force_velocity = ignore_force_velocity
    if rigid_tendon:
        material.rigid_tendon = True
        material.tendon_slack_length = 0.0
    return material


def build_equilibrium_muscle_demo(ignore_force_velocity: bool = False, excitation: float = 1.0,
                                  controller: str = "prescribed") -> MechModel:
    """EquilibriumMuscleDemo: two Millard muscles driven from 0.75 to 1.5 and back.

    Top: rigid-tendon muscle "mus0" (T = 0) from fixed pl0 to the 1e-5 kg
    particle pc0, then tendon "tendon" (Millard2012AxialTendon(10, 0.5)) to
    driven pr0.  Bottom: compliant muscle "mus1" from fixed pl1 to driven pr1.
    The muscle length starts at its zero-velocity equilibrium, and pc0 there.
    ``controller`` is ``"prescribed"`` (symbolic motion of pr0, pr1) or
    ``"python"`` (:class:`LengthController`, as in ArtiSynth).  Probes
    "muscle/tendon force" and "equilibrium force" record the two forceNorms.
    """
    if controller not in ("prescribed", "python"):
        raise ValueError(f"controller must be 'prescribed' or 'python', got {controller!r}")
    d = EQUILIBRIUM_DEMO
    len0 = d["len0"]
    mech = MechModel("mech")
    mech.set_gravity(0, 0, 0)
    pl0 = mech.add_particle(Particle("pl0", 1.0, 0, 0, 0))
    pl0.set_dynamic(False)
    pc0 = mech.add_particle(Particle("pc0", 1e-5, 0, 0, 0))
    pr0 = mech.add_particle(Particle("pr0", 1.0, len0, 0, 0))
    pr0.set_dynamic(False)
    mus0 = Muscle("mus0")
    mus0.set_material(_millard(rigid_tendon=True, ignore_force_velocity=ignore_force_velocity))
    mech.attach_axial_spring(pl0, pc0, mus0)
    tendon = AxialSpring("tendon")
    tendon.set_material(Millard2012AxialTendon(d["max_iso_force"], d["tendon_slack_length"]))
    mech.attach_axial_spring(pc0, pr0, tendon)

    pl1 = mech.add_particle(Particle("pl1", 1.0, 0, 0, -0.5))
    pl1.set_dynamic(False)
    pr1 = mech.add_particle(Particle("pr1", 1.0, len0, 0, -0.5))
    pr1.set_dynamic(False)
    mus1 = Muscle("mus1")
    mus1.set_material(_millard(ignore_force_velocity=ignore_force_velocity))
    mech.attach_axial_spring(pl1, pr1, mus1)

    mus0.set_excitation(excitation)
    mus1.set_excitation(excitation)
    lm = equilibrium_muscle_length(mus1.material, len0, mus1.get_excitation())
    mus1.set_muscle_length(lm)
    pc0.set_position((lm, 0, 0))

    if controller == "prescribed":
        for point in (pr0, pr1):
            z = float(point.get_position()[2])
            point.set_prescribed_motion(lambda t, z=z: [end_point_x(t, len0), 0, z])
    else:
        mech.add_controller(LengthController([pr0, pr1], len0, d["run_time"], d["speed"]))
    mech.add_output_probe(OutputProbe("muscle/tendon force", "mus0.force_norm", 0, 2))
    mech.add_output_probe(OutputProbe("equilibrium force", "mus1.force_norm", 0, 2))
    return mech


# -- jointed models ------------------------------------------------------------------
def build_double_pendulum(length: float = 1.0, mass: float = 1.0,
                          angles: tuple[float, float] = (2.0, -1.0)) -> MechModel:
    """Two uniform rods (``length``, ``mass``, thin: I = m L^2 / 12 about the
    centre) on hinges about z, gravity -9.81 along y; coordinates
    ``shoulder_theta`` (from hanging straight down) and ``elbow_theta``
    (relative), starting at ``angles`` (rad) at rest."""
    model = MechModel("double_pendulum")
    model.set_gravity(0, -9.81, 0)
    inertia = mass * length ** 2 / 12
    upper = model.add_rigid_body(RigidBody("upper", mass, (inertia, 1e-3 * inertia, inertia)))
    lower = model.add_rigid_body(RigidBody("lower", mass, (inertia, 1e-3 * inertia, inertia)))
    half = (0, length / 2, 0)
    joints = (model.add_joint(HingeJoint("shoulder", None, upper, location_in_child=half)),
              model.add_joint(HingeJoint("elbow", upper, lower,
                                         location_in_parent=(0, -length / 2, 0),
                                         location_in_child=half)))
    for joint, angle in zip(joints, angles):
        joint.coordinates[0].set_default_value(angle)
    return model


#: The arm's muscles (symmuscle/data/arm.json): elbow flexors, then extensors.
ARM_FLEXORS = ("BIClong", "BICshort", "BRA")
ARM_EXTENSORS = ("TRIlong", "TRIlat")
ARM_MUSCLES = ARM_FLEXORS + ARM_EXTENSORS


def arm_excitation(t: Value) -> dict[str, Value]:
    """The arm demo's excitations: co-contraction 0.2 (the arm has no joint-limit
    forces, so the muscles keep the elbow in its range), a flexor pulse at
    0.2-0.6 s, then a triceps pulse at 0.8-1.2 s."""
    flex = 0.2 + 0.1 * (ca.tanh(20 * (t - 0.2)) - ca.tanh(20 * (t - 0.6))) / 2
    extend = 0.2 + 0.15 * (ca.tanh(20 * (t - 0.8)) - ca.tanh(20 * (t - 1.2))) / 2
    return {**{name: flex for name in ARM_FLEXORS}, **{name: extend for name in ARM_EXTENSORS}}


def build_arm(excitations: Callable[[float], Mapping[str, Value]] = arm_excitation,
              lock_shoulder: bool = True) -> MechModel:
    """The packaged arm (:func:`symmuscle.model.build_model`), excited by
    ``excitations(t) -> {muscle: value}`` through an ExcitationController;
    the shoulder is locked at 0 (upper arm hanging) unless ``lock_shoulder`` is off."""
    model = build_model("arm")
    model.coordinate("r_shoulder_elev").set_locked(lock_shoulder)
    for name in ARM_MUSCLES:
        muscle = model.axial_spring(name)
        model.add_controller(ExcitationController(
            muscle, lambda t, n=name: float(excitations(t)[n])))
    return model


# -- runners ------------------------------------------------------------------------
def _out(out_dir, name) -> Path:
    path = Path(out_dir)
    path.mkdir(parents=True, exist_ok=True)
    return path / name


def run_rigid_body_spring(out_dir: str | os.PathLike = "demo_output", t_final: float = 5.0,
                          h: float = 0.01, integrator: str = "backward_euler",
                          damping: float = 10.0, progress: bool = False) -> dict:
    """Simulate RigidBodySpring; write rigid_body_spring.csv and .png."""
    result = simulate(build_rigid_body_spring(damping=damping), t_final, h, integrator,
                      progress=progress)
    names = ["box.position", "spr.force_norm", "mech.energy"]
    csv = result.to_csv(_out(out_dir, "rigid_body_spring.csv"), names)
    png = _out(out_dir, "rigid_body_spring.png")
    result.plot(png, [[name] for name in names],
                title=f"RigidBodySpring ({integrator}, h = {h:g})")
    return {"result": result, "files": [csv, png]}


def run_simple_muscle(out_dir: str | os.PathLike = "demo_output", t_final: float = 5.0,
                      h: float = 0.01, integrator: str = "backward_euler",
                      excitation: float | Callable[[float], Value] = ramp_excitation,
                      progress: bool = False) -> dict:
    """Simulate SimpleMuscle with ``excitation`` (number or function of t) and
    with excitation 0; write simple_muscle.csv and .png comparing the two."""
    results = {}
    for label, value in (("excited", excitation), ("passive", 0.0)):
        results[label] = simulate(build_simple_muscle(value), t_final, h, integrator,
                                  progress=progress)
    t = results["excited"].t
    columns = {f"{label}.{name}": r[name] for label, r in results.items()
               for name in ("mus.excitation", "mus.force_norm", "box.position")}
    csv = write_csv(_out(out_dir, "simple_muscle.csv"), t, columns)
    png = _out(out_dir, "simple_muscle.png")
    _plot_simple_muscle(png, t, results)
    return {"results": results, "files": [csv, png]}


def _plot_simple_muscle(path, t, results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for label, r in results.items():
        axes[0].plot(t, r["mus.excitation"], label=label)
        axes[1].plot(t, r["mus.force_norm"], label=label)
        axes[2].plot(t, r["box.position"][:, 2], label=f"{label} z")
        axes[2].plot(t, r["box.position"][:, 0], "--", label=f"{label} x")
    for ax, ylabel in zip(axes, ("excitation", "muscle force (N)", "box position (m)")):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].set_title("SimpleMuscle: the effect of the excitation")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_equilibrium_muscle(out_dir: str | os.PathLike = "demo_output", t_final: float = 2.0,
                           h: float = 0.01, integrator: str = "backward_euler",
                           controller: str = "prescribed", progress: bool = False,
                           excitation: float = 1.0) -> dict:
    """Simulate EquilibriumMuscleDemo with force-velocity on and off; write
    equilibrium_muscle.csv and the Figure 4.14 equivalent equilibrium_muscle.png.

    ``excitation`` (ArtiSynth's demo: 1) is that of both muscles; at 0 the
    tendons are slack (force 0, muscle length l - T) except while the fibre
    is stretched beyond its optimal length.  Returns the results, the files
    and the largest |muscle/tendon - equilibrium| force difference for each
    setting.
    """
    results, difference = {}, {}
    for label, ignore in (("ignore_fv", True), ("fv", False)):
        mech = build_equilibrium_muscle_demo(ignore_force_velocity=ignore, excitation=excitation,
                                             controller=controller)
        results[label] = simulate(mech, t_final, h, integrator, progress=progress)
        r = results[label]
        difference[label] = float(np.max(np.abs(r["mus0.force_norm"] - r["mus1.force_norm"])))
    t = results["fv"].t
    columns = {f"{label}.{name}": r[name] for label, r in results.items()
               for name in ("mus1.length", "mus0.force_norm", "mus1.force_norm",
                            "mus1.muscle_length", "pc0.position")}
    csv = write_csv(_out(out_dir, "equilibrium_muscle.csv"), t, columns)
    png = _out(out_dir, "equilibrium_muscle.png")
    _plot_equilibrium(png, t, results, integrator, h)
    return {"results": results, "files": [csv, png], "max_difference": difference}


def _plot_equilibrium(path, t, results, integrator, h):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, sharey="row",
                             gridspec_kw={"height_ratios": (3, 2)})
    titles = {"ignore_fv": "ignoreForceVelocity = true", "fv": "ignoreForceVelocity = false"}
    for column, label in enumerate(("ignore_fv", "fv")):
        r = results[label]
        top, bottom = axes[0, column], axes[1, column]
        top.plot(t, r["mus0.force_norm"], label="separate muscle and tendon (top)")
        top.plot(t, r["mus1.force_norm"], "--", label="equilibrium muscle (bottom)")
        top.set_title(titles[label])
        # the two curves coincide to the eye: their difference below
        bottom.plot(t, r["mus0.force_norm"] - r["mus1.force_norm"], color="tab:red")
        bottom.set_xlabel("time t (s)")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
        top.legend(fontsize="small")
    axes[0, 0].set_ylabel("tension (N)")
    axes[1, 0].set_ylabel("difference top - bottom (N)")
    fig.suptitle(f"EquilibriumMuscleDemo ({integrator}, h = {h:g})")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_double_pendulum(out_dir: str | os.PathLike = "demo_output", t_final: float = 5.0,
                        h: float = 0.01, integrator: str = "radau_iia",
                        progress: bool = False) -> dict:
    """Simulate the double pendulum; write double_pendulum.csv and .png (angles and
    the energy, which an undamped pendulum keeps)."""
    result = simulate(build_double_pendulum(), t_final, h, integrator, progress=progress)
    names = ["shoulder_theta.value", "elbow_theta.value", "double_pendulum.energy"]
    csv = result.to_csv(_out(out_dir, "double_pendulum.csv"), names + ["lower.position"])
    png = _out(out_dir, "double_pendulum.png")
    result.plot(png, [names[:2], names[2:]], title=f"Double pendulum ({integrator}, h = {h:g})")
    return {"result": result, "files": [csv, png]}


def run_arm(out_dir: str | os.PathLike = "demo_output", t_final: float = 1.5, h: float = 0.005,
            integrator: str = "radau_iia", progress: bool = False) -> dict:
    """Simulate the arm under :func:`arm_excitation`; write arm.csv and arm.png
    (joint angles, excitations, muscle forces: in N in the CSV, as F/Fo in the
    figure, which compares muscles of different strength; elbow moment arms)."""
    result = simulate(build_arm(), t_final, h, integrator, progress=progress)
    groups = [["r_shoulder_elev.value", "r_elbow_flex.value"],
              [f"{m}.excitation" for m in ARM_MUSCLES],
              [f"{m}.normalized_force" for m in ARM_MUSCLES],
              [f"{m}.moment_arm.r_elbow_flex" for m in ARM_MUSCLES]]
    csv = result.to_csv(_out(out_dir, "arm.csv"), [n for g in groups for n in g]
                        + [f"{m}.force" for m in ARM_MUSCLES])
    png = _out(out_dir, "arm.png")
    result.plot(png, groups, title=f"Arm: elbow flexion, then extension ({integrator}, "
                                   f"h = {h:g})")
    return {"result": result, "files": [csv, png]}


#: name -> (description, runner)
DEMOS = {
    "rigid_body_spring": ("box on a spring falls and sways (RigidBodySpring)",
                          run_rigid_body_spring),
    "simple_muscle": ("box on a SimpleAxialMuscle, with an excitation (SimpleMuscle)",
                      run_simple_muscle),
    "equilibrium_muscle": ("separate muscle/tendon vs equilibrium Millard muscle "
                           "(EquilibriumMuscleDemo, Figure 4.14)", run_equilibrium_muscle),
    "double_pendulum": ("two rods on hinges swing under gravity", run_double_pendulum),
    "arm": ("two-segment arm with five muscles on via points and a wrap cylinder",
            run_arm),
}

__all__ = ["DEMOS", "build_rigid_body_spring", "build_simple_muscle",
           "build_equilibrium_muscle_demo", "LengthController", "end_point_x",
           "ramp_excitation", "run_rigid_body_spring", "run_simple_muscle",
           "run_equilibrium_muscle", "build_double_pendulum", "build_arm", "arm_excitation",
           "run_double_pendulum", "run_arm", "ARM_MUSCLES", "ARM_FLEXORS", "ARM_EXTENSORS"]
