"""Discs in a polygon: the normalised frame, the polygon raster, greedy inscribed discs, union outlines.

The study's clumps come from :func:`gsmtools.clumps.fit.fit_clump` (tolerances on shape
error). :func:`fit_discs` here, the earlier generator (inscribed discs to an area-IoU
tolerance only), is the baseline that ``bench/clump_fidelity.py`` and
``bench/clump_cost.py`` compare it with; its raster also serves the new fit.

Everything here works in the *normalised frame* of a particle: the polygon is translated
so that its area centroid is the origin and scaled so that its equivalent diameter
``d_eq = sqrt(4 A / pi)`` is 1. Lengths are then in units of ``d_eq`` and a template can be
scaled to any particle size later (:mod:`gsmtools.clumps.templates`).

Algorithm of :func:`fit_discs`
------------------------------
1. **One disc.** The disc of equal area (radius 0.5) at the centroid is tried first. If
   its area IoU with the polygon reaches the tolerance it is the body: a round sand grain
   becomes one disc (DESIGN.md section 5), and since the body's mass comes from the
   polygon, a one-disc body also has exactly the polygon's mass.
2. **Greedy inscribed discs.** Otherwise the polygon is rasterised (pixel centres tested
   exactly against the polygon, ``pixels`` pixels across its larger extent, so about
   0.005 d_eq per pixel by default) and its Euclidean distance transform is taken. The
   disc centred at the *uncovered* polygon pixel farthest from the boundary is added,
   with that distance (less half a pixel, so the disc stays inside) as its radius, until
   the raster IoU of the disc union reaches the tolerance or ``max_discs`` discs are
   placed. A candidate of radius below ``min_radius`` stops the search: discs that small
   add little area but cost contacts and neighbour-list work in the DEM (every
   remaining candidate is smaller still).
3. **Pruning.** When the tolerance is met, discs are dropped one at a time, the one
   covering the least area no other disc covers first, while the IoU stays at or above
   the tolerance: the greedy order often leaves a disc that later, larger-coverage
   neighbours have made redundant.
4. If the greedy search stops short of the tolerance, its discs are returned unpruned
   and :attr:`DiscFit.converged` is False. That happens with ``max_discs`` discs (the
   limit binds), or with fewer when the floor is reached first: then the tolerance is
   out of reach of inscribed discs of at least ``min_radius`` (with the default floor,
   typically from IoU 0.96 on for library grains). The greedy result is kept even where
   the single equal-area disc had a higher IoU, so that ``n_discs < max_discs`` means
   the tolerance was met or the floor stopped the search.

The IoU is measured on the raster of step 2 (pixel centres), for the one-disc test too.
The greedy discs are inscribed, so their union lies inside the polygon and their IoU is
the covered fraction of the polygon's area.

:func:`union_outline` gives the exact outline of a disc union (circular arcs, sampled),
so that its EI, AI and Rg can be measured with :func:`gsmtools.shapes.indexes.measure`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from gsmtools.clumps.arcs import checked_discs, free_arcs
from gsmtools.shapes.polygon import Polygon

#: Area of every polygon in the normalised frame (d_eq = 1).
NORMALISED_AREA = np.pi / 4.0


@dataclass(frozen=True)
class DiscFit:
    """Discs representing one polygon, in its normalised frame (d_eq = 1, centroid at 0).

    Attributes
    ----------
    xyr : (k, 3) ndarray of float, units of d_eq
        Disc centres ``x, y`` and radii ``r``; read-only.
    area_iou : float
        Area intersection over union of the disc union and the polygon (on the raster).
    n_discs : int
        ``k``.
    converged : bool
        Whether ``area_iou`` reached the requested tolerance.
    area : float
        Area of the normalised polygon, ``pi / 4`` exactly.
    polar_moment : float, dimensionless
        Polar second moment of area of the true polygon about its centroid, ``J / d_eq^4``.
    """

    xyr: np.ndarray
    area_iou: float
    n_discs: int
    converged: bool
    area: float
    polar_moment: float


def normalise(contour: np.ndarray) -> tuple[np.ndarray, Polygon]:
    """Move a polygon to its normalised frame: centroid at the origin, d_eq = 1.

    Parameters
    ----------
    contour : (n, 2) array_like of float, any length unit
        Closed polygon, first point not repeated (a repeated one is dropped).

    Returns
    -------
    outline : (n, 2) ndarray of float, units of d_eq
        Counter-clockwise polygon in the normalised frame.
    polygon : Polygon
        The polygon as given (validated), for its area and second moment.
    """
    polygon = Polygon(contour)
    d_eq = np.sqrt(4.0 * polygon.area / np.pi)
    return (polygon.vertices - polygon.centroid) / d_eq, polygon


def fit_discs(
    contour: np.ndarray,
    min_area_iou: float,
    max_discs: int,
    pixels: int = 200,
    min_radius: float = 0.025,
) -> DiscFit:
    """Fit the fewest overlapping discs whose union meets an area-IoU tolerance.

    The algorithm is described in this module's docstring.

    Parameters
    ----------
    contour : (n, 2) array_like of float, any length unit
        Closed simple polygon, first point not repeated.
    min_area_iou : float
        Tolerance, in (0, 1].
    max_discs : int
        Most discs of the body, >= 1.
    pixels : int, default 200
        Raster resolution: pixels across the larger extent of the polygon, >= 20.
    min_radius : float, default 0.025
        Smallest greedy disc radius, units of d_eq (a disc diameter of 0.05 d_eq).

    Returns
    -------
    DiscFit

    Raises
    ------
    ValueError
        For an invalid polygon or parameter.
    """
    if not 0.0 < min_area_iou <= 1.0:
        raise ValueError(f"min_area_iou must be in (0, 1], got {min_area_iou}")
    if max_discs < 1:
        raise ValueError(f"max_discs must be >= 1, got {max_discs}")
    if pixels < 20:
        raise ValueError(f"pixels must be >= 20, got {pixels}")
    if min_radius < 0:
        raise ValueError(f"min_radius must be >= 0, got {min_radius}")
    outline, polygon = normalise(contour)
    polar_moment = polygon.second_moment / (4.0 * polygon.area / np.pi) ** 2
    raster = PolygonRaster(outline, pixels)

    one = np.array([[0.0, 0.0, 0.5]])
    one_iou = raster.iou(one)
    if one_iou >= min_area_iou:
        best, iou = one, one_iou
    else:
        best, iou = raster.greedy(min_area_iou, max_discs, min_radius)
    best.setflags(write=False)
    return DiscFit(
        xyr=best,
        area_iou=float(iou),
        n_discs=len(best),
        converged=bool(iou >= min_area_iou),
        area=NORMALISED_AREA,
        polar_moment=float(polar_moment),
    )


class PolygonRaster:
    """A polygon sampled at pixel centres; the one place where (row, col) meets (x, y).

    Pixel ``[row, col]`` has its centre at ``origin + (col, row) * step``: rows follow +y
    (no image flip; the raster is never shown).

    Attributes
    ----------
    step : float
        Pixel size, same unit as the outline.
    origin : (2,) ndarray of float
        Centre of pixel ``[0, 0]``.
    inside : (nrow, ncol) ndarray of bool
        Pixel centres inside the polygon.
    n_inside : int
    """

    MARGIN = 2  # empty pixels around the polygon, so the distance transform sees outside

    def __init__(self, outline: np.ndarray, pixels: int, margin: float = 0.0) -> None:
        """``margin``: extra room around the polygon, same unit as ``outline``, for discs
        that reach outside it (at least :attr:`MARGIN` pixels are always kept)."""
        lo, hi = outline.min(axis=0), outline.max(axis=0)
        self.step = float((hi - lo).max()) / pixels
        pad = max(self.MARGIN, int(np.ceil(margin / self.step)))
        self.origin = lo - pad * self.step
        ncol, nrow = (np.ceil((hi - lo) / self.step).astype(int) + 2 * pad + 1).tolist()
        self.inside = scanline_fill(outline, self.origin, self.step, (nrow, ncol))
        self.n_inside = int(self.inside.sum())

    def _disc_window(self, disc: np.ndarray) -> tuple[slice, slice, np.ndarray]:
        """Rows, cols and the mask of pixel centres within one disc ``(x, y, r)``."""
        cx, cy = (disc[:2] - self.origin) / self.step
        rad = disc[2] / self.step
        nrow, ncol = self.inside.shape
        r0, r1 = max(int(np.floor(cy - rad)), 0), min(int(np.ceil(cy + rad)) + 1, nrow)
        c0, c1 = max(int(np.floor(cx - rad)), 0), min(int(np.ceil(cx + rad)) + 1, ncol)
        rr, cc = np.ogrid[r0:r1, c0:c1]
        return slice(r0, r1), slice(c0, c1), (rr - cy) ** 2 + (cc - cx) ** 2 <= rad * rad

    def iou(self, xyr: np.ndarray) -> float:
        """Area IoU of the union of discs ``xyr`` (k, 3) with the polygon."""
        union = np.zeros_like(self.inside)
        for disc in xyr:
            rows, cols, mask = self._disc_window(disc)
            union[rows, cols] |= mask
        inter = np.count_nonzero(union & self.inside)
        return inter / np.count_nonzero(union | self.inside)

    def polygon_iou(self, outline: np.ndarray) -> float:
        """Area IoU of another polygon ``outline`` (m, 2) with this one (parts off the raster are lost)."""
        other = scanline_fill(outline, self.origin, self.step, self.inside.shape)
        inter = np.count_nonzero(other & self.inside)
        return inter / np.count_nonzero(other | self.inside)

    def greedy(self, min_area_iou: float, max_discs: int, min_radius: float) -> tuple[np.ndarray, float]:
        """Inscribed discs at the farthest uncovered pixel, then pruning; ``(xyr, iou)``."""
        score = pixel_distance(self.inside) - 0.5  # pixel-centre distance, less half a pixel: inside
        score[~self.inside] = -1.0
        count = np.zeros(self.inside.shape, dtype=np.int32)
        discs: list[np.ndarray] = []
        covered = 0
        while len(discs) < max_discs and covered < min_area_iou * self.n_inside:
            at = int(np.argmax(score))
            row, col = divmod(at, score.shape[1])
            rad = score[row, col] * self.step
            if rad <= 0 or rad < min_radius:
                break
            disc = np.array([*(self.origin + np.array([col, row]) * self.step), rad])
            rows, cols, mask = self._disc_window(disc)
            covered += int(np.count_nonzero(mask & (count[rows, cols] == 0)))
            count[rows, cols] += mask
            score[rows, cols][mask] = -1.0
            discs.append(disc)
        if covered >= min_area_iou * self.n_inside:
            discs = self._prune(discs, count, covered, min_area_iou)
            covered = int(np.count_nonzero(count))
        return np.array(discs).reshape(-1, 3), covered / self.n_inside

    def _prune(
        self, discs: list[np.ndarray], count: np.ndarray, covered: int, min_area_iou: float
    ) -> list[np.ndarray]:
        """Drop discs whose unique coverage is least while the IoU stays >= tolerance.

        ``count`` (pixel coverage counts) is updated in place.
        """
        windows = [self._disc_window(d) for d in discs]
        keep = list(range(len(discs)))
        while len(keep) > 1:
            unique = [int(np.count_nonzero(mask & (count[rows, cols] == 1))) for rows, cols, mask in
                      (windows[i] for i in keep)]
            j = int(np.argmin(unique))
            if covered - unique[j] < min_area_iou * self.n_inside:
                break
            rows, cols, mask = windows[keep[j]]
            count[rows, cols] -= mask
            covered -= unique[j]
            del keep[j]
        return [discs[i] for i in keep]


def pixel_distance(mask: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance (pixels) of every True pixel of ``mask`` (h, w) to the nearest False one; 0 off it.

    SciPy's transform, deterministic. OpenCV 5.1's ``DIST_MASK_PRECISE`` (float32, within
    2e-6 pixel of this) returned one of two results for the same raster from call to call,
    which moved clump templates by up to 7e-10 d_eq, and two runs of one study sheared apart
    (tests/clumps/test_clump_fit.py). Returned as float64, (h, w).
    """
    return ndimage.distance_transform_edt(mask)


