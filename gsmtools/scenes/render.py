"""Rasterising outlines and painting them as a photograph of particles on a ground.

Polygons here are in image coordinates (row, col), fractional, pixel centres at integers
(the frame of :mod:`gsmtools.shapes.frame`). A pixel belongs to a particle when its centre
lies inside the polygon (even-odd rule on scan lines through pixel centres). This exact
rule is used instead of ``cv2.fillPoly``, which also fills the pixels that the boundary
touches and so grows a 50 px disc by about 5 % of its area.

Painting, per scene: a ground colour with low-frequency mottling and grain; optionally
a bed of fines over a fraction of the ground (grains of sand colour, each a blob of the
given diameter, lit from the top-left, with a thin dark gap around it: the sand between
the coarse particles of a ballast-sand or cobble-sand mixture; fines are part of the
ground, not instances); then, in
painter's order, each particle's soft cast shadow (offset to the bottom-right) and the
particle itself: a base colour drawn from the material's palette, texture noise,
shading lighter to the top-left and darker at the rim; finally a light blur and sensor
noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Palette:
    """Colours of one material, RGB 0-255.

    Parameters
    ----------
    ground : (3,) tuple of float
        Mean colour of the ground the particles lie on.
    particles : tuple of (3,) tuples of float
        Base colours a particle is drawn from.
    jitter : float
        Relative standard deviation of a per-particle brightness change (a smaller
        per-channel change of 3 RGB units is added to it).
    texture : float
        Relative amplitude of the texture noise on particles.
    """

    ground: tuple[float, float, float]
    particles: tuple[tuple[float, float, float], ...]
    jitter: float
    texture: float


PALETTES: dict[str, Palette] = {
    "ballast": Palette(
        ground=(92, 82, 70),
        particles=((128, 126, 122), (146, 140, 131), (108, 104, 100), (150, 138, 120), (98, 98, 104)),
        jitter=0.12,
        texture=0.12,
    ),
    "cobble": Palette(
        ground=(78, 70, 62),
        particles=((176, 140, 94), (152, 116, 80), (190, 166, 126), (134, 106, 80), (165, 152, 134)),
        jitter=0.10,
        texture=0.06,
    ),
    "sand": Palette(
        ground=(62, 54, 47),
        particles=((208, 184, 140), (192, 166, 122), (218, 198, 160), (178, 152, 112)),
        jitter=0.06,
        texture=0.05,
    ),
}
"""Grey and grey-brown crushed ballast, ochre and brown cobble, tan sand."""


def fill_polygon(rc: np.ndarray, r0: int, c0: int, h: int, w: int) -> np.ndarray:
    """Pixels of a window whose centres lie inside a polygon.

    Parameters
    ----------
    rc : (n, 2) ndarray of float
        Closed polygon, (row, col) in image pixels.
    r0, c0 : int
        Image (row, col) of the window's element [0, 0].
    h, w : int
        Window size, pixels.

    Returns
    -------
    (h, w) ndarray of bool
    """
    y = rc[:, 0] - r0
    x = rc[:, 1] - c0
    y2, x2 = np.roll(y, -1), np.roll(x, -1)
    rows = np.arange(h, dtype=np.float64)[None, :]
    crosses = (y[:, None] <= rows) != (y2[:, None] <= rows)  # (n_edges, h), half-open rule
    e, r = np.nonzero(crosses)
    xc = x[e] + (r - y[e]) * (x2[e] - x[e]) / (y2[e] - y[e])
    first = np.clip(np.floor(xc).astype(np.int64) + 1, 0, w)  # first pixel centre right of the crossing
    toggles = np.zeros((h, w + 1), dtype=np.int64)
    np.add.at(toggles, (r, first), 1)
    return (np.cumsum(toggles[:, :w], axis=1) % 2).astype(bool)


def _noise(rng: np.random.Generator, shape: tuple[int, int], sigma_px: float) -> np.ndarray:
    """Gaussian noise smoothed at ``sigma_px``, rescaled to unit standard deviation."""
    field = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma_px)
    return field / max(float(field.std()), 1e-6)


def paint(
    rng: np.random.Generator,
    material: str,
    size: tuple[int, int],
    polygons: list[np.ndarray],
    fines_cover: float = 0.0,
    fines_px: float = 2.0,
) -> np.ndarray:
    """Render particles, in painter's order, as an RGB photograph.

    Parameters
    ----------
    rng : numpy.random.Generator
    material : str
        Key of :data:`PALETTES`.
    size : (2,) tuple of int
        Image height and width, pixels.
    polygons : list of (n, 2) ndarray of float
        Particle outlines, (row, col) pixels, bottom first.
    fines_cover : float
        Fraction of the ground covered by a bed of fines, in [0, 1).
    fines_px : float
        Diameter of a fine grain, pixels.

    Returns
    -------
    (H, W, 3) ndarray of uint8, RGB
    """
    palette = PALETTES[material]
    h, w = size
    ground = np.asarray(palette.ground, dtype=np.float32) * rng.normal(1, 0.08) + rng.normal(0, 3, 3)
    ground = ground.astype(np.float32)
    image = ground * (1 + 0.10 * _noise(rng, size, 12.0) + 0.06 * _noise(rng, size, 0.8))[..., None]
    if fines_cover > 0:
        _paint_fines(rng, image, fines_cover, fines_px)
    texture = 0.6 * _noise(rng, size, 0.7) + 0.4 * _noise(rng, size, 3.0)
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float32)
    for rc in polygons:
        _paint_one(rng, image, palette, texture, rows, cols, rc)
    image = cv2.GaussianBlur(image, (0, 0), 0.7)
    image += rng.normal(0, 2.5, image.shape).astype(np.float32)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def _paint_fines(rng: np.random.Generator, image: np.ndarray, cover: float, grain_px: float) -> None:
    """Paint a bed of sand-coloured grains over a fraction ``cover`` of ``image`` (in place)."""
    h, w = image.shape[:2]
    field = _noise(rng, (h, w), 10.0 * grain_px)
    patches = field > np.quantile(field, 1 - cover)
    grains = _noise(rng, (h, w), max(grain_px / 2.5, 0.5))
    bed = patches & (grains > 0.2)
    lit = 1 + 0.25 * np.clip(grains, -1, 2) + 0.10 * _noise(rng, (h, w), 0.6)
    colours = np.asarray(PALETTES["sand"].particles, dtype=np.float32)
    tint = colours[rng.integers(len(colours), size=(h, w))] * rng.normal(0.72, 0.06)
    gap = patches & ~bed
    image[gap] *= 0.75
    image[bed] = (tint[bed] * lit[bed, None]).astype(np.float32)


def _paint_one(
    rng: np.random.Generator,
    image: np.ndarray,
    palette: Palette,
    texture: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    rc: np.ndarray,
) -> None:
    """Paint one particle's shadow and body into ``image`` (float32, modified in place)."""
    h, w = image.shape[:2]
    centre = rc.mean(axis=0)
    radius = float(np.sqrt(np.mean(np.sum((rc - centre) ** 2, axis=1))))
    offset = 0.15 * radius
    blur = 0.15 * radius + 0.5
    pad = int(np.ceil(offset + 3 * blur)) + 1
    r0, c0 = max(int(np.floor(rc[:, 0].min())) - pad, 0), max(int(np.floor(rc[:, 1].min())) - pad, 0)
    r1, c1 = min(int(np.ceil(rc[:, 0].max())) + pad + 1, h), min(int(np.ceil(rc[:, 1].max())) + pad + 1, w)
    if r1 <= r0 or c1 <= c0:
        return
    win = (slice(r0, r1), slice(c0, c1))
    shadow = fill_polygon(rc + offset, r0, c0, r1 - r0, c1 - c0).astype(np.float32)
    shadow = cv2.GaussianBlur(shadow, (0, 0), blur)
    image[win] *= (1 - 0.6 * shadow)[..., None]
    body = fill_polygon(rc, r0, c0, r1 - r0, c1 - c0)
    if not body.any():
        return
    base = np.asarray(palette.particles[rng.integers(len(palette.particles))], dtype=np.float32)
    base = (base * rng.normal(1, palette.jitter) + rng.normal(0, 3, 3)).astype(np.float32)
    rim = cv2.distanceTransform(np.pad(body, 1).astype(np.uint8), cv2.DIST_L2, 3)[1:-1, 1:-1]
    rim = 0.72 + 0.28 * np.minimum(rim / (0.3 * radius), 1.0)
    tilt = ((centre[0] - rows[win]) + (centre[1] - cols[win])) / (np.sqrt(2) * radius)
    tone = (1 + 0.22 * tilt) * rim * (1 + palette.texture * texture[win])
    image[win][body] = (base[None, :] * tone[body][:, None])
