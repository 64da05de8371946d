"""Geometry of closed planar polygons: area, perimeter, orientation, resampling, inertia.

A polygon is an ``(n, 2)`` array of vertices ``(x, y)`` in millimetres, the first
point not repeated at the end; edge ``i`` joins vertex ``i`` to vertex ``(i + 1) % n``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from gsmtools.shapes.batch import ZERO_AREA_RATIO, pack_contours, resample_packed


def _as_xy(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"expected an (n, 2) array, got shape {xy.shape}")
    return xy


def signed_area(xy: np.ndarray) -> float:
    """Shoelace area, positive for a counter-clockwise polygon.

    Parameters
    ----------
    xy : (n, 2) array_like of float, mm

    Returns
    -------
    float, mm^2
    """
    xy = _as_xy(xy)
    rel = xy - xy[0]
    nxt = np.roll(rel, -1, axis=0)
    return 0.5 * float(np.sum(rel[:, 0] * nxt[:, 1] - nxt[:, 0] * rel[:, 1]))


def perimeter(xy: np.ndarray) -> float:
    """Length of the closed polygon, closing edge included.

    Parameters
    ----------
    xy : (n, 2) array_like of float, mm

    Returns
    -------
    float, mm
    """
    xy = _as_xy(xy)
    edge = np.roll(xy, -1, axis=0) - xy
    return float(np.sum(np.hypot(edge[:, 0], edge[:, 1])))


def ensure_ccw(xy: np.ndarray) -> np.ndarray:
    """Drop a repeated closing point and make the polygon counter-clockwise.

    A clockwise polygon is reversed keeping its first vertex first, so the starting
    point of the contour is preserved.

    Parameters
    ----------
    xy : (n, 2) array_like of float, mm

    Returns
    -------
    (m, 2) ndarray of float, mm
        ``m = n - 1`` if the last point repeated the first, else ``n``. A new array.
    """
    xy = _as_xy(xy).copy()
    if len(xy) >= 2 and np.array_equal(xy[0], xy[-1]):
        xy = xy[:-1]
    if signed_area(xy) < 0:
        xy = np.concatenate([xy[:1], xy[:0:-1]])
    return xy


_PAIR_BLOCK = 1 << 20
"""Candidate edge pairs tested at once by :func:`crossing_edges` (bounds its memory to ~100 MB)."""


def _side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Sign of the cross product (q - p) x (r - p) of (K, 2) points, row by row."""
    return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))


def crossing_edges(xy: np.ndarray) -> tuple[int, int] | None:
    """Two edges of a closed polygon that cross each other, or None for a simple polygon.

    Edges ``i`` and ``j`` cross when each one's end points lie strictly on opposite sides
    of the other's line. Where edges cross, the shoelace area of the outline is the sum of
    its lobes with opposite signs (a bow tie measures the difference of its two triangles)
    and its indexes mean nothing. A touch at a single point (a vertex on another edge) does not
    count: the area stays right.

    An outline that is star-shaped about the mean of its vertices (every edge turns the
    same way about it and the turns add up to one full turn) is simple: an O(n) test
    that settles particle outlines at once. Otherwise only edges whose x-extents overlap
    are tested (a sweep over the edges sorted by their least x): about O(n log n) for a
    smooth outline, O(n^2) time in bounded blocks of memory at worst.

    Parameters
    ----------
    xy : (n, 2) array_like of float, mm
        Closing point not repeated.

    Returns
    -------
    (int, int) or None
        ``(i, j)`` with ``i < j``; edge ``i`` joins vertex ``i`` to vertex ``(i + 1) % n``.
    """
    xy = _as_xy(xy)
    a = xy - xy[0]  # relative to a vertex: the cross products do not cancel far from the origin
    b = np.roll(a, -1, axis=0)
    n = len(a)
    ra, rb = a - a.mean(axis=0), b - a.mean(axis=0)
    turn = np.arctan2(ra[:, 0] * rb[:, 1] - ra[:, 1] * rb[:, 0], np.sum(ra * rb, axis=1))
    if (np.all(turn > 0) or np.all(turn < 0)) and abs(abs(turn.sum()) - 2 * np.pi) < 1e-6:
        return None
    x_lo, x_hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    y_lo, y_hi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    order = np.argsort(x_lo, kind="stable")
    # edge order[p] meets, in x, the edges order[p + 1 : stop[p]]: those starting before it ends
    stop = np.searchsorted(x_lo[order], x_hi[order], side="right")
    counts = np.maximum(stop - np.arange(n) - 1, 0)
    ends = np.cumsum(counts)
    p0 = 0
    while p0 < n:
        p1 = max(int(np.searchsorted(ends, ends[p0 - 1] + _PAIR_BLOCK if p0 else _PAIR_BLOCK, side="right")), p0 + 1)
        k = counts[p0:p1]
        first = np.repeat(np.arange(p0, p1), k)
        second = first + 1 + np.arange(len(first)) - np.repeat(np.cumsum(k) - k, k)
        i, j = order[first], order[second]
        near = (y_lo[i] <= y_hi[j]) & (y_lo[j] <= y_hi[i])
        i, j = i[near], j[near]
        hit = np.flatnonzero((_side(a[i], b[i], a[j]) * _side(a[i], b[i], b[j]) < 0)
                             & (_side(a[j], b[j], a[i]) * _side(a[j], b[j], b[i]) < 0))
        if len(hit):
            pair = sorted((int(i[hit[0]]), int(j[hit[0]])))
            return pair[0], pair[1]
        p0 = p1
    return None


