"""Picture of a library selection: the contours on a grid, in size order, at one mm scale."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from gsmtools.io.atomic import atomic_path
from gsmtools.library.store import ShapeLibrary


def draw_selection(
    path_png: str | os.PathLike,
    lib: ShapeLibrary,
    indices: Sequence[int] | np.ndarray,
    max_items: int = 100,
) -> None:
    """Draw the selected contours on a grid and write a PNG atomically.

    Contours are sorted by size (small first) and drawn row by row, each translated so that
    its area centroid sits at the centre of its cell; all share one mm scale (equal axes, a
    scale bar at the bottom left). Each is labelled with its record number, EI, AI and Rg.

    Parameters
    ----------
    path_png : path-like
        Destination PNG.
    lib : ShapeLibrary
        Library the indices refer to.
    indices : sequence of int
        Positions of the selected records in ``lib`` (not record numbers); at least one.
    max_items : int
        Most contours drawn; from a larger selection, ``max_items`` spread evenly over the
        size order are drawn and the title says so.

    Raises
    ------
    ValueError
        If ``indices`` is empty.
    """
    idx = np.asarray(indices, dtype=np.int64).reshape(-1)
    if len(idx) == 0:
        raise ValueError("nothing to draw: the selection is empty")
    idx = idx[np.argsort(lib.size[idx], kind="stable")]
    shown = idx if len(idx) <= max_items else idx[np.linspace(0, len(idx) - 1, max_items).round().astype(int)]
    centred = [lib.contours[i] - _centroid(lib.contours[i]) for i in shown]
    pitch = 1.1 * 2.0 * max(np.linalg.norm(c, axis=1).max() for c in centred)
    ncol = math.ceil(math.sqrt(len(shown)))
    nrow = math.ceil(len(shown) / ncol)
    row_h = 1.45 * pitch  # contour cell plus room for the label underneath

    fig = Figure(figsize=(1.7 * ncol + 0.6, 1.7 * 1.45 * nrow + 0.9), dpi=110)
    ax = fig.add_subplot()
    for k, (i, c) in enumerate(zip(shown, centred)):
        cx = (k % ncol) * pitch
        cy = -(k // ncol) * row_h
        closed = np.vstack([c, c[:1]])
        ax.fill(closed[:, 0] + cx, closed[:, 1] + cy, facecolor="0.85", edgecolor="k", linewidth=0.8)
        ax.text(
            cx,
            cy - 0.5 * pitch,
            f"#{lib.number[i]}\nEI {lib.EI[i]:.3f}  AI {lib.AI[i]:.3f}\nRg {lib.Rg[i]:.4f}",
            ha="center",
            va="top",
            fontsize=6.5,
        )
    bar = _nice_length(0.5 * pitch)
    y_bar = -(nrow - 1) * row_h - 1.25 * pitch
    ax.plot([-0.4 * pitch, -0.4 * pitch + bar], [y_bar, y_bar], color="k", linewidth=2.5)
    ax.text(-0.4 * pitch + bar / 2, y_bar - 0.05 * pitch, f"{bar:g} mm", ha="center", va="top", fontsize=8)
    ax.set_aspect("equal")
    ax.set_axis_off()
    title = f"{lib.library_name} ({lib.material}): {len(idx)} selected, size order"
    if len(shown) < len(idx):
        title += f", {len(shown)} shown"
    ax.set_title(title, fontsize=9)
    with atomic_path(path_png) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")


def _centroid(points: np.ndarray) -> np.ndarray:
    """Area centroid of a closed polygon.

    Parameters
    ----------
    points : (n, 2) ndarray of float
        Vertices, last not repeated, either orientation.

    Returns
    -------
    (2,) ndarray of float, same unit as ``points``
    """
    x, y = np.asarray(points, dtype=np.float64).T
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


def _nice_length(limit: float) -> float:
    """Largest 1, 2 or 5 times a power of ten not above ``limit`` (> 0)."""
    power = 10.0 ** math.floor(math.log10(limit))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= limit)
