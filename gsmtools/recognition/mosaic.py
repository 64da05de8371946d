"""Overlapping tiles: cutting a grid of them from an image, and stitching them back.

The paper photographs a sample as a 3 x 3 grid of overlapping pictures taken by a
gantry (2.1). Tiles of side ``T`` with fractional overlap ``o`` start every
``T (1 - o)`` pixels, so a 3 x 3 grid with ``o = 2/3`` covers ``5T/3``.

Stitching registers each tile against its right and lower neighbours by phase
correlation (:func:`cv2.phaseCorrelate` on the grey levels, Hanning window), solves the
tile positions from those 12 pairwise shifts by least squares (tile 0 at the origin),
rounds them to whole pixels and averages the tiles where they overlap. The seam error
is the RMS grey-level difference (0-255) between every two tiles over their overlap at
the positions found: 0 for tiles cut from one image.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Mosaic:
    """A stitched image.

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
        The stitched picture.
    offsets_rc : (n_tiles, 2) ndarray of int
        (row, col) of each tile's top-left pixel in ``image``, row-major tile order.
    seam_error : float
        RMS grey-level difference between overlapping tiles, 0-255 units.
    """

    image: np.ndarray
    offsets_rc: np.ndarray
    seam_error: float


def tile_grid(image: np.ndarray, grid: int = 3, overlap: float = 2 / 3) -> tuple[list[np.ndarray], np.ndarray]:
    """Cut a ``grid`` x ``grid`` set of overlapping tiles from an image.

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
    grid : int
        Tiles per side.
    overlap : float
        Fraction of a tile's side shared with its neighbour, in [0, 1).

    Returns
    -------
    tiles : list of (t_h, t_w, 3) ndarray of uint8
        Row-major.
    offsets_rc : (grid * grid, 2) ndarray of int
        Top-left (row, col) of each tile in ``image``.
    """
    if grid < 1 or not 0 <= overlap < 1:
        raise ValueError(f"need grid >= 1 and overlap in [0, 1), got {grid}, {overlap}")
    h, w = image.shape[:2]
    span = 1 + (grid - 1) * (1 - overlap)
    th, tw = int(round(h / span)), int(round(w / span))
    rows = np.rint(np.linspace(0, h - th, grid)).astype(int)
    cols = np.rint(np.linspace(0, w - tw, grid)).astype(int)
    offsets = np.array([(r, c) for r in rows for c in cols])
    return [image[r : r + th, c : c + tw].copy() for r, c in offsets], offsets


def _shift(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(row, col) position of tile ``b`` relative to tile ``a``, from phase correlation."""
    ga = cv2.cvtColor(a, cv2.COLOR_RGB2GRAY).astype(np.float64)
    gb = cv2.cvtColor(b, cv2.COLOR_RGB2GRAY).astype(np.float64)
    window = cv2.createHanningWindow(ga.shape[::-1], cv2.CV_64F)
    (dx, dy), _ = cv2.phaseCorrelate(gb, ga, window)
    return np.array([dy, dx])


def stitch(tiles: list[np.ndarray], grid: int = 3) -> Mosaic:
    """Stitch a row-major ``grid`` x ``grid`` set of equally sized overlapping tiles.

    Parameters
    ----------
    tiles : list of (t_h, t_w, 3) ndarray of uint8
    grid : int
        Tiles per side.

    Returns
    -------
    Mosaic
    """
    if len(tiles) != grid * grid:
        raise ValueError(f"expected {grid * grid} tiles for a {grid} x {grid} grid, got {len(tiles)}")
    if len({t.shape for t in tiles}) != 1:
        raise ValueError("all tiles must have the same shape")
    n = grid * grid
    equations, shifts = [], []
    for i in range(n):
        r, c = divmod(i, grid)
        for j in ([i + 1] if c + 1 < grid else []) + ([i + grid] if r + 1 < grid else []):
            row = np.zeros(n)
            row[j], row[i] = 1.0, -1.0
            equations.append(row)
            shifts.append(_shift(tiles[i], tiles[j]))
    anchor = np.zeros(n)
    anchor[0] = 1.0
    a = np.vstack([*equations, anchor])
    b = np.vstack([*shifts, np.zeros(2)])
    pos = np.rint(np.linalg.lstsq(a, b, rcond=None)[0]).astype(int)
    pos -= pos.min(axis=0)
    th, tw = tiles[0].shape[:2]
    h, w = pos[:, 0].max() + th, pos[:, 1].max() + tw
    total = np.zeros((h, w, 3))
    count = np.zeros((h, w, 1))
    for (r, c), t in zip(pos, tiles):
        total[r : r + th, c : c + tw] += t
        count[r : r + th, c : c + tw] += 1
    image = np.clip(np.rint(total / np.maximum(count, 1)), 0, 255).astype(np.uint8)
    return Mosaic(image=image, offsets_rc=pos, seam_error=_seam_error(tiles, pos))


def _seam_error(tiles: list[np.ndarray], pos: np.ndarray) -> float:
    """RMS grey difference over the overlaps of every pair of tiles placed at ``pos``."""
    th, tw = tiles[0].shape[:2]
    grey = [cv2.cvtColor(t, cv2.COLOR_RGB2GRAY).astype(np.float64) for t in tiles]
    sq, npx = 0.0, 0
    for i in range(len(tiles)):
        for j in range(i + 1, len(tiles)):
            dr, dc = pos[j] - pos[i]
            r0, r1 = max(0, dr), min(th, th + dr)
            c0, c1 = max(0, dc), min(tw, tw + dc)
            if r1 <= r0 or c1 <= c0:
                continue
            d = grey[i][r0:r1, c0:c1] - grey[j][r0 - dr : r1 - dr, c0 - dc : c1 - dc]
            sq += float(np.sum(d**2))
            npx += d.size
    return float(np.sqrt(sq / npx)) if npx else 0.0