def scanline_fill(outline: np.ndarray, origin: np.ndarray, step: float, shape: tuple[int, int]) -> np.ndarray:
    """Pixel centres inside a polygon (even-odd rule, half-open in y), (nrow, ncol) bool.

    Every crossing of a pixel row's centre line with an edge flips inside/outside for the
    pixel centres at or right of it; a running parity along the row gives the fill.
    """
    nrow, ncol = shape
    p = (outline - origin) / step  # pixel units: col, row
    q = np.roll(p, -1, axis=0)
    lo, hi = np.minimum(p[:, 1], q[:, 1]), np.maximum(p[:, 1], q[:, 1])
    first = np.clip(np.ceil(lo), 0, nrow).astype(np.int64)  # rows y with lo <= y < hi
    last = np.clip(np.ceil(hi), 0, nrow).astype(np.int64)
    count = last - first
    edge = np.repeat(np.arange(len(p)), count)
    y = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) + first[edge]
    a, b = p[edge], q[edge]
    x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])  # count > 0: b_y != a_y
    ends = np.clip(np.ceil(x), 0, ncol).astype(np.int64)  # first pixel centre at or right of x
    flips = np.bincount(y * (ncol + 1) + ends, minlength=nrow * (ncol + 1)).reshape(nrow, ncol + 1)
    return (np.cumsum(flips, axis=1)[:, :ncol] % 2).astype(bool)


