"""The DEM stage's pictures: a generated sample (its discs and boxes), and a biaxial run (wall
stresses and volumetric strain against axial strain)."""

from __future__ import annotations

import json
import os

import h5py
import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from gsmtools.dem.sample import ATOM_TYPE, Sample
from gsmtools.io.atomic import atomic_path


def plot_run(shear_path: str | os.PathLike, out_png: str | os.PathLike, title: str = "") -> None:
    """Axial and lateral wall stress (kPa) and volumetric strain against axial strain, as a PNG."""
    with h5py.File(shear_path, "r") as f:
        strain = f["history/axial_strain"][...]
        stress = f["history/wall_stress"][...]
        walls = f["history/walls"][...]
        summary = json.loads(f.attrs["summary"])
    area = (walls[:, 1] - walls[:, 0]) * (walls[:, 3] - walls[:, 2])
    volumetric = 1.0 - area / area[0]
    fig = Figure(figsize=(10, 4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(100 * strain, stress[:, 2:].mean(axis=1) / 1e3, label="axial (top and bottom walls)")
    window, single = (summary.get(k, float("nan")) for k in ("worst_wall_deviation_per_1pct_strain",
                                                               "worst_lateral_deviation_after_1pct"))
    ax1.plot(100 * strain, stress[:, :2].mean(axis=1) / 1e3,
             label=f"lateral (servo walls: each within {100 * window:.1f} % over every 1 % of strain,\n"
                   f"{100 * single:.1f} % in the worst servo interval)")
    ax1.set(xlabel="axial strain (%)", ylabel="wall stress (kPa)", title=title or "biaxial shearing")
    ax1.set_ylim(bottom=0.0)  # room under the lateral line for the legend
    ax1.legend(loc="lower center", fontsize=8)
    ax2.plot(100 * strain, 100 * volumetric)
    ax2.set(xlabel="axial strain (%)", ylabel="volumetric strain (%, compression +)", title="volumetric strain")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp, dpi=110)


def write_preview_png(path: str | os.PathLike, sample: Sample) -> None:
    """Draw the sample's discs, coloured by body class, with the box outlines, to a PNG.

    The generation box is drawn solid, the target ``W x H`` box (same lower left corner)
    dashed; the title gives the body and disc counts, the sand content and the solid fraction.

    Parameters
    ----------
    path : path-like
        Destination PNG, written atomically.
    sample : Sample
    """
    xlo, xhi, ylo, yhi = sample.box
    aspect = (yhi - ylo) / (xhi - xlo)
    side = 7.0 / max(aspect, 1.0)  # the longer side of the axes gets about 7 inches
    fig = Figure(figsize=(side + 1.2, side * aspect + 1.2), dpi=150, layout="constrained")
    ax = fig.add_subplot()
    colour = np.where(sample.atom_type == ATOM_TYPE["coarse"], "#8c6d46", "#e8b04a")
    diameter = 2.0 * sample.atom_radius
    ax.add_collection(
        EllipseCollection(
            diameter,
            diameter,
            np.zeros_like(diameter),
            units="xy",
            offsets=np.column_stack([sample.atom_x, sample.atom_y]),
            offset_transform=ax.transData,
            facecolors=colour,
            edgecolors="none",
        )
    )
    ax.add_patch(Rectangle((xlo, ylo), xhi - xlo, yhi - ylo, fill=False, edgecolor="k", linewidth=1.0))
    target = Rectangle((xlo, ylo), sample.width_m, sample.height_m, fill=False, edgecolor="0.4", linestyle="--")
    ax.add_patch(target)
    pad = 0.02 * (xhi - xlo)
    ax.set_xlim(xlo - pad, xhi + pad)
    ax.set_ylim(ylo - pad, yhi + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"{sample.n_coarse} coarse + {sample.n_sand} sand bodies, {sample.n_atoms} discs\n"
        f"SC {100 * sample.sand_content_by_area:.1f} % by area, "
        f"solid fraction {sample.solid_fraction:.3f} in the generation box",
        fontsize=9,
    )
    with atomic_path(path) as tmp:
        fig.savefig(tmp)
