"""Shape indexes of particle contours: size, Feret extents, EI, AI, Rg (paper Eqs. 3-12).

Everything works on batches: ``(B, M, 2)`` arrays of contours resampled to uniform arc
length (counter-clockwise, in mm) for EI, AI and Rg, and a
:class:`~gsmtools.shapes.batch.ContourBatch` of the original vertices for the Feret
extents. :func:`measure` runs the whole chain on ragged contours.
"""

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


def _as_points(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 2 or points.shape[1] < 3:
        raise ValueError(f"expected (B, M, 2) points with M >= 3, got shape {points.shape}")
    return points


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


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
    points = _as_points(points)
    edge = np.roll(points, -1, axis=1) - points
    length = np.hypot(edge[..., 0], edge[..., 1])
    # l T T^T with T = (ey, -ex) / l is (ey^2, -ex ey, ex^2) / l; 1/L does not move the axes.
    inv = np.divide(1.0, length, out=np.zeros_like(length), where=length > 0)
    o11 = np.sum(edge[..., 1] ** 2 * inv, axis=1)
    o22 = np.sum(edge[..., 0] ** 2 * inv, axis=1)
    o12 = -np.sum(edge[..., 0] * edge[..., 1] * inv, axis=1)
    alpha = 0.5 * np.arctan2(2.0 * o12, o11 - o22)
    axes = np.stack([np.cos(alpha), np.sin(alpha), -np.sin(alpha), np.cos(alpha)], axis=1)
    proj = np.einsum("bmc,bac->bma", points, axes.reshape(-1, 2, 2))
    extent = proj.max(axis=1) - proj.min(axis=1)
    return extent.min(axis=1) / extent.max(axis=1)


def angularity(points: np.ndarray, harmonics: int, increments: int) -> np.ndarray:
    """Angularity index AI (Eqs. 5-11).

    The gradient direction ``theta = atan2(y'(phi), x'(phi))`` of the Fourier series
    truncated at ``harmonics`` is sampled at ``increments`` equal steps of ``phi`` over
    the closed contour; each step is wrapped to (-pi, pi] and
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
    series = FourierSeries.from_points(_as_points(points))
    phi = 2.0 * np.pi * np.arange(increments) / increments
    grad = series.derivative(phi, harmonics)
    theta = np.arctan2(grad[..., 1], grad[..., 0])
    step = np.roll(theta, -1, axis=1) - theta
    step = np.pi - np.mod(np.pi - step, 2.0 * np.pi)  # wrapped to (-pi, pi]
    return np.sum(np.abs(step), axis=1) / (2.0 * np.pi) - 1.0


def _deviation_areas(real: np.ndarray, smooth: np.ndarray) -> np.ndarray:
    """Area between real segment r_i r_{i+1} and smooth segment s_i s_{i+1}, (B, M)."""
    r0, s0 = real, smooth
    r1, s1 = np.roll(real, -1, axis=1), np.roll(smooth, -1, axis=1)
    dr, ds, w = r1 - r0, s1 - s0, s0 - r0
    # Quadrilateral r0 r1 s1 s0 by the diagonal form of the shoelace formula.
    quad = 0.5 * np.abs(_cross(s1 - r0, s0 - r1))
    # The segments cross at X = r0 + t dr = s0 + u ds with t, u in [0, 1]: two triangles.
    den = _cross(dr, ds)
    safe = np.where(den != 0, den, 1.0)
    t = _cross(w, ds) / safe
    u = _cross(w, dr) / safe
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    x = r0 + t[..., None] * dr
    tri = 0.5 * (np.abs(_cross(r0 - x, s0 - x)) + np.abs(_cross(r1 - x, s1 - x)))
    return np.where(crossing, tri, quad)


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
    points = _as_points(points)
    m = points.shape[1]
    smooth = FourierSeries.from_points(points).evaluate(2.0 * np.pi * np.arange(m) / m, harmonics)
    nxt = np.roll(points, -1, axis=1)
    area = 0.5 * np.sum(_cross(points - points[:, :1], nxt - points[:, :1]), axis=1)
    length = np.sum(np.hypot(*(nxt - points).transpose(2, 0, 1)), axis=1)
    return np.sqrt(np.pi / area) / length * np.sum(_deviation_areas(points, smooth), axis=1)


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


def feret_diameters(batch: ContourBatch, directions: int = 180) -> tuple[np.ndarray, np.ndarray]:
    """Minimum and maximum caliper (Feret) diameters of the original vertices.

    Widths are taken over ``directions`` equally spaced directions in [0, pi). The
    maximum is then exact to a relative ``1 - cos(pi / 2 directions)`` (4e-5 for 180);
    the minimum sits at a kink of the width function, so it is refined with another
    ``directions + 1`` samples over +-1 coarse step around the coarse best, leaving a relative
    error of about ``pi / directions^2`` (1e-4 for 180) of the maximum.

    Parameters
    ----------
    batch : ContourBatch
        Contours in mm.
    directions : int, default 180

    Returns
    -------
    feret_min, feret_max : (B,) ndarray of float, mm
    """
    step = np.pi / directions
    coarse = step * np.arange(directions)
    width = _widths(batch, np.broadcast_to(coarse, (len(batch), directions)))
    best = coarse[np.argmin(width, axis=1)]
    fine = best[:, None] + np.linspace(-step, step, directions + 1)[None, :]
    return _widths(batch, fine).min(axis=1), width.max(axis=1)


def _widths(batch: ContourBatch, angle: np.ndarray, chunk_points: int = 1 << 14) -> np.ndarray:
    """Caliper widths of each contour along its own directions ``angle``: (B, D) -> (B, D)."""
    out = np.empty(angle.shape)
    ends = batch.offsets + batch.lengths
    first = 0
    while first < len(batch):
        # Whole contours per chunk, about chunk_points vertices (at least one contour).
        last = max(first + 1, int(np.searchsorted(ends, batch.offsets[first] + chunk_points)))
        lo, hi = batch.offsets[first], ends[last - 1]
        local = batch.offsets[first:last] - lo
        owner = np.repeat(np.arange(last - first), batch.lengths[first:last])
        pts = batch.points[lo:hi]
        ang = angle[first:last][owner]
        proj = pts[:, :1] * np.cos(ang) + pts[:, 1:] * np.sin(ang)
        out[first:last] = np.maximum.reduceat(proj, local) - np.minimum.reduceat(proj, local)
        first = last
    return out


def measure(
    contours: Sequence[np.ndarray], settings: ShapeIndexSettings = ShapeIndexSettings()
) -> dict[str, np.ndarray]:
    """All shape indexes of a ragged batch of contours.

    Parameters
    ----------
    contours : sequence of (n_b, 2) array_like of float, mm
        Closed polygons, >= 3 points each, any orientation, first point not repeated
        (a repeated one is dropped). They are made counter-clockwise and resampled to
        ``settings.resample_points`` points for EI, AI and Rg.
    settings : ShapeIndexSettings

    Returns
    -------
    dict of str to (B,) ndarray of float
        ``"size"`` equivalent diameter (mm), ``"feret_min"``, ``"feret_max"`` (mm),
        ``"area"`` (mm^2), ``"perimeter"`` (mm) of the given polygons, and the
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
    feret_min, feret_max = feret_diameters(batch)
    return {
        "size": equivalent_diameter(batch.area),
        "feret_min": feret_min,
        "feret_max": feret_max,
        "area": batch.area,
        "perimeter": batch.perimeter,
        "EI": elongation(points),
        "AI": angularity(points, settings.ai_harmonics, settings.ai_increments),
        "Rg": roughness(points, settings.rg_harmonics),
    }
