"""Is a shearing run the quasi-static test it claims to be? The evidence, and the verdict.

Inertia shows first as a gap between the stress of Eq. 13 (contacts and wall contacts, the
Love-Weber average of the material inside the walls) and the stress the walls report: for
bodies in equilibrium they are equal, and the difference is the bodies' unbalanced forces
weighted by position (Sum_b F_b (x) X_b / V). It shows next as opposite walls that disagree:
in a quasi-static test the top and bottom walls carry the same stress, and so do the two
lateral ones. Over the frames after the first 1 % of axial strain (the start-up transient
of the axial walls is left out), a run is called quasi-static when

- every frame's contact-vs-wall gap is within :data:`GAP_MAX` on both axes, and the median
  within :data:`GAP_MEDIAN`;
- the means over each 1 % of strain of the top-vs-bottom and of the left-vs-right wall
  stress differences are within :data:`WALL_AGREEMENT`.

The unbalanced-force ratio (median and largest) and the inertial number I of the loading
rate are reported beside them; they explain a miss but are not part of the verdict.
Differences are relative: (a - b) / mean(a, b) for two walls, contact / wall - 1 for the gap.
"""

from __future__ import annotations

import numpy as np

GAP_MAX = 0.05  # largest |contact / wall stress - 1| of any frame after 1 % strain, either axis
GAP_MEDIAN = 0.02  # largest median of it over those frames, either axis
WALL_AGREEMENT = 0.02  # largest |difference| of opposite walls' stress, mean over each 1 % of strain
SETTLED_STRAIN = 0.01  # axial strain from which the criteria apply
WINDOW = 0.01  # width of the windows of the wall agreement, axial strain

CRITERIA = {"gap_max": GAP_MAX, "gap_median": GAP_MEDIAN, "wall_agreement": WALL_AGREEMENT}


def opposite_wall_differences(wall_stress: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative stress differences of opposite walls: (top - bottom) and (right - left) over their means.

    ``wall_stress`` (T, 4) Pa of xlo, xhi, ylo, yhi; returns two (T,) arrays (axial, lateral).
    """
    s = np.asarray(wall_stress, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        axial = (s[:, 3] - s[:, 2]) / (0.5 * (s[:, 3] + s[:, 2]))
        lateral = (s[:, 1] - s[:, 0]) / (0.5 * (s[:, 1] + s[:, 0]))
    return axial, lateral


def worst_window_mean(strain: np.ndarray, values: np.ndarray, start: float = SETTLED_STRAIN,
                      width: float = WINDOW) -> float:
    """Largest |mean| of ``values`` over consecutive windows of ``width`` in axial strain from ``start``.

    The last window ends at the largest strain; a window reaching past it by round-off joins
    the one before (the final interval may pass the final strain by 1e-6). NaN when no value
    lies beyond ``start``.
    """
    strain, values = np.asarray(strain, dtype=np.float64), np.asarray(values, dtype=np.float64)
    keep = (strain >= start) & np.isfinite(values)
    if not keep.any():
        return float("nan")
    last = np.floor(max(float(strain[keep].max()) - start - 1e-6, 0.0) / width)
    bins = np.minimum(np.floor((strain[keep] - start) / width), last).astype(np.int64)
    means = np.bincount(bins, values[keep]) / np.maximum(np.bincount(bins), 1)
    return float(np.abs(means[np.bincount(bins) > 0]).max())


def quasi_static_evidence(frame_strain: np.ndarray, gap_xx: np.ndarray, gap_yy: np.ndarray,
                          unbalanced: np.ndarray, history_strain: np.ndarray, wall_stress: np.ndarray,
                          inertial_number: float) -> dict[str, float]:
    """The figures of the module docstring and the verdict, as floats.

    Parameters
    ----------
    frame_strain, gap_xx, gap_yy, unbalanced : (F,) ndarray
        Axial strain of each frame, its contact / wall stress - 1 on each axis, and its
        unbalanced-force ratio.
    history_strain : (T,) ndarray
        Axial strain at every servo interval.
    wall_stress : (T, 4) ndarray
        Stress of each wall over each interval, Pa (xlo, xhi, ylo, yhi).
    inertial_number : float
        I of the loading rate.

    Returns
    -------
    dict
        ``gap_xx_median``, ``gap_xx_max``, ``gap_yy_median``, ``gap_yy_max`` (absolute
        values), ``axial_walls_worst_1pct``, ``lateral_walls_worst_1pct``,
        ``unbalanced_median``, ``unbalanced_max``, ``inertial_number``, ``frames_checked``,
        and ``quasi_static`` (1.0 or 0.0; 0.0 when no frame lies past 1 % strain).
    """
    frame_strain = np.asarray(frame_strain, dtype=np.float64)
    late = frame_strain >= SETTLED_STRAIN - 1e-9
    out = {"inertial_number": float(inertial_number), "frames_checked": float(np.count_nonzero(late))}
    for name, values in (("gap_xx", gap_xx), ("gap_yy", gap_yy), ("unbalanced", unbalanced)):
        v = np.abs(np.asarray(values, dtype=np.float64)[late])
        out[f"{name}_median"] = float(np.median(v)) if v.size else float("nan")
        out[f"{name}_max"] = float(v.max()) if v.size else float("nan")
    axial, lateral = opposite_wall_differences(wall_stress)
    out["axial_walls_worst_1pct"] = worst_window_mean(history_strain, axial)
    out["lateral_walls_worst_1pct"] = worst_window_mean(history_strain, lateral)
    figures = [out["gap_xx_max"], out["gap_yy_max"], out["gap_xx_median"], out["gap_yy_median"],
               out["axial_walls_worst_1pct"], out["lateral_walls_worst_1pct"]]
    passed = (late.any() and all(np.isfinite(figures)) and max(figures[:2]) <= GAP_MAX
              and max(figures[2:4]) <= GAP_MEDIAN and max(figures[4:]) <= WALL_AGREEMENT)
    out["quasi_static"] = 1.0 if passed else 0.0
    return out


def misses(evidence: dict[str, float]) -> list[str]:
    """What keeps a run from being quasi-static, one phrase per criterion missed (empty if none)."""
    out = []
    for axis in ("xx", "yy"):
        if not evidence[f"gap_{axis}_max"] <= GAP_MAX:
            out.append(f"contact-vs-wall gap on {axis} reaches {100 * evidence[f'gap_{axis}_max']:.1f} % "
                       f"(limit {100 * GAP_MAX:.0f} %)")
        if not evidence[f"gap_{axis}_median"] <= GAP_MEDIAN:
            out.append(f"median gap on {axis} {100 * evidence[f'gap_{axis}_median']:.1f} % "
                       f"(limit {100 * GAP_MEDIAN:.0f} %)")
    for walls, key in (("top and bottom", "axial_walls_worst_1pct"), ("left and right", "lateral_walls_worst_1pct")):
        if not evidence[key] <= WALL_AGREEMENT:
            out.append(f"{walls} walls differ by {100 * evidence[key]:.1f} % over 1 % of strain "
                       f"(limit {100 * WALL_AGREEMENT:.0f} %)")
    if evidence["frames_checked"] == 0:
        out.append("no frame past 1 % axial strain")
    return out
