"""The clump stage: a shape library file in, a clump-template file and a picture out.

This is the only module of :mod:`gsmtools.clumps` that reads a library file; the rest
takes contours as plain arrays.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any

import h5py
import numpy as np
from matplotlib.figure import Figure

from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.clumps.templates import ClumpTemplates, build_templates, write_templates
from gsmtools.io.atomic import atomic_path
from gsmtools.library.store import read_library
from gsmtools.shapes.indexes import ShapeIndexSettings


def make_clumps(
    library_path: str | os.PathLike,
    out_path: str | os.PathLike,
    tolerance: ShapeTolerance,
    max_discs: int,
    provenance: Mapping[str, Any],
    discs_only: bool = False,
) -> ClumpTemplates:
    """Fit disc templates to every particle of a shape library and write them.

    The union outlines are measured with the library's own shape-index settings (root
    attribute ``shape_index_settings``; the defaults if absent), so that the union's
    EI, AI, Rg compare with the library's.

    Parameters
    ----------
    library_path : path-like
        Library file (:mod:`gsmtools.library.store`).
    out_path : path-like
        Template file to write (layout in :mod:`gsmtools.clumps.templates`).
    tolerance : ShapeTolerance
        What every body must meet (:mod:`gsmtools.clumps.shape_error`).
    max_discs : int
        Most discs per template.
    provenance : mapping
        Config values that made the templates.
    discs_only : bool, default False
        Every particle one disc of equal area (see :func:`~gsmtools.clumps.templates.build_templates`).

    Returns
    -------
    ClumpTemplates
        The templates written.
    """
    lib = read_library(library_path)
    with h5py.File(library_path, "r") as f:
        settings = ShapeIndexSettings(**json.loads(f.attrs.get("shape_index_settings", "{}")))
    templates = build_templates(
        lib.contours,
        lib.number,
        {"EI": lib.EI, "AI": lib.AI, "Rg": lib.Rg},
        tolerance,
        max_discs,
        settings,
        material=lib.material,
        library_name=lib.library_name,
        discs_only=discs_only,
    )
    write_templates(out_path, templates, provenance)
    return templates


def draw_templates(path_png: str | os.PathLike, templates: ClumpTemplates, max_items: int = 60) -> None:
    """Draw polygon outlines with their discs on a grid and write a PNG atomically.

    Templates are drawn in the normalised frame (d_eq = 1), so all share one scale; each
    is labelled with its record number, disc count, Hausdorff distance (d_eq) and area
    IoU, with "(!)" where the body misses the tolerance.

    Parameters
    ----------
    path_png : path-like
        Destination PNG.
    templates : ClumpTemplates
        At least one template.
    max_items : int, default 60
        Most templates drawn; from more, ``max_items`` spread evenly over the file order.
    """
    if not len(templates):
        raise ValueError("nothing to draw: no templates")
    n = len(templates)
    shown = np.arange(n) if n <= max_items else np.linspace(0, n - 1, max_items).round().astype(int)
    pitch = 1.1 * 2.0 * max(np.linalg.norm(templates.outlines[i], axis=1).max() for i in shown)
    ncol = math.ceil(math.sqrt(len(shown)))
    nrow = math.ceil(len(shown) / ncol)
    row_h = 1.25 * pitch
    fig = Figure(figsize=(1.5 * ncol + 0.6, 1.5 * 1.25 * nrow + 0.8), dpi=110)
    ax = fig.add_subplot()
    for k, i in enumerate(shown):
        cx, cy = (k % ncol) * pitch, -(k // ncol) * row_h
        o = np.vstack([templates.outlines[i], templates.outlines[i][:1]])
        ax.fill(o[:, 0] + cx, o[:, 1] + cy, facecolor="0.9", edgecolor="k", linewidth=0.8, zorder=1)
        t = np.linspace(0, 2 * np.pi, 49)
        for x, y, r in templates.discs[i]:
            ax.plot(cx + x + r * np.cos(t), cy + y + r * np.sin(t), color="tab:blue", linewidth=0.5, zorder=2)
        ax.text(
            cx,
            cy - 0.5 * pitch,
            f"#{templates.number[i]}: {templates.n_discs[i]} discs\nH {templates.hausdorff[i]:.3f}, "
            f"IoU {templates.area_iou[i]:.2f}" + ("" if templates.converged[i] else " (!)"),
            ha="center",
            va="top",
            fontsize=6,
        )
    ax.set_aspect("equal")
    ax.set_axis_off()
    tol = templates.tolerance
    title = (
        f"{templates.library_name} ({templates.material}) clumps: every particle one disc (simplification)"
        if templates.discs_only else
        f"{templates.library_name} ({templates.material}) clumps: |dEI| <= {tol.max_ei_error:g}, "
        f"Hausdorff H <= {tol.max_hausdorff:g} d_eq, IoU >= {tol.min_area_iou:g}, <= {templates.max_discs} discs"
    )
    if len(shown) < n:
        title += f"; {len(shown)} of {n} shown"
    ax.set_title(title, fontsize=9)
    with atomic_path(path_png) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