def union_outline(xyr: np.ndarray, spacing: float = 0.005) -> np.ndarray:
    """Outer outline of a union of discs, sampled along its circular arcs.

    On every circle the arcs not covered by another disc are found analytically; each
    arc ends where another circle's free arc begins, so the arcs chain into closed
    loops. The loop of largest area is the outline (holes run clockwise and have
    negative area; of a union in several pieces the largest piece is taken).

    Parameters
    ----------
    xyr : (k, 3) array_like of float
        Disc centres and radii, any length unit, radii > 0.
    spacing : float, default 0.005
        Largest distance between consecutive outline points, same unit as ``xyr``.

    Returns
    -------
    (m, 2) ndarray of float
        Counter-clockwise closed outline, first point not repeated.
    """
    return outer_outline(xyr, spacing)[0]


def outer_outline(xyr: np.ndarray, spacing: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """:func:`union_outline`, and which discs have an arc on it.

    A disc with no arc on the outer outline can be dropped without changing the outline
    (its circle is covered by the other discs, or borders a hole only).

    Returns
    -------
    outline : (m, 2) ndarray of float
        As :func:`union_outline`.
    on_outline : (k,) ndarray of bool
        Whether disc ``i`` contributes an arc to ``outline``.
    """
    xyr = checked_discs(xyr)
    arcs = free_arcs(xyr)
    starts = np.array([_point(xyr[i], s) for i, s, _ in arcs])
    owner = np.array([i for i, _, _ in arcs])
    follow = []
    for i, _, e in arcs:
        gap = np.linalg.norm(starts - _point(xyr[i], e), axis=1)
        gap[owner == i] = np.inf  # a free arc ends where another circle takes over
        follow.append(int(np.argmin(gap)) if np.isfinite(gap).any() else -1)
    best, best_area, best_owners, seen = None, -np.inf, [], set()
    for first in range(len(arcs)):
        if first in seen:
            continue
        loop, owners, a = [], [], first
        while a not in seen and a >= 0:
            seen.add(a)
            i, s, e = arcs[a]
            n = max(2, int(np.ceil((e - s) * xyr[i, 2] / spacing)))
            t = s + (e - s) * np.arange(n) / n  # the end point is the next arc's start
            loop.append(xyr[i, :2] + xyr[i, 2] * np.column_stack([np.cos(t), np.sin(t)]))
            owners.append(i)
            a = follow[a]
        pts = np.concatenate(loop)
        nxt = np.roll(pts, -1, axis=0)
        area = 0.5 * np.sum(pts[:, 0] * nxt[:, 1] - nxt[:, 0] * pts[:, 1])
        if area > best_area:
            best, best_area, best_owners = pts, area, owners
    on_outline = np.zeros(len(xyr), dtype=bool)
    on_outline[best_owners] = True
    return best, on_outline


def _point(disc: np.ndarray, angle: float) -> np.ndarray:
    return disc[:2] + disc[2] * np.array([np.cos(angle), np.sin(angle)])
