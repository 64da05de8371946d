"""Exact geometry of a union of discs: the arcs of its boundary and its area.

No OpenCV here (:mod:`gsmtools.clumps.discs` rasterises): the DEM export
(:mod:`gsmtools.dem.export`) measures its bodies with :func:`union_area`.
"""

from __future__ import annotations

import numpy as np


def checked_discs(xyr) -> np.ndarray:
    """``xyr`` as a (k, 3) float array of disc centres and radii, k >= 1, finite, radii > 0.

    Raises
    ------
    ValueError
        For any other shape or value.
    """
    xyr = np.asarray(xyr, dtype=np.float64)
    if xyr.ndim != 2 or xyr.shape[1] != 3 or len(xyr) == 0:
        raise ValueError(f"expected (k, 3) discs with k >= 1, got shape {xyr.shape}")
    if not (np.isfinite(xyr).all() and (xyr[:, 2] > 0).all()):
        raise ValueError("discs need finite centres and radii > 0")
    return xyr


def union_area(xyr) -> float:
    """Area of a union of discs, exact (holes enclosed by the discs are not counted).

    Green's theorem on the union's boundary: every free arc (:func:`free_arcs`) runs
    counter-clockwise on its circle with the union on its left, the boundaries of holes too,
    so the area is the sum over arcs ``(s, e)`` of circle ``(cx, cy, r)`` of
    ``(r^2 (e - s) + r cx (sin e - sin s) - r cy (cos e - cos s)) / 2``.

    Parameters
    ----------
    xyr : (k, 3) array_like of float
        Disc centres and radii, any length unit, radii > 0.

    Returns
    -------
    float
        The area, in that unit squared.
    """
    xyr = checked_discs(xyr)
    area = 0.0
    for i, s, e in free_arcs(xyr):
        cx, cy, r = xyr[i]
        area += 0.5 * (r * r * (e - s) + r * cx * (np.sin(e) - np.sin(s)) - r * cy * (np.cos(e) - np.cos(s)))
    return float(area)


def free_arcs(xyr: np.ndarray) -> list[tuple[int, float, float]]:
    """Arcs ``(disc, start, end)``, ``start < end`` (radians, CCW), covered by no other disc.

    ``xyr`` as :func:`checked_discs` returns it. Of identical discs only the first has arcs.
    """
    centre, rad = xyr[:, :2], xyr[:, 2]
    arcs = []
    eps = 1e-12 * rad.max()
    for i in range(len(xyr)):
        d = np.linalg.norm(centre - centre[i], axis=1)
        others = np.arange(len(xyr)) != i
        inside = others & (d + rad[i] <= rad + eps)
        # Identical discs: only the first one counts.
        inside &= (d + rad[i] < rad - eps) | (rad > rad[i] + eps) | (np.arange(len(xyr)) < i)
        if inside.any():
            continue
        cut = others & (d < rad[i] + rad) & (d + rad > rad[i] + eps) & (d > eps)
        theta = np.arctan2(*(centre[cut] - centre[i])[:, ::-1].T)
        cos_half = (rad[i] ** 2 + d[cut] ** 2 - rad[cut] ** 2) / (2 * rad[i] * d[cut])
        half = np.arccos(np.clip(cos_half, -1.0, 1.0))
        lo = np.mod(theta - half, 2 * np.pi)
        covered = sorted(
            [(a, min(a + 2 * h, 2 * np.pi)) for a, h in zip(lo, half)]
            + [(0.0, a + 2 * h - 2 * np.pi) for a, h in zip(lo, half) if a + 2 * h > 2 * np.pi]
        )
        free, reach = [], 0.0
        for a, b in covered:
            if a > reach:
                free.append((reach, a))
            reach = max(reach, b)
        if not covered:
            arcs.append((i, 0.0, 2 * np.pi))
            continue
        if reach < 2 * np.pi:
            free.append((reach, 2 * np.pi))
        if len(free) > 1 and free[0][0] == 0.0 and free[-1][1] == 2 * np.pi:
            free[0] = (free[-1][0] - 2 * np.pi, free[0][1])  # one arc across angle 0
            free.pop()
        arcs.extend((i, a, b) for a, b in free)
    return arcs
