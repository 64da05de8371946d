"""What the DEM simulates against what the libraries measured: per-body shape errors of the clumps.

One figure (``figures/clump_errors.png``), shown next to Fig. 11 in the report: for every
clump file (one per library), the distributions over its bodies of the disc count and of
each shape error of the disc union against the contour (:mod:`gsmtools.clumps.shape_error`,
records of :mod:`gsmtools.clumps.templates`): EI, AI and Rg differences, the Hausdorff
distance (the corner measure, in equivalent diameters) and the area IoU, with each
library's tolerances as dashed lines. :func:`clump_error_rows` gives the same as a table.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from gsmtools.clumps.templates import ClumpTemplates
from gsmtools.io.atomic import atomic_path

LIBRARY_COLOURS = ("#8c6d46", "#4c72b0", "#e8a33d", "#55a868", "#c44e52")

#: Panels: (title, x label, values of a template set, tolerance line or None).
PANELS = (
    ("discs per body", "discs", lambda t: t.n_discs, lambda t: None),
    ("elongation", "EI(union) - EI(contour)", lambda t: t.EI - t.EI_ref, lambda t: t.tolerance.max_ei_error),
    ("corners", "Hausdorff distance / d_eq", lambda t: t.hausdorff, lambda t: t.tolerance.max_hausdorff),
    ("area", "area IoU", lambda t: t.area_iou, lambda t: t.tolerance.min_area_iou),
    ("angularity (cusps count)", "AI(union) - AI(contour)", lambda t: t.AI - t.AI_ref, lambda t: None),
    ("roughness", "Rg(union) - Rg(contour)", lambda t: t.Rg - t.Rg_ref, lambda t: None),
)


def clump_error_figure(templates: Sequence[ClumpTemplates], path_png: str | os.PathLike) -> None:
    """Draw the per-body shape errors of each clump file, one colour per library, and write a PNG.

    Parameters
    ----------
    templates : sequence of ClumpTemplates
        One per library, at least one.
    path_png : path-like
        Destination, written atomically.
    """
    if not templates:
        raise ValueError("clump_error_figure needs at least one clump file")
    fig = Figure(figsize=(12.0, 6.4), dpi=110, layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    for ax, (title, xlabel, values, line) in zip(axes, PANELS, strict=True):
        data = [np.asarray(values(t), dtype=np.float64) for t in templates]
        if title == "discs per body":
            edges = np.arange(0.5, max(int(d.max()) for d in data) + 1.5)
        else:
            edges = np.histogram_bin_edges(np.concatenate(data), bins=30)
        for k, (t, d) in enumerate(zip(templates, data)):
            colour = LIBRARY_COLOURS[k % len(LIBRARY_COLOURS)]
            label = f"{t.library_name} ({t.material})" + (", one disc each" if t.discs_only else "")
            ax.hist(d, bins=edges, histtype="step", color=colour, linewidth=1.4, label=label,
                    weights=np.full(len(d), 1.0 / len(d)))
            tol = line(t)
            if tol is not None and not t.discs_only:
                for x in (tol, -tol) if title == "elongation" else (tol,):
                    ax.axvline(x, color=colour, linestyle="--", linewidth=0.9)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("fraction of bodies")
    axes[0].legend(fontsize=8)
    fig.suptitle("Clump bodies against their contours (dashed: tolerances)", fontsize=11)
    with atomic_path(path_png) as tmp:
        fig.savefig(tmp, format="png")


def clump_error_rows(templates: ClumpTemplates) -> dict[str, float | int | str]:
    """Summary of one clump file for the report's table: disc counts and error quantiles.

    Returns
    -------
    dict
        ``material``, ``library``, ``bodies``, ``discs_mean``, ``discs_max``,
        ``single_disc_pct``, ``missed`` (bodies below a tolerance), and the median and
        90th percentile of ``|dEI|``, ``hausdorff`` (d_eq), ``|dAI|``, and the median and
        10th percentile of ``area_iou``.
    """
    t = templates
    dei, dai = np.abs(t.EI - t.EI_ref), np.abs(t.AI - t.AI_ref)
    return {
        "material": t.material, "library": t.library_name, "bodies": len(t),
        "discs_mean": float(t.n_discs.mean()), "discs_max": int(t.n_discs.max()),
        "single_disc_pct": float(100 * np.mean(t.n_discs == 1)), "missed": int(np.sum(t.converged == 0)),
        "dEI_median": float(np.median(dei)), "dEI_p90": float(np.percentile(dei, 90)),
        "hausdorff_median": float(np.median(t.hausdorff)), "hausdorff_p90": float(np.percentile(t.hausdorff, 90)),
        "area_iou_median": float(np.median(t.area_iou)), "area_iou_p10": float(np.percentile(t.area_iou, 10)),
        "dAI_median": float(np.median(dai)), "dAI_p90": float(np.percentile(dai, 90)),
    }
