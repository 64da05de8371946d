"""The classical baseline: threshold, distance transform and watershed (OpenCV).

The fast end of the speed/accuracy trade, behind the same interface as the neural
recogniser (:class:`gsmtools.recognition.particles.Recogniser`):

1. grey level (luma), Gaussian smoothing of ``blur_px``;
2. Otsu's threshold; ``polarity`` says which side is particles: ``lighter`` than the
   ground (the synthetic scenes, most gravel photographed on a dark tray), ``darker``
   (grains on a white sheet), or ``auto``: the ground is the side that holds at least
   two thirds of the image's border pixels (particles cut by the border are few), and
   where neither does, particles are taken to be lighter. A morphological opening of
   radius ``open_px`` removes the speckle of a bed of fines;
3. the Euclidean distance transform of the foreground; its local maxima are markers,
   taken greedily from the highest, each one kept only if no kept marker lies within
   its own inscribed radius (so the rule is free of a size scale);
4. :func:`cv2.watershed` on the smoothed image from those markers splits touching
   particles; regions that touch the image border (cut particles) or are smaller than
   ``min_area_px`` are dropped.

The score of a region is its solidity (area over convex-hull area): a convex particle
scores near 1, a wrongly merged pair lower. The baseline cannot tell a particle partly
covered by another from a whole one.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from gsmtools.recognition.particles import Particle

_MARGIN_PX = 2
POLARITIES = ("lighter", "darker", "auto")
_AUTO_GROUND_BORDER = 2 / 3


@dataclass(frozen=True)
class ClassicalSettings:
    """Knobs of the classical baseline.

    Parameters
    ----------
    blur_px : float
        Standard deviation of the Gaussian smoothing, pixels (default 1.5).
    open_px : int
        Radius of the opening that removes specks, pixels (default 3).
    min_area_px : int
        Smallest region kept, pixels (default 60).
    polarity : str
        ``"lighter"`` (default), ``"darker"`` or ``"auto"``: which side of the threshold
        particles lie on (module docstring).
    cls : str
        Class given to every region (``"coarse"`` or ``"sand"``).
    """

    blur_px: float = 1.5
    open_px: int = 3
    min_area_px: int = 60
    polarity: str = "lighter"
    cls: str = "coarse"

    def __post_init__(self) -> None:
        if self.blur_px < 0:
            raise ValueError(f"blur_px must be >= 0, got {self.blur_px}")
        if self.open_px < 0:
            raise ValueError(f"open_px must be >= 0, got {self.open_px}")
        if self.min_area_px < 1:
            raise ValueError(f"min_area_px must be >= 1, got {self.min_area_px}")
        if self.polarity not in POLARITIES:
            raise ValueError(f"polarity must be one of {POLARITIES}, got {self.polarity!r}")
        if self.cls not in ("coarse", "sand"):
            raise ValueError(f"cls must be 'coarse' or 'sand', got {self.cls!r}")


class ClassicalRecogniser:
    """Threshold + distance transform + watershed (see the module docstring).

    Parameters
    ----------
    settings : ClassicalSettings
    """

    def __init__(self, settings: ClassicalSettings) -> None:
        self.settings = settings

    def foreground(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Smoothed (H, W, 3) uint8 image and the (H, W) bool foreground after Otsu and opening."""
        s = self.settings
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image must be (H, W, 3) uint8 RGB, got {image.shape} {image.dtype}")
        smooth = cv2.GaussianBlur(image, (0, 0), s.blur_px) if s.blur_px > 0 else image
        grey = cv2.cvtColor(smooth, cv2.COLOR_RGB2GRAY)
        _, fg = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        if self._darker(fg):
            fg = 1 - fg
        if s.open_px > 0:
            disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * s.open_px + 1, 2 * s.open_px + 1))
            fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, disc)
        return smooth, ndimage.binary_fill_holes(fg.astype(bool))

    def _darker(self, light: np.ndarray) -> bool:
        """Whether particles are the dark side of the (H, W) 0/1 map ``light`` (module docstring)."""
        if self.settings.polarity != "auto":
            return self.settings.polarity == "darker"
        border = np.concatenate([light[0], light[-1], light[1:-1, 0], light[1:-1, -1]])
        return bool(border.mean() >= _AUTO_GROUND_BORDER)

    def recognise(self, image: np.ndarray) -> list[Particle]:
        """Particles of an (H, W, 3) uint8 RGB image, border-cut regions dropped."""
        smooth, fg = self.foreground(image)
        h, w = fg.shape
        dist = cv2.distanceTransform(fg.astype(np.uint8), cv2.DIST_L2, 5)
        markers = np.zeros((h, w), dtype=np.int32)
        for k, (r, c) in enumerate(_markers(dist), start=2):
            markers[r, c] = k
        if markers.max() < 2:
            return []
        markers[~cv2.dilate(fg.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)] = 1  # sure ground
        regions = cv2.watershed(cv2.cvtColor(smooth, cv2.COLOR_RGB2BGR), markers)
        out = []
        for k, sl in enumerate(ndimage.find_objects(np.where(regions >= 2, regions, 0)), start=1):
            if sl is None:
                continue
            rs, cs = sl
            if rs.start <= 1 or cs.start <= 1 or rs.stop >= h - 1 or cs.stop >= w - 1:
                continue  # cut by the border (cv2.watershed marks the image's outer ring as boundary)
            r0, c0 = max(rs.start - _MARGIN_PX, 0), max(cs.start - _MARGIN_PX, 0)
            r1, c1 = min(rs.stop + _MARGIN_PX, h), min(cs.stop + _MARGIN_PX, w)
            mask = (regions[r0:r1, c0:c1] == k) & fg[r0:r1, c0:c1]
            area = int(mask.sum())
            if area < self.settings.min_area_px:
                continue
            hull = cv2.convexHull(cv2.findNonZero(mask.astype(np.uint8)))
            solidity = area / max(cv2.contourArea(hull), 1.0)
            out.append(Particle(bbox=(rs.start, cs.start, rs.stop, cs.stop), score=float(min(solidity, 1.0)),
                                cls=self.settings.cls, origin=(r0, c0), prob=mask.astype(np.float32)))
        return out


def _markers(dist: np.ndarray) -> list[tuple[int, int]]:
    """Greedy peaks of a distance map: none within another kept peak's inscribed radius."""
    peaks = (dist == ndimage.maximum_filter(dist, size=5)) & (dist >= 2.0)
    rows, cols = np.nonzero(peaks)
    order = np.argsort(-dist[rows, cols], kind="stable")
    kept: list[tuple[int, int]] = []
    kept_rc = np.zeros((0, 2))
    kept_r = np.zeros(0)
    for i in order:
        rc = np.array([rows[i], cols[i]], dtype=np.float64)
        d = float(dist[rows[i], cols[i]])
        if kept_rc.size and np.any(np.hypot(*(kept_rc - rc).T) < np.maximum(kept_r, d)):
            continue
        kept.append((int(rows[i]), int(cols[i])))
        kept_rc = np.vstack([kept_rc, rc])
        kept_r = np.append(kept_r, d)
    return kept
