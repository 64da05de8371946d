"""A picture of a biaxial run: wall stresses against axial strain, and the sample's area."""

from __future__ import annotations

import json
import os

import h5py
from matplotlib.figure import Figure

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
