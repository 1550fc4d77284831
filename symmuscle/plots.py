"""Figures for people: the curve figures (the equivalents of the ArtiSynth
manual's Figures 4.5, 4.6 and 4.9-4.12, drawn from the same laws the materials
use), and comparison figures that show two nearly coinciding curves together
and their difference in a second panel."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import materials
from .curves import millard2012, thelen2003

if TYPE_CHECKING:
    from .verification import Comparison


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _panel(ax, x, curves, xlabel: str, ylabel: str, title: str) -> None:
    for y, color, label in curves:
        ax.plot(x, y, color=color, label=label, linewidth=2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.axhline(0, color="black", linewidth=0.5)
    if any(label for _, _, label in curves):
        ax.legend()


def _figure(path, title: str, left, right):
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    _panel(axes[0], *left)
    _panel(axes[1], *right)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def peck_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.5: PeckAxialMuscle with fmax 1, pfrac 1, tr 0, lopt 1, lmax 2, a = 1."""
    m = materials.PeckAxialMuscle.create(1.0, 1.0, 2.0, 0.0, 1.0)
    l = np.linspace(0.0, 3.0, 601)
    total = m.compute_f(l, 0.0, 0.0, 1.0)
    passive = m.compute_f(l, 0.0, 0.0, 0.0)
    return _figure(
        path, "PeckAxialMuscle (manual Figure 4.5)",
        (l, [(total - passive, "red", "active"), (passive, "green", "passive")],
         "length l (m)", "force (N)", "active and passive force"),
        (l, [(total, "blue", "active + passive")], "length l (m)", "force (N)",
         "total force, a = 1"))


def blemker_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.6: BlemkerAxialMuscle with lopt 1, lmax 1.4, P1 0.05, P2 6.6, fmax 1."""
    m = materials.BlemkerAxialMuscle(1.4, 1.0, 1.0, 0.05, 6.6)
    l = np.linspace(0.0, 2.0, 801)
    total = m.compute_f(l, 0.0, 0.0, 1.0)
    passive = m.compute_f(l, 0.0, 0.0, 0.0)
    return _figure(
        path, "BlemkerAxialMuscle (manual Figure 4.6)",
        (l, [(total - passive, "red", "fL"), (passive, "green", "fP")],
         "normalized length l/lo (-)", "normalized force (F/fmax)", "active and passive curves"),
        (l, [(total, "blue", "total")], "normalized length l/lo (-)", "force (N)",
         "total force, fmax = 1 N, a = 1"))


def millard_length_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.9: Millard2012 active and passive force-length curves."""
    ln = np.linspace(0.0, 2.0, 801)
    return _figure(
        path, "Millard2012 force-length curves (manual Figure 4.9)",
        (ln, [(millard2012.active_force_length(ln), "red", "")],
         "normalized fibre length l/lo (-)", "fL (-)", "active force-length"),
        (ln, [(millard2012.passive_force_length(ln), "green", "")],
         "normalized fibre length l/lo (-)", "fP (F/Fo)", "passive force-length"))


def millard_velocity_tendon_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.10: Millard2012 force-velocity and tendon force-length curves."""
    vn = np.linspace(-1.2, 1.2, 801)
    ltn = np.linspace(0.9, 1.1, 801)
    return _figure(
        path, "Millard2012 force-velocity and tendon curves (manual Figure 4.10)",
        (vn, [(millard2012.force_velocity(vn), "magenta", "")],
         "normalized fibre velocity v/(lo Vmax) (-)", "fV (-)", "force-velocity"),
        (ltn, [(millard2012.tendon_force_length(ltn), "blue", "")],
         "normalized tendon length l/T (-)", "fT (F/Fo)", "tendon force-length"))


def thelen_length_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.11: Thelen2003 active and passive force-length curves (defaults)."""
    ln = np.linspace(0.0, 2.0, 801)
    return _figure(
        path, "Thelen2003 force-length curves (manual Figure 4.11)",
        (ln, [(thelen2003.active_force_length(ln), "red", "")],
         "normalized fibre length l/lo (-)", "fL (-)", "active force-length"),
        (ln, [(thelen2003.passive_force_length(ln), "green", "")],
         "normalized fibre length l/lo (-)", "fP (F/Fo)",
         "passive force-length (no linear extension)"))


def thelen_velocity_tendon_figure(path: str | os.PathLike) -> str | os.PathLike:
    """Figure 4.12: Thelen2003 force-velocity (a = 1 and 0.5) and tendon curves."""
    vn = np.linspace(-1.2, 1.2, 801)
    ltn = np.linspace(0.9, 1.1, 801)
    return _figure(
        path, "Thelen2003 force-velocity and tendon curves (manual Figure 4.12)",
        (vn, [(thelen2003.force_velocity(vn, 1.0), "darkmagenta", "a = 1"),
              (thelen2003.force_velocity(vn, 0.5), "violet", "a = 0.5")],
         "normalized fibre velocity v/(lo Vmax) (-)", "fV (-)", "force-velocity"),
        (ltn, [(thelen2003.tendon_force_length(ltn), "blue", "")],
         "normalized tendon length l/T (-)", "fT (F/Fo)", "tendon force-length"))


FIGURES = {
    "figure_4_5_peck.png": peck_figure,
    "figure_4_6_blemker.png": blemker_figure,
    "figure_4_9_millard_force_length.png": millard_length_figure,
    "figure_4_10_millard_velocity_tendon.png": millard_velocity_tendon_figure,
    "figure_4_11_thelen_force_length.png": thelen_length_figure,
    "figure_4_12_thelen_velocity_tendon.png": thelen_velocity_tendon_figure,
}


def write_curve_figures(out_dir: str | os.PathLike = "curves") -> list:
    """Write every curve figure as PNG into ``out_dir``; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    return [draw(os.path.join(out_dir, name)) for name, draw in FIGURES.items()]


def comparison_figure(path: str | os.PathLike, comparison: Comparison) -> Path:
    """Two panels for a :class:`~symmuscle.verification.Comparison`: ours and
    the reference on top (they often coincide), the per-point error measure
    below on a log scale with the tolerance as a dashed line."""
    plt = _pyplot()
    c = comparison
    ordered = bool(np.all(np.diff(c.x) > 0))
    style = {"linestyle": "-" if ordered and len(c.x) > 20 else "none"}
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True,
                                      gridspec_kw={"height_ratios": (3, 2)})
    top.plot(c.x, c.theirs, marker="o", markersize=6, fillstyle="none", color="tab:orange",
             label=f"reference: {c.reference}", **style)
    if c.trace is not None:
        top.plot(*c.trace, color="tab:blue", linewidth=0.8, alpha=0.6,
                 label="symmuscle, every step")
    top.plot(c.x, c.ours, marker=".", markersize=4, color="tab:blue", label="symmuscle",
             **style)
    top.set_ylabel(c.y_label)
    top.set_title(c.title)
    top.grid(True, alpha=0.3)
    top.legend(fontsize=8)
    counted = ~np.isnan(c.errors)
    floor = 1e-17
    bottom.semilogy(c.x[counted], np.maximum(c.errors[counted], floor), marker=".",
                    markersize=4, color="tab:red", label=c.error_label, **style)
    bottom.axhline(c.tolerance, color="black", linestyle="--",
                   label=f"tolerance {c.tolerance:.3g}")
    bottom.set_ylabel(c.error_label)
    bottom.set_xlabel(c.x_label)
    bottom.set_title(f"worst {c.worst:.3g} ({c.verdict}); exact zeros drawn at {floor:.0e}",
                     fontsize=10)
    bottom.grid(True, alpha=0.3, which="both")
    bottom.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
