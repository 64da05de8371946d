"""The one place where image coordinates (row, col) become physical coordinates (x, y).

Images are arrays indexed (row, col) with row 0 at the top. Physical coordinates are
(x, y) in millimetres with x to the right and y up, origin at the bottom-left corner of
the image. A pixel centre (r, c) of an image with ``height`` rows sits at

    x = (c + 0.5) * s,    y = (height - r - 0.5) * s,

with ``s`` the scale in mm per pixel. Sub-pixel positions use the same formula with
fractional r, c.
"""

from __future__ import annotations

import numpy as np


def pixels_to_mm(rc: np.ndarray, height: int, mm_per_px: float) -> np.ndarray:
    """Convert (row, col) pixel positions to (x, y) millimetres.

    Parameters
    ----------
    rc : (N, 2) ndarray of float
        Row, column positions (fractional allowed), pixel centres at integers.
    height : int
        Number of rows of the image.
    mm_per_px : float
        Scale, millimetres per pixel.

    Returns
    -------
    (N, 2) ndarray of float, millimetres
    """
    rc = np.asarray(rc, dtype=np.float64).reshape(-1, 2)
    xy = np.empty_like(rc)
    xy[:, 0] = (rc[:, 1] + 0.5) * mm_per_px
    xy[:, 1] = (height - rc[:, 0] - 0.5) * mm_per_px
    return xy


def mm_to_pixels(xy: np.ndarray, height: int, mm_per_px: float) -> np.ndarray:
    """Inverse of :func:`pixels_to_mm`: (x, y) millimetres to fractional (row, col)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    rc = np.empty_like(xy)
    rc[:, 0] = height - 0.5 - xy[:, 1] / mm_per_px
    rc[:, 1] = xy[:, 0] / mm_per_px - 0.5
    return rc
