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


def _edges(points: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Edge vectors ``p_{j+1} - p_j`` of every contour, closing edge last: (P, 2)."""
    ends = np.cumsum(lengths) - 1
    edge = np.empty_like(points)
    edge[:-1] = points[1:] - points[:-1]
    edge[ends] = points[ends - lengths + 1] - points[ends]
    return edge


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
        If ``n`` < 1, or a contour has zero perimeter (the message names its index).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a whole number >= 1 (points per contour), got {n!r}")
    n_contours = len(lengths)
    if not n_contours:
        return np.empty((0, n, 2))
    # Close each contour (repeat its first vertex) and lay the contours out on one axis:
    # contour b runs over [2b, 2b + 1] by fraction of its perimeter, so a single np.interp
    # with sorted targets resamples the whole batch.
    closed_len = lengths + 1
    starts = np.cumsum(closed_len) - closed_len
    offsets = np.cumsum(lengths) - lengths
    src = np.arange(int(closed_len.sum())) - np.repeat(starts - offsets, closed_len)
    src[starts + lengths] = src[starts]
    xy = points[src]
    seg = np.zeros(len(xy))
    d = xy[1:] - xy[:-1]
    seg[1:] = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    seg[starts] = 0.0
    cum = np.cumsum(seg)
    cum -= np.repeat(cum[starts], closed_len)
    perim = cum[starts + lengths]
    bad = np.flatnonzero(~(perim > 0))
    if bad.size:
        raise ValueError(f"contour {bad[0]}: zero perimeter, cannot resample")
    key = cum * np.repeat(1.0 / perim, closed_len)
    key += np.repeat(2.0 * np.arange(n_contours), closed_len)
    target = (2.0 * np.arange(n_contours)[:, None] + np.arange(n)[None, :] / n).ravel()
    out = np.empty((n_contours, n, 2))
    out[..., 0] = np.interp(target, key, xy[:, 0]).reshape(n_contours, n)
    out[..., 1] = np.interp(target, key, xy[:, 1]).reshape(n_contours, n)
    return out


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
        finite = np.isfinite(points).all(axis=1)
        if not finite.all():
            first_bad = np.searchsorted(np.cumsum(lengths), np.argmin(finite), side="right")
            raise ValueError(f"contour {first_bad}: non-finite coordinate")
        short = np.flatnonzero(lengths < 3)
        if short.size:
            raise ValueError(f"contour {short[0]}: fewer than 3 points")
        offsets = np.cumsum(lengths) - lengths
        if len(lengths):
            # Shoelace relative to each contour's first vertex: well-conditioned far from
            # the origin. With e_j = p_{j+1} - p_j, p_j x p_{j+1} = p_j x e_j.
            rel = points - np.repeat(points[offsets], lengths, axis=0)
            edge = _edges(points, lengths)
            cross = rel[:, 0] * edge[:, 1] - rel[:, 1] * edge[:, 0]
            signed = 0.5 * np.add.reduceat(cross, offsets)
            perimeter = np.add.reduceat(np.sqrt(edge[:, 0] ** 2 + edge[:, 1] ** 2), offsets)
        else:
            signed = perimeter = np.empty(0)
        flat = np.flatnonzero(np.abs(signed) <= ZERO_AREA_RATIO * perimeter**2)
        if flat.size:
            raise ValueError(f"contour {flat[0]}: zero area")
        if np.any(signed < 0):
            # Reverse clockwise contours in place of the batch, keeping vertex 0 first.
            start = np.repeat(offsets, lengths)
            j = np.arange(len(points)) - start
            rev = np.where(j == 0, 0, np.repeat(lengths, lengths) - j)
            points = points[start + np.where(np.repeat(signed < 0, lengths), rev, j)]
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
        return resample_packed(self.points, self.lengths, n)
