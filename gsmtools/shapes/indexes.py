"""Shape indexes of particle contours: size, Feret extents, EI, AI, Rg (paper Eqs. 3-12).

The indexes work on batches: ``(B, M, 2)`` arrays of contours resampled to uniform arc
length, counter-clockwise, in mm (see :class:`~gsmtools.shapes.batch.ContourBatch`).
:func:`measure` runs the whole chain on ragged contours."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gsmtools.shapes.batch import ContourBatch
from gsmtools.shapes.fourier import FourierSeries

MEASURE_KEYS = ("size", "feret_min", "feret_max", "area", "perimeter", "EI", "AI", "Rg")


@dataclass(frozen=True)
class ShapeIndexSettings:
    """Knobs of the shape indexes.

    Parameters
    ----------
    resample_points : int, default 256
        ``M``, points per contour after uniform arc-length resampling; >= 16.
    ai_harmonics : int, default 10
        ``N`` of the Fourier series for the angularity index (Eqs. 5-9); the paper does
        not give it. AI of Eq. 11 is zero for any curve whose tangent turns monotonically,
        so a convex outline scores only through the tangent reversals that the truncated
        series makes where the curvature changes abruptly (ringing at a corner, or at the
        joint of a straight side and a rounded corner); ``N`` sets how that ringing is
        resolved. Measured with M = 256 on a side-2 square: ellipse 0, rounded square
        with corner radius 0.25 / 0.15 / 0.05 of the side 0.054 / 0.25 / 0.50, square
        0.53, five-pointed star 2.21: each class apart by a wide margin and AI rising
        with corner sharpness. Why 10:

        * N <= 4 gives 0 for every convex shape (no separation from the ellipse).
        * For a square only the harmonics 1, 3, 5, 7, ... exist, alternately turning
          with the contour (1, 5, 9, 13) and against it (3, 7, 11, 15). Stopping after a
          co-rotating one (N = 5-6, 9-10, 13-14) orders AI by corner sharpness; stopping
          after a counter-rotating one (N = 7-8, 11-12, 15-16) does not: there a square
          scores below a rounded square.
        * Pixel noise: the outline of a digitised disc 30-60 px across scores 0 up to
          N = 12, 0.01 (40 px) at N = 14 and 0.1-1.4 from N = 15 on.

        N = 10 is thus the finest truncation of the ordering family with a margin of
        pixel-noise immunity; N = 6 would separate the classes less.
    ai_increments : int, default 640
        ``w`` of Eq. 11, the number of equal steps of ``phi`` at which the gradient
        direction is sampled; must be >= 8 ``N`` so that every period of the ``N``-th
        harmonic gets at least 8 samples and no tangent reversal is stepped over. The
        sum in Eq. 11 misses the tips of the reversals between samples, and how much it
        misses depends on where the ``phi`` grid falls, i.e. on the starting point and
        orientation of the contour: with 64 samples per period of the 10th harmonic a
        rotated, rescaled, re-started contour keeps AI within 3e-4 (relative), against
        2.4e-3 with ``w = 320`` and a few % low with ``w = 80``.
    rg_harmonics : int, default 16
        ``N`` of the smooth contour for roughness (Eq. 12), the paper's value.

    Raises
    ------
    ValueError
        If a value is out of range: each ``harmonics`` must be in [1, M/2), and
        ``ai_increments >= 8 * ai_harmonics``.
    """

    resample_points: int = 256
    ai_harmonics: int = 10
    ai_increments: int = 640
    rg_harmonics: int = 16

    def __post_init__(self) -> None:
        for name in ("resample_points", "ai_harmonics", "ai_increments", "rg_harmonics"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or isinstance(value, bool):
                raise ValueError(f"{name} must be an int, got {value!r}")
        m = self.resample_points
        if m < 16:
            raise ValueError(f"resample_points must be >= 16, got {m}")
        for name in ("ai_harmonics", "rg_harmonics"):
            value = getattr(self, name)
            if not 1 <= value < m / 2:
                raise ValueError(f"{name} must be in [1, resample_points/2 = {m / 2}), got {value}")
        if self.ai_increments < 8 * self.ai_harmonics:
            raise ValueError(
                f"ai_increments must be >= 8 * ai_harmonics = {8 * self.ai_harmonics}, "
                f"got {self.ai_increments}"
            )


def _as_xy(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contiguous x and y, (B, M) each, from (B, M, 2) points."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 2 or points.shape[1] < 3:
        raise ValueError(f"expected (B, M, 2) points with M >= 3, got shape {points.shape}")
    return np.ascontiguousarray(points[..., 0]), np.ascontiguousarray(points[..., 1])


def _next(a: np.ndarray) -> np.ndarray:
    """The next sample along each closed contour, (B, M) -> (B, M)."""
    return np.concatenate([a[:, 1:], a[:, :1]], axis=1)


def elongation(points: np.ndarray) -> np.ndarray:
    """Elongation index EI = D_minor / D_major (Eqs. 3-4).

    The fabric tensor ``Omega_ij = (1/L) sum_k l_k T_i^k T_j^k`` of the edge unit normals
    ``T^k`` weighted by edge length ``l_k`` gives the principal axes (its eigenvectors);
    ``D`` along each axis is the extent of the contour projected on it. EI takes the
    smaller over the larger extent, so it lies in (0, 1]. Where the fabric is isotropic
    (a circle, a square, any regular polygon) the axes are arbitrary, and EI is only as
    well defined as the shape makes it (1 for a circle or a square).

    Parameters
    ----------
    points : (B, M, 2) array_like of float, mm
        Closed contours, first point not repeated.

    Returns
    -------
    (B,) ndarray of float, dimensionless
    """
    x, y = _as_xy(points)
    ex, ey = _next(x) - x, _next(y) - y
    length = np.sqrt(ex * ex + ey * ey)
    inv = np.divide(1.0, length, out=np.zeros_like(length), where=length > 0)
    # l T T^T with T = (ey, -ex) / l is (ey^2, -ex ey, ex^2) / l; 1/L does not move the axes.
    o11 = np.einsum("bm,bm,bm->b", ey, ey, inv)
    o22 = np.einsum("bm,bm,bm->b", ex, ex, inv)
    o12 = -np.einsum("bm,bm,bm->b", ex, ey, inv)
    alpha = 0.5 * np.arctan2(2.0 * o12, o11 - o22)
    c, s = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    u = x * c + y * s
    v = y * c - x * s
    du = u.max(axis=1) - u.min(axis=1)
    dv = v.max(axis=1) - v.min(axis=1)
    return np.minimum(du, dv) / np.maximum(du, dv)


def _angularity(series: FourierSeries, harmonics: int, increments: int) -> np.ndarray:
    phi = 2.0 * np.pi * np.arange(increments) / increments
    grad = series.derivative(phi, harmonics)
    theta = np.arctan2(grad[..., 1], grad[..., 0])
    step = np.diff(theta, axis=1, append=theta[:, :1])
    step -= 2.0 * np.pi * np.rint(step / (2.0 * np.pi))  # wrapped to [-pi, pi]
    # sum |d theta| >= |sum d theta| = 2 pi for a closed CCW curve: below 0 is round-off
    return np.maximum(np.abs(step).sum(axis=1) / (2.0 * np.pi) - 1.0, 0.0)


def angularity(points: np.ndarray, harmonics: int, increments: int) -> np.ndarray:
    """Angularity index AI (Eqs. 5-11).

    The gradient direction ``theta = atan2(y'(phi), x'(phi))`` of the Fourier series
    truncated at ``harmonics`` is sampled at ``increments`` equal steps of ``phi`` over
    the closed contour; each step is wrapped to [-pi, pi] (the unwrapping) and
    ``AI = (1 / 2 pi) sum |d theta| - 1``. AI is 0 for any curve whose tangent turns
    monotonically and grows with every turn-back of the tangent.

    Parameters
    ----------
    points : (B, M, 2) array_like of float, mm
        Counter-clockwise contours resampled to uniform arc length.
    harmonics : int
        ``N``, < M / 2.
    increments : int
        ``w``, number of samples of ``theta``.

    Returns
    -------
    (B,) ndarray of float, dimensionless, >= 0 up to rounding
    """
    return _angularity(FourierSeries.from_points(points), harmonics, increments)


def _roughness(x: np.ndarray, y: np.ndarray, series: FourierSeries, harmonics: int) -> np.ndarray:
    m = x.shape[1]
    smooth = series.evaluate(2.0 * np.pi * np.arange(m) / m, harmonics)
    sx, sy = smooth[..., 0], smooth[..., 1]
    x1, y1, sx1, sy1 = _next(x), _next(y), _next(sx), _next(sy)
    drx, dry, dsx, dsy = x1 - x, y1 - y, sx1 - sx, sy1 - sy
    wx, wy = sx - x, sy - y
    # Quadrilateral r0 r1 s1 s0 by the diagonal form of the shoelace formula.
    quad = 0.5 * np.abs((sx1 - x) * (sy - y1) - (sy1 - y) * (sx - x1))
    # Where the segments cross at X = r0 + t dr = s0 + u ds, t and u in [0, 1], the
    # region is two triangles meeting at X: r0 X s0 and r1 X s1 (similar, ratio t : 1-t).
    den = drx * dsy - dry * dsx
    safe = np.where(den != 0, den, 1.0)
    t = (wx * dsy - wy * dsx) / safe
    u = (wx * dry - wy * drx) / safe
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    # Triangle r0 X s0 has area (t/2)|dr x w|; r1 X s1 has ((1 - t)/2)|dr x (s1 - r1)|.
    tri0 = t * np.abs(drx * wy - dry * wx)
    tri1 = (1 - t) * np.abs(drx * (sy1 - y1) - dry * (sx1 - x1))
    tri = 0.5 * (tri0 + tri1)
    dev = np.where(crossing, tri, quad).sum(axis=1)
    area = 0.5 * np.sum((x - x[:, :1]) * dry - (y - y[:, :1]) * drx, axis=1)
    perim = np.sqrt(drx * drx + dry * dry).sum(axis=1)
    return np.sqrt(np.pi / area) / perim * dev


def roughness(points: np.ndarray, harmonics: int = 16) -> np.ndarray:
    """Roughness Rg (Eq. 12).

    The smooth contour is the Fourier series truncated at ``harmonics``, evaluated at the
    same ``phi`` as the real points. For each microunit ``i -> i+1`` the deviation area
    ``A_i`` is the quadrilateral ``r_i r_{i+1} s_{i+1} s_i`` where the real and smooth
    segments do not cross, and the two triangles meeting at the crossing point where they
    do. ``Rg = sqrt(pi / A_p) (1 / L_p) sum A_i`` with ``A_p``, ``L_p`` of the real
    (resampled) contour.

    Parameters
    ----------
    points : (B, M, 2) array_like of float, mm
        Counter-clockwise contours resampled to uniform arc length.
    harmonics : int, default 16
        ``N`` of the smooth contour, < M / 2.

    Returns
    -------
    (B,) ndarray of float, dimensionless
    """
    x, y = _as_xy(points)
    return _roughness(x, y, FourierSeries.from_points(points), harmonics)


def equivalent_diameter(area: np.ndarray) -> np.ndarray:
    """Diameter of the disc of equal area, ``sqrt(4 A / pi)``.

    Parameters
    ----------
    area : (B,) array_like of float, mm^2

    Returns
    -------
    (B,) ndarray of float, mm
    """
    return np.sqrt(4.0 * np.asarray(area, dtype=np.float64) / np.pi)


def _directions(angle: np.ndarray) -> np.ndarray:
    """Unit vectors of ``angle`` (..., D) as float32 rows, (..., D, 2)."""
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1).astype(np.float32)


def _extreme(proj: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Maximum along ``axis`` and where it is."""
    at = np.expand_dims(proj.argmax(axis=axis), axis)
    return np.take_along_axis(proj, at, axis).squeeze(axis), at.squeeze(axis)