def crossing_message(xy: np.ndarray, edges: tuple[int, int]) -> str:
    """What to tell a user about the crossing ``edges`` of ``xy`` (:func:`crossing_edges`)."""
    i, j = edges
    near = _as_xy(xy)[i]
    return (f"outline crosses itself (edge {i} from vertex {i} at x={near[0]:.6g}, y={near[1]:.6g} crosses edge {j}): "
            "a particle outline must be a simple polygon; redraw it without the crossing")


def resample_batch(contours: Sequence[np.ndarray], n: int) -> np.ndarray:
    """Resample ragged contours to ``n`` points each at uniform arc length, vectorised.

    Point ``k`` of contour ``b`` lies at arc length ``k * L_b / n`` from its first
    vertex along the given vertex order (orientation is kept; see :func:`ensure_ccw`).
    A repeated closing point is dropped first.

    Parameters
    ----------
    contours : sequence of (n_b, 2) array_like of float, mm
        Each with at least 2 distinct points.
    n : int
        Points per output contour, >= 1.

    Returns
    -------
    (B, n, 2) ndarray of float, mm

    Raises
    ------
    ValueError
        For a contour that is not (n_b, 2), has fewer than 2 points or zero perimeter.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    points, lengths = pack_contours(contours)
    short = np.flatnonzero(lengths < 2)
    if short.size:
        raise ValueError(f"contour {short[0]}: fewer than 2 points")
    return resample_packed(points, lengths, n)


def resample_by_arclength(xy: np.ndarray, n: int) -> np.ndarray:
    """Resample one closed polygon to ``n`` points at uniform arc length.

    Parameters
    ----------
    xy : (m, 2) array_like of float, mm
    n : int

    Returns
    -------
    (n, 2) ndarray of float, mm
        Starting at the first vertex, spaced by ``perimeter(xy) / n`` along the contour.
    """
    return resample_batch([xy], n)[0]


class MassProperties(NamedTuple):
    """Rigid-body properties of a uniform planar prism, SI units.

    Attributes
    ----------
    mass : float, kg
    centroid : (2,) ndarray of float, m
    inertia : float, kg m^2
        Moment of inertia about the axis through the centroid normal to the plane.
    """

    mass: float
    centroid: np.ndarray
    inertia: float


class Polygon:
    """A validated simple polygon with its area, centroid and second moments.

    Parameters
    ----------
    vertices : (n, 2) array_like of float, mm
        Any orientation; a repeated closing point is dropped. No two edges may cross
        (:func:`crossing_edges`).

    Attributes
    ----------
    vertices : (n, 2) ndarray of float, mm
        Counter-clockwise, read-only.
    area : float, mm^2
    perimeter : float, mm
    centroid : (2,) ndarray of float, mm
    Ixx, Iyy, Ixy : float, mm^4
        Second moments of area about the centroid: ``Ixx = int (y - yc)^2 dA``,
        ``Iyy = int (x - xc)^2 dA``, ``Ixy = int (x - xc)(y - yc) dA``.
    second_moment : float, mm^4
        Polar second moment about the centroid, ``J = Ixx + Iyy``.

    Raises
    ------
    ValueError
        If the array is not (n, 2), has non-finite values, fewer than 3 points, zero
        area or crossing edges.
    """

    def __init__(self, vertices: np.ndarray) -> None:
        xy = ensure_ccw(vertices)
        if not np.isfinite(xy).all():
            raise ValueError("polygon has non-finite coordinates")
        if len(xy) < 3:
            raise ValueError(f"polygon needs at least 3 points, got {len(xy)}")
        self.perimeter = perimeter(xy)
        self.area = signed_area(xy)
        if self.area <= ZERO_AREA_RATIO * self.perimeter**2:
            raise ValueError("polygon has zero area")
        crossing = crossing_edges(xy)
        if crossing is not None:
            raise ValueError(crossing_message(xy, crossing))
        xy.setflags(write=False)
        self.vertices = xy

        # Work relative to the first vertex, then to the centroid, so the sums do not
        # cancel for a polygon far from the origin.
        origin = xy[0]
        p = xy - origin
        q = np.roll(p, -1, axis=0)
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        centroid = origin + np.sum((p + q) * cross[:, None], axis=0) / (6.0 * self.area)
        self.centroid = centroid
        self.centroid.setflags(write=False)

        p = xy - centroid
        q = np.roll(p, -1, axis=0)
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
        self.Ixx = float(np.sum((y0 * y0 + y0 * y1 + y1 * y1) * cross) / 12.0)
        self.Iyy = float(np.sum((x0 * x0 + x0 * x1 + x1 * x1) * cross) / 12.0)
        self.Ixy = float(np.sum((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * cross) / 24.0)
        self.second_moment = self.Ixx + self.Iyy

    def __repr__(self) -> str:
        return f"Polygon(n={len(self.vertices)}, area={self.area:.6g} mm^2)"

    def mass_properties(self, density: float, thickness: float) -> MassProperties:
        """Mass, centroid and polar moment of inertia of a uniform prism on this outline.

        The outline is in mm; it is converted to metres here, so every input and output
        is SI.

        Parameters
        ----------
        density : float, kg/m^3
        thickness : float, m
            Out-of-plane depth of the prism (for 2D DEM, the particle thickness).

        Returns
        -------
        MassProperties
            ``mass = rho t A`` in kg, ``centroid`` in m, ``inertia = rho t J`` in
            kg m^2 about the centroidal axis normal to the plane.
        """
        if not (density > 0 and thickness > 0):
            raise ValueError(f"density and thickness must be > 0, got {density}, {thickness}")
        rho_t = density * thickness
        return MassProperties(
            mass=rho_t * self.area * 1e-6,
            centroid=self.centroid * 1e-3,
            inertia=rho_t * self.second_moment * 1e-12,
        )
