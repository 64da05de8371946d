"""A calibration board drawn into a scene (paper 2.1, Fig. 3c-d).

The board is a white square of side :data:`BOARD_MM` (150 mm) with four black reference
squares of side :data:`MARK_MM` whose centres form a square of side :data:`SPACING_MM`
about the board's centre, and a red flag (a disc of :data:`FLAG_MM` diameter) on the
diagonal between the board's centre and point 1. The reference points are, in the
board's own frame (x right, y up, counter-clockwise): 1 the origin, 2 on +X, 3 the
control point opposite the origin, 4 on +Y. Board and marks are drawn with exact area
coverage (4 x 4 supersampling of each pixel), so that their centroids are sub-pixel
accurate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gsmtools.scenes.render import fill_polygon

BOARD_MM = 150.0
MARK_MM = 20.0
SPACING_MM = 110.0
FLAG_MM = 8.0
_SUPER = 4
_WHITE = np.array([236.0, 236.0, 230.0], dtype=np.float32)
_BLACK = np.array([22.0, 22.0, 24.0], dtype=np.float32)
_RED = np.array([205.0, 30.0, 28.0], dtype=np.float32)


@dataclass(frozen=True)
class BoardTruth:
    """Where a board was drawn.

    Parameters
    ----------
    points_rc : (4, 2) ndarray of float
        (row, col) image positions of reference points 1 (origin), 2 (+X), 3 (control),
        4 (+Y), pixels.
    mm_per_px : float
        Scale the board was drawn at, mm per pixel.
    """

    points_rc: np.ndarray
    mm_per_px: float


def _coverage(rc: np.ndarray, shape: tuple[int, int]) -> tuple[tuple[slice, slice], np.ndarray]:
    """Window of the image and fraction (h, w) float32 of each of its pixels covered by ``rc``."""
    r0, c0 = np.maximum(np.floor(rc.min(axis=0)).astype(int) - 1, 0)
    r1, c1 = np.minimum(np.ceil(rc.max(axis=0)).astype(int) + 2, shape)
    h, w = max(r1 - r0, 0), max(c1 - c0, 0)
    fine = fill_polygon((rc - [r0, c0] + 0.5) * _SUPER - 0.5, 0, 0, h * _SUPER, w * _SUPER)
    return (slice(r0, r1), slice(c0, c1)), fine.reshape(h, _SUPER, w, _SUPER).mean(axis=(1, 3)).astype(np.float32)


def draw_board(image: np.ndarray, centre_rc: tuple[float, float], angle_rad: float, mm_per_px: float) -> BoardTruth:
    """Draw the board onto an RGB image (modified in place).

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
    centre_rc : (2,) tuple of float
        Image (row, col) of the board's centre, pixels.
    angle_rad : float
        Rotation of the board's +X axis from the image's column axis, counter-clockwise
        as seen in the picture, radians.
    mm_per_px : float
        Scale, mm per pixel.

    Returns
    -------
    BoardTruth
    """
    h, w = image.shape[:2]
    cos, sin = np.cos(angle_rad), np.sin(angle_rad)

    def to_rc(xy: np.ndarray) -> np.ndarray:
        """Board mm (x right, y up) to image (row, col)."""
        x, y = xy[:, 0] * cos - xy[:, 1] * sin, xy[:, 0] * sin + xy[:, 1] * cos
        return np.column_stack([centre_rc[0] - y / mm_per_px, centre_rc[1] + x / mm_per_px])

    def square(cx: float, cy: float, side: float) -> np.ndarray:
        half = side / 2
        return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half],
                         [cx - half, cy + half]])

    t = 2 * np.pi * np.arange(64) / 64
    half = SPACING_MM / 2
    points = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])  # 1, 2, 3, 4
    flag_at = points[0] * (1 - (MARK_MM / 2 + FLAG_MM) / half)
    out = image.astype(np.float32)
    layers = [(square(0, 0, BOARD_MM), _WHITE)]
    layers += [(square(px, py, MARK_MM), _BLACK) for px, py in points]
    layers.append((flag_at + FLAG_MM / 2 * np.column_stack([np.cos(t), np.sin(t)]), _RED))
    for xy, colour in layers:
        win, a = _coverage(to_rc(xy), (h, w))
        out[win] = out[win] * (1 - a[..., None]) + colour * a[..., None]
    image[...] = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    return BoardTruth(points_rc=to_rc(points), mm_per_px=float(mm_per_px))