def _window_support(
    xy: np.ndarray,
    rows: np.ndarray,
    start: np.ndarray,
    stop: np.ndarray,
    angle: np.ndarray,
    chunk: int = 256,
) -> tuple[np.ndarray, np.ndarray]:
    """Support value and support vertex of contours ``rows`` along their own directions.

    For row ``r`` only vertices ``start[r] .. stop[r]`` (counter-clockwise, cyclic,
    inclusive) of contour ``rows[r]`` are searched, along ``angle[r]`` (F,). Returns
    ``(value, index)``, both (R, F).
    """
    m = xy.shape[1]
    length = (stop - start) % m + 1
    basis = _directions(angle)
    value, index = np.empty(angle.shape), np.empty(angle.shape, np.intp)
    for first in range(0, len(rows), chunk):
        part = slice(first, first + chunk)
        width = int(length[part].max())
        j = (start[part, None] + np.minimum(np.arange(width), length[part, None] - 1)) % m
        pts = xy[rows[part, None], j].transpose(0, 2, 1)
        value[part], at = _extreme(basis[part] @ pts, axis=2)
        index[part] = np.take_along_axis(j, at, axis=1)
    return value, index


def feret_diameters(points: np.ndarray, directions: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Minimum and maximum caliper (Feret) diameters.

    1. Support points (extreme vertices) and widths over ``directions`` equal steps
       ``delta = pi / directions`` of the circle (both jaws of every caliper).
    2. Around each of the 3 narrowest and 2 widest coarse directions ``j``, only the
       vertices between the support points of ``j - 1`` and ``j + 1`` can be extreme (on
       a simple polygon the hull vertices keep their order along the contour), so the
       refinement is cheap. The maximum is re-sampled at 9 directions over +-delta/2;
       the width is smooth there, so it ends exact to a relative ``1 - cos(delta/16)``
       (2e-5). The minimum is re-sampled at 17 directions over +-delta.
    3. The minimum lies at the normal of a convex-hull edge, and consecutive fine support
       points span such edges: the width is evaluated exactly at the normal of every
       chord between consecutive fine support points on both jaws. That is exact
       unless a hull vertex is skipped between two fine directions (a corner sharper
       than ``delta / 8``), then off by at most its distance from the chord.

    Exact for the polygon given unless its narrowest (widest) direction lies more than
    one coarse step away from the 3 narrowest (2 widest) coarse samples; on 2000 random
    lumpy contours the worst errors against an exact convex-hull caliper were 1.1e-3
    (minimum; median error 0) and 2e-5 (maximum). Projections are float32 on centred coordinates
    (relative error about 1e-7).

    Parameters
    ----------
    points : (B, M, 2) array_like of float, mm
        Closed counter-clockwise contours, e.g. resampled to uniform arc length (then
        a sharp corner may be cut by up to half the sample spacing).
    directions : int, default 32

    Returns
    -------
    feret_min, feret_max : (B,) ndarray of float, mm
    """
    x, y = _as_xy(points)
    x = x - x.mean(axis=1, keepdims=True)
    y = y - y.mean(axis=1, keepdims=True)
    xy = np.stack([x, y], axis=-1).astype(np.float32)
    xy_rows = np.stack([x, y], axis=1).astype(np.float32)
    n, d = len(xy), directions
    delta = np.pi / d
    support, where = np.empty((n, 2 * d)), np.empty((n, 2 * d), np.intp)
    basis = _directions(delta * np.arange(2 * d))
    for first in range(0, n, 64):
        part = slice(first, first + 64)
        support[part], where[part] = _extreme(basis @ xy_rows[part], axis=2)
    coarse = support[:, :d] + support[:, d:]

    def widths(j: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        rows = np.repeat(np.arange(n), len(j) // n)
        total, vertices = np.zeros(angle.shape), []
        for jaw in (0, d):  # the two jaws of the caliper, pi apart
            lo = where[rows, (j - 1 + jaw) % (2 * d)]
            hi = where[rows, (j + 1 + jaw) % (2 * d)]
            value, index = _window_support(xy, rows, lo, hi, angle + jaw * delta)
            total += value
            vertices.append(index)
        return total, vertices

    order = np.argsort(coarse, axis=1)
    j = order[:, -2:].ravel()
    wide, _ = widths(j, delta * j[:, None] + np.linspace(-delta / 2, delta / 2, 9))

    j = order[:, :3].ravel()
    rows = np.repeat(np.arange(n), 3)
    centre = delta * j[:, None]
    fine = centre + np.linspace(-delta, delta, 17)
    narrow, vertices = widths(j, fine)
    chords = []
    for index in vertices:
        dx = x[rows[:, None], index[:, 1:]] - x[rows[:, None], index[:, :-1]]
        dy = y[rows[:, None], index[:, 1:]] - y[rows[:, None], index[:, :-1]]
        normal = np.where((dx == 0) & (dy == 0), fine[:, 1:], np.arctan2(-dx, dy))
        # The same caliper modulo pi, brought next to the coarse direction.
        chords.append(centre + np.mod(normal - centre + np.pi / 2, np.pi) - np.pi / 2)
    exact, _ = widths(j, np.concatenate(chords, axis=1))
    narrow = np.minimum(narrow.min(axis=1), exact.min(axis=1)).reshape(n, 3)
    feret_min = np.minimum(narrow.min(axis=1), coarse.min(axis=1))
    feret_max = np.maximum(wide.max(axis=1).reshape(n, 2).max(axis=1), coarse.max(axis=1))
    return feret_min, feret_max


def measure(
    contours: Sequence[np.ndarray], settings: ShapeIndexSettings = ShapeIndexSettings()
) -> dict[str, np.ndarray]:
    """All shape indexes of a ragged batch of contours.

    Parameters
    ----------
    contours : sequence of (n_b, 2) array_like of float, mm
        Closed polygons, >= 3 points each, any orientation, first point not repeated
        (a repeated one is dropped). They are made counter-clockwise and resampled to
        ``settings.resample_points`` points for the Feret extents, EI, AI and Rg.
    settings : ShapeIndexSettings

    Returns
    -------
    dict of str to (B,) ndarray of float
        ``"size"`` equivalent diameter (mm), ``"area"`` (mm^2) and ``"perimeter"``
        (mm) of the given polygons; ``"feret_min"``, ``"feret_max"`` (mm) of the
        resampled ones (a sharp corner is cut by up to half a sample spacing); and the
        dimensionless ``"EI"``, ``"AI"``, ``"Rg"``.

    Raises
    ------
    ValueError
        For a contour with a non-finite coordinate, fewer than 3 points or zero area;
        the message names its index.
    """
    batch = ContourBatch(contours)
    if not len(batch):
        return {key: np.empty(0) for key in MEASURE_KEYS}
    points = batch.resample(settings.resample_points)
    x, y = _as_xy(points)
    series = FourierSeries.from_points(points)
    feret_min, feret_max = feret_diameters(points)
    return {
        "size": equivalent_diameter(batch.area),
        "feret_min": feret_min,
        "feret_max": feret_max,
        "area": batch.area,
        "perimeter": batch.perimeter,
        "EI": elongation(points),
        "AI": _angularity(series, settings.ai_harmonics, settings.ai_increments),
        "Rg": _roughness(x, y, series, settings.rg_harmonics),
    }
