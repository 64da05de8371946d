"""Scale from a calibration board found in an image (paper 2.1, DESIGN.md section 2).

The board (drawn by :mod:`gsmtools.scenes.board`, or a printed one of the same layout) is
a white square with four black reference squares whose centres are
``spacing_mm`` apart, and a red flag next to point 1. The finder:

1. takes the largest bright region (grey level above ``bright``) with its holes filled
   as the board;
2. finds the dark components inside it, keeps the four largest that are square-ish
   (filling over 75 % of their smallest rotated box, sides within a ratio of 0.6), and takes
   their darkness-weighted centroids (sub-pixel);
3. names them: point 1 (origin) is the one nearest the centroid of the red pixels, point
   3 (control) the one farthest from point 1, and of the other two, point 2 (+X) is the
   one from which point 4 (+Y) lies counter-clockwise about point 1 in the physical
   frame (x right, y up);
4. the scale is ``spacing_mm`` over the mean pixel length of the sides 1-2 and 1-4; the
   control point predicted from points 1, 2, 4 (a parallelogram) against where it was
   found, in mm, is the calibration error.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from gsmtools.scenes.board import SPACING_MM


@dataclass(frozen=True)
class Calibration:
    """Scale found from a board.

    Parameters
    ----------
    mm_per_px : float
        Scale, millimetres per pixel.
    points_rc : (4, 2) ndarray of float
        (row, col) of reference points 1 (origin), 2 (+X), 3 (control), 4 (+Y), pixels.
    control_error_mm : float
        Distance between the control point found and the one predicted from points 1, 2, 4, mm.
    axis_angle_rad : float
        Direction of the board's +X axis in the physical frame (x right, y up), radians.
    """

    mm_per_px: float
    points_rc: np.ndarray
    control_error_mm: float
    axis_angle_rad: float


def find_board(image: np.ndarray, spacing_mm: float = SPACING_MM, bright: int = 200) -> Calibration:
    """Find the calibration board in an RGB image and measure the scale.

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
        RGB image with the whole board in view.
    spacing_mm : float
        Distance between the centres of neighbouring reference squares, mm.
    bright : int
        Grey level (0-255) above which a pixel may belong to the white board.

    Returns
    -------
    Calibration

    Raises
    ------
    ValueError
        If no board with four reference squares and a red flag is found.
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be (H, W, 3) uint8 RGB, got {image.shape} {image.dtype}")
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float64)
    count, comp = cv2.connectedComponents((grey > bright).astype(np.uint8), connectivity=4)
    if count < 2:
        raise ValueError(f"no bright region (grey > {bright}) that could be a calibration board")
    board = comp == 1 + int(np.argmax(np.bincount(comp.ravel())[1:]))
    filled = ndimage.binary_fill_holes(board)
    white = float(np.median(grey[board]))
    inner = cv2.erode(filled.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    dark_level = white - grey
    rgb = image.astype(np.int32)
    red = inner & (rgb[..., 0] > 140) & (rgb[..., 1] < 110) & (rgb[..., 2] < 110)
    dark = inner & ~red & (grey < 0.5 * white)
    n_dark, dark_comp = cv2.connectedComponents(dark.astype(np.uint8), connectivity=8)
    candidates = []
    for k, sl in enumerate(ndimage.find_objects(dark_comp), start=1):
        part = dark_comp[sl] == k
        area = int(part.sum())
        if area < 9:
            continue
        (_, _), (rw, rh), _ = cv2.minAreaRect(cv2.findNonZero(part.astype(np.uint8)))
        if area < 0.75 * rw * rh or min(rw, rh) < 0.6 * max(rw, rh):
            continue
        candidates.append((area, k, sl))
    if len(candidates) < 4 or not red.any():
        raise ValueError(f"found {len(candidates)} reference squares and {'a' if red.any() else 'no'} red flag "
                         "on the board; need 4 squares and the flag (is the whole board in view?)")
    centres = []
    for _, k, _sl in sorted(candidates, reverse=True)[:4]:
        # darkness-weighted centroid over the square grown by 2 px (its anti-aliased edge)
        grown = cv2.dilate((dark_comp == k).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        weight = np.where(grown & inner, np.clip(dark_level, 0, None), 0.0)
        centres.append(ndimage.center_of_mass(weight))
    pts = np.array(centres)
    flag = np.array(ndimage.center_of_mass(red))
    i1 = int(np.argmin(np.hypot(*(pts - flag).T)))
    i3 = int(np.argmax(np.hypot(*(pts - pts[i1]).T)))
    a, b = [i for i in range(4) if i not in (i1, i3)]
    xy = np.column_stack([pts[:, 1], -pts[:, 0]])  # physical directions (x right, y up)
    u, v = xy[a] - xy[i1], xy[b] - xy[i1]
    i2, i4 = (a, b) if u[0] * v[1] - u[1] * v[0] > 0 else (b, a)
    ordered = pts[[i1, i2, i3, i4]]
    side_px = 0.5 * (np.linalg.norm(ordered[1] - ordered[0]) + np.linalg.norm(ordered[3] - ordered[0]))
    scale = spacing_mm / side_px
    predicted = ordered[1] + ordered[3] - ordered[0]
    x_axis = xy[i2] - xy[i1]
    return Calibration(mm_per_px=float(scale), points_rc=ordered,
                       control_error_mm=float(np.linalg.norm(predicted - ordered[2]) * scale),
                       axis_angle_rad=float(np.arctan2(x_axis[1], x_axis[0])))
