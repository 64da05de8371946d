"""Ragged batches of closed contours stored flat, so batch work needs no Python loop.

A batch of ``B`` contours with ``n_b`` vertices each is kept as one ``(P, 2)`` array of
all vertices, ``P = sum(n_b)``, plus ``offsets`` and ``lengths`` of shape ``(B,)``.
Edge ``j`` of contour ``b`` runs from vertex ``j`` to vertex ``(j + 1) % n_b``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: A contour whose area is below this fraction of its squared perimeter counts as
#: degenerate (zero area). A needle 1 px wide and 10^4 px long is still far above it.
ZERO_AREA_RATIO = 1e-10


def pack_contours(contours: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate ragged contours, dropping a repeated closing point.

    Parameters
    ----------
    contours : sequence of (n_b, 2) array_like of float
        Closed polygons; the first point may be repeated at the end.

    Returns
    -------
    points : (P, 2) ndarray of float
        All vertices, contour after contour.
    lengths : (B,) ndarray of int
        Number of vertices of each contour after dropping a closing point.

    Raises
    ------
    ValueError
        If a contour is not an (n, 2) array; the message names its index.
    """
    arrays = []
    for i, contour in enumerate(contours):
        xy = np.asarray(contour, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"contour {i}: expected an (n, 2) array, got shape {xy.shape}")
        arrays.append(xy)
    if not arrays:
        return np.empty((0, 2)), np.empty(0, dtype=np.intp)
    lengths = np.array([len(xy) for xy in arrays], dtype=np.intp)
    points = np.concatenate(arrays)
    ends = np.cumsum(lengths) - 1
    cand = np.flatnonzero(lengths >= 2)
    closing = cand[np.all(points[ends[cand] - lengths[cand] + 1] == points[ends[cand]], axis=1)]
    if closing.size:
        points = np.delete(points, ends[closing], axis=0)
        lengths[closing] -= 1
    return points, lengths


def next_vertex(lengths: np.ndarray) -> np.ndarray:
    """Flat index of the vertex after each vertex, wrapping within each contour.

    Parameters
    ----------
    lengths : (B,) ndarray of int, all >= 1

    Returns
    -------
    (P,) ndarray of int
    """
    nxt = np.arange(1, int(lengths.sum()) + 1)
    ends = np.cumsum(lengths)
    nxt[ends - 1] = ends - lengths
    return nxt


def resample_packed(points: np.ndarray, lengths: np.ndarray, n: int) -> np.ndarray:
    """Resample every packed contour to ``n`` points at uniform arc length.

    Point ``k`` of contour ``b`` sits at arc length ``k * L_b / n`` from the contour's
    first vertex, going along the vertex order; the closing edge is included.

    Parameters
    ----------
    points : (P, 2) ndarray of float
    lengths : (B,) ndarray of int, all >= 2
    n : int, >= 1

    Returns
    -------
    (B, n, 2) ndarray of float

    Raises
    ------
    ValueError
        If a contour has zero perimeter; the message names its index.
    """
    n_contours = len(lengths)
    nxt = next_vertex(lengths)
    edge = points[nxt] - points
    seg = np.hypot(edge[:, 0], edge[:, 1])
    starts = np.cumsum(lengths) - lengths
    perim = np.add.reduceat(seg, starts) if n_contours else np.empty(0)
    bad = np.flatnonzero(~(perim > 0))
    if bad.size:
        raise ValueError(f"contour {bad[0]}: zero perimeter, cannot resample")
    owner = np.repeat(np.arange(n_contours), lengths)
    # Key of each edge start: contour index + fraction of that contour's perimeter,
    # sorted over the whole batch and free of scale: one searchsorted finds all edges.
    local = np.cumsum(seg) - seg
    local -= np.repeat(local[starts], lengths)
    key = owner + local / perim[owner]
    target = (np.arange(n_contours)[:, None] + np.arange(n)[None, :] / n).ravel()
    idx = np.searchsorted(key, target, side="right") - 1
    first = np.repeat(starts, n)
    idx = np.clip(idx, first, first + np.repeat(lengths, n) - 1)
    along = (target - key[idx]) * perim[owner[idx]]
    frac = np.clip(np.divide(along, seg[idx], out=np.zeros_like(along), where=seg[idx] > 0), 0, 1)
    out = points[idx] + frac[:, None] * edge[idx]
    return out.reshape(n_contours, n, 2)


class ContourBatch:
    """Validated ragged batch of closed contours, stored counter-clockwise.

    Parameters
    ----------
    contours : sequence of (n_b, 2) array_like of float, millimetres
        Closed polygons in any orientation; the first point is not repeated (a repeated
        closing point is dropped). Clockwise contours are reversed keeping their first
        vertex first, so the starting point is preserved.

    Attributes
    ----------
    points : (P, 2) ndarray of float, mm
        All vertices, counter-clockwise within each contour.
    lengths, offsets : (B,) ndarray of int
        Vertex count and first flat index of each contour.
    area : (B,) ndarray of float, mm^2
        Enclosed area (positive).
    perimeter : (B,) ndarray of float, mm

    Raises
    ------
    ValueError
        If a contour is not (n, 2), has a non-finite coordinate, fewer than 3 distinct
        vertices or zero area; the message names the index of the first bad contour.
    """

    def __init__(self, contours: Sequence[np.ndarray]) -> None:
        points, lengths = pack_contours(contours)
        owner = np.repeat(np.arange(len(lengths)), lengths)
        bad = owner[~np.isfinite(points).all(axis=1)]
        if bad.size:
            raise ValueError(f"contour {bad[0]}: non-finite coordinate")
        short = np.flatnonzero(lengths < 3)
        if short.size:
            raise ValueError(f"contour {short[0]}: fewer than 3 points")
        offsets = np.cumsum(lengths) - lengths
        nxt = next_vertex(lengths)
        if len(lengths):
            # Centre each contour on its first vertex: shoelace sums stay well-conditioned.
            rel = points - points[offsets][owner]
            cross = rel[:, 0] * rel[nxt, 1] - rel[nxt, 0] * rel[:, 1]
            signed = 0.5 * np.add.reduceat(cross, offsets)
            edge = points[nxt] - points
            perimeter = np.add.reduceat(np.hypot(edge[:, 0], edge[:, 1]), offsets)
        else:
            signed = perimeter = np.empty(0)
        flat = np.flatnonzero(np.abs(signed) <= ZERO_AREA_RATIO * perimeter**2)
        if flat.size:
            raise ValueError(f"contour {flat[0]}: zero area")
        clockwise = np.repeat(signed < 0, lengths)
        if clockwise.any():
            n_own = lengths[owner]
            j = np.arange(len(points)) - offsets[owner]
            points = points[offsets[owner] + np.where(clockwise, (n_own - j) % n_own, j)]
        self.points = points
        self.lengths = lengths
        self.offsets = offsets
        self.area = np.abs(signed)
        self.perimeter = perimeter

    def __len__(self) -> int:
        return len(self.lengths)

    def resample(self, n: int) -> np.ndarray:
        """Resample every contour to ``n`` points at uniform arc length.

        Parameters
        ----------
        n : int
            Points per contour.

        Returns
        -------
        (B, n, 2) ndarray of float, mm
            Counter-clockwise, starting at each contour's first vertex.
        """
        if not len(self):
            return np.empty((0, n, 2))
        return resample_packed(self.points, self.lengths, n)
