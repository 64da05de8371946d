"""A seeded random model of particle outlines: elongation, angularity, roughness, size.

One outline is made in four steps:

1. a random convex polygon with 5 to 9 corners (angles jittered about a regular
   polygon, radii in [0.75, 1]) is shrunk by the factor ``angularity`` and dilated by a
   disc of radius ``1 - angularity`` (a Minkowski sum): ``angularity = 1`` keeps sharp
   corners, ``0`` gives a circle, values between round the corners with a radius of
   that fraction of the particle's radius;
2. the body is turned to its principal axes (second moments of area) and its minor
   axis scaled so that the ratio of the extents along the axes is the drawn elongation
   b/a (normal, ``elongation_mean`` +- ``elongation_sd``, clipped to [0.3, 1]);
3. random-phase radial Fourier noise of harmonics 8 to 32 (amplitude falling as 1/k)
   with relative RMS ``roughness`` is added about the centroid;
4. the outline is scaled to an equivalent diameter (diameter of the disc of equal
   area) drawn from a log-normal law of mean ``size_mm_mean`` and standard deviation
   ``size_mm_sd``, and turned to a uniform random orientation.

Outlines are closed counter-clockwise polygons in mm, centroid at the origin, resampled
to uniform arc length, last vertex not repeated.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from gsmtools.shapes.indexes import measure
from gsmtools.shapes.polygon import Polygon, ensure_ccw, resample_by_arclength

_HARMONICS = np.arange(8, 33)
_ARC_POINTS = 24  # points per rounded corner before resampling
_ELONGATION_CLIP = (0.3, 1.0)


@dataclass(frozen=True)
class ShapeModel:
    """Statistical model of particle outlines of one material.

    Parameters
    ----------
    size_mm_mean, size_mm_sd : float
        Mean and standard deviation of the equivalent diameter, mm (log-normal).
    elongation_mean, elongation_sd : float
        Mean and standard deviation of the target elongation b/a, in (0, 1].
    angularity : float
        Sharpness of corners in [0, 1]: 1 sharp polygon corners, 0 fully rounded.
    roughness : float
        Relative RMS amplitude of the high-frequency radial noise, in [0, 0.1].
    """

    size_mm_mean: float
    size_mm_sd: float
    elongation_mean: float
    elongation_sd: float
    angularity: float
    roughness: float

    def __post_init__(self) -> None:
        checks = [
            (self.size_mm_mean > 0, "size_mm_mean must be > 0"),
            (0 <= self.size_mm_sd < self.size_mm_mean, "size_mm_sd must be in [0, size_mm_mean)"),
            (0 < self.elongation_mean <= 1, "elongation_mean must be in (0, 1]"),
            (0 <= self.elongation_sd <= 0.5, "elongation_sd must be in [0, 0.5]"),
            (0 <= self.angularity <= 1, "angularity must be in [0, 1]"),
            (0 <= self.roughness <= 0.1, "roughness must be in [0, 0.1]"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f"{message}, got {self}")

    def sample(self, rng: np.random.Generator, n: int, n_vertices: int = 192) -> list[np.ndarray]:
        """Draw ``n`` outlines.

        Parameters
        ----------
        rng : numpy.random.Generator
        n : int
            Number of outlines.
        n_vertices : int
            Vertices per outline.

        Returns
        -------
        list of (n_vertices, 2) ndarray of float, mm
            Closed CCW polygons, centroid at the origin.
        """
        sigma2 = np.log1p((self.size_mm_sd / self.size_mm_mean) ** 2)
        sizes = rng.lognormal(np.log(self.size_mm_mean) - sigma2 / 2, np.sqrt(sigma2), n)
        ratios = np.clip(rng.normal(self.elongation_mean, self.elongation_sd, n), *_ELONGATION_CLIP)
        return [self._one(rng, d, e, n_vertices) for d, e in zip(sizes, ratios)]

    def _one(self, rng: np.random.Generator, diameter: float, ratio: float, n_vertices: int) -> np.ndarray:
        xy = _rounded_polygon(rng, self.angularity)
        xy = _stretch(xy, ratio)
        xy = resample_by_arclength(xy, n_vertices)
        xy = _roughen(rng, xy, self.roughness)
        body = Polygon(xy)
        xy = (xy - body.centroid) * (diameter / np.sqrt(4 * body.area / np.pi))
        phi = rng.uniform(0, 2 * np.pi)
        rot = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        return ensure_ccw(xy @ rot.T)


def mean_ei(model: ShapeModel, seed: int, n: int = 400) -> float:
    """Mean EI (paper Eq. 4) of ``n`` outlines drawn from ``model`` with ``seed``."""
    return float(measure(model.sample(np.random.default_rng(seed), n))["EI"].mean())


def tune_to_mean_ei(model: ShapeModel, target_ei: float, seed: int = 0, n: int = 400, tol: float = 0.002) -> ShapeModel:
    """The model with ``elongation_mean`` set so that its outlines' mean EI is ``target_ei``.

    Bisection on ``elongation_mean`` in [0.3, 1] with common random numbers (every trial
    draws its ``n`` outlines with the same ``seed``), which makes the mean EI a monotone
    function of the knob; stops when it is within ``tol`` of the target.

    Parameters
    ----------
    model : ShapeModel
        Everything but ``elongation_mean`` is kept.
    target_ei : float
        Wanted mean EI, in (0.3, 1) (paper: 0.8807 cobble, 0.9183 sand).
    seed : int
        Seed of the trial outlines.
    n : int
        Outlines per trial.
    tol : float
        Tolerance on the mean EI.

    Returns
    -------
    ShapeModel

    Raises
    ------
    ValueError
        If the target cannot be reached with the model's other knobs.
    """
    lo, hi = _ELONGATION_CLIP[0], 1.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        trial = dataclasses.replace(model, elongation_mean=mid)
        got = mean_ei(trial, seed, n)
        if abs(got - target_ei) <= tol:
            return trial
        lo, hi = (mid, hi) if got < target_ei else (lo, mid)
    raise ValueError(f"mean EI {target_ei} is out of reach of {model} (closest {got:.4f} at elongation_mean {mid:.4f})")


def _rounded_polygon(rng: np.random.Generator, angularity: float) -> np.ndarray:
    """Convex k-gon of unit size shrunk by ``angularity``, dilated by ``1 - angularity``."""
    k = int(rng.integers(5, 10))
    angles = (np.arange(k) + rng.uniform(-0.35, 0.35, k)) * 2 * np.pi / k + rng.uniform(0, 2 * np.pi)
    corners = angularity * np.column_stack([np.cos(angles), np.sin(angles)]) * rng.uniform(0.75, 1.0, (k, 1))
    corners = corners[ConvexHull(corners).vertices] if angularity > 0 else corners[:1]
    radius = 1.0 - angularity
    if radius == 0:
        return corners
    m = len(corners)
    if m == 1:
        t = np.linspace(0, 2 * np.pi, 4 * _ARC_POINTS, endpoint=False)
        return corners[0] + radius * np.column_stack([np.cos(t), np.sin(t)])
    edges = np.roll(corners, -1, axis=0) - corners
    normal_angle = np.arctan2(-edges[:, 0], edges[:, 1])  # outward normals of the CCW edges
    points = []
    for i in range(m):
        start = normal_angle[i - 1]
        stop = start + (normal_angle[i] - start) % (2 * np.pi)
        t = np.linspace(start, stop, _ARC_POINTS)
        points.append(corners[i] + radius * np.column_stack([np.cos(t), np.sin(t)]))
    return np.vstack(points)


def _stretch(xy: np.ndarray, ratio: float) -> np.ndarray:
    """Scale ``xy`` along its minor principal axis so that minor/major extent = ``ratio``."""
    body = Polygon(xy)
    _, vectors = np.linalg.eigh([[body.Iyy, body.Ixy], [body.Ixy, body.Ixx]])  # covariance of area
    xy = xy - body.centroid
    local = xy @ vectors[:, ::-1]  # columns: major, minor axis
    extent = np.ptp(local, axis=0)
    local[:, 1] *= ratio * extent[0] / extent[1]
    return local


def _roughen(rng: np.random.Generator, xy: np.ndarray, roughness: float) -> np.ndarray:
    """Multiply the radius about the centroid by 1 + a random Fourier series of RMS ``roughness``."""
    if roughness == 0:
        return xy
    c = Polygon(xy).centroid
    theta = np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0])
    amp = 1.0 / _HARMONICS
    amp *= roughness * np.sqrt(2.0 / np.sum(amp**2))
    phase = rng.uniform(0, 2 * np.pi, _HARMONICS.size)
    noise = np.cos(np.outer(theta, _HARMONICS) + phase) @ amp
    return c + (xy - c) * (1.0 + noise)[:, None]


DEFAULT_SHAPE_MODELS: dict[str, ShapeModel] = {
    "ballast": ShapeModel(
        size_mm_mean=40.0, size_mm_sd=8.0, elongation_mean=0.70, elongation_sd=0.10, angularity=0.92, roughness=0.015
    ),
    "cobble": ShapeModel(
        size_mm_mean=30.0, size_mm_sd=7.0, elongation_mean=0.88, elongation_sd=0.07, angularity=0.35, roughness=0.006
    ),
    "sand": ShapeModel(
        size_mm_mean=1.0, size_mm_sd=0.25, elongation_mean=0.92, elongation_sd=0.05, angularity=0.25, roughness=0.008
    ),
}
"""Shape models resembling crushed ballast (angular, elongated), river cobble and sand."""
