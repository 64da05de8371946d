"""Grains of a whole photograph from the grain segmenter: scale, tiles, instances.

:class:`GrainRecogniser` (``gsm recognise --method grains``, ``contours.source: grains``)
sits behind the same ``recognise(image)`` interface as the detector + U-Net and the
classical baseline (:class:`gsmtools.recognition.particles.Recogniser`):

1. **Scale.** With the photo's scale and the size range of the grains to find
   (``--size-mm MIN MAX``), the photo is resampled to the view zoom that makes a grain of
   MIN ``min_grain_px`` pixels across (:func:`gsmtools.recognition.segmenter.view_zoom`;
   the segmenter's weights record the number it was trained with). A range wider than
   :data:`MAX_RATIO` is cut into passes of equal size ratio, each at the zoom of its own
   smallest size; from the coarsest pass down, a pass keeps its grains of at least its
   smallest size (the finest pass keeps all) that do not lie more than 30 % on a grain
   already kept. Without a size range, the range is that of the photo's pixels: from
   ``min_grain_px`` pixels (the finest grains the network can see at the photo's own
   resolution, zoom 1) to half the photo's shorter side, in passes as above. It is not
   estimated from the grains found: a mixture of gravel and sand offers grains of every
   size, so the network finds grains of its favourite size at any zoom (over zooms of
   1/4 to 2 of the FH photos, the median grain found stays 15-34 view pixels across,
   bench/results/real_photos.md), and an estimate that brings it to the training median
   runs off (at 2x and 3x resampled photos it zoomed in, not out, and found nothing).
2. **Probabilities** of background, interior and boundary at every view pixel, tile by
   tile (:func:`gsmtools.recognition.segmenter.predict_probs`).
3. **Instances** (:func:`split_grains`): the connected regions (4-connected) of
   interior probability >= ``interior_threshold`` are the grains' cores; each grows back
   over the pixels of foreground probability (1 - background) >= ``foreground_threshold``
   that lie within ``grow_px`` of it, every such pixel going to its nearest core (the
   predicted boundary band is ``boundary_px`` wide, so ``grow_px`` = 2 ``boundary_px``
   + 1 leaves room). Touching grains stay apart because their cores are.
4. **Back to the photo.** Each grain's view mask is resampled onto the photo's pixels
   (bilinear, after an anti-aliasing blur when the view is finer than the photo) as the
   particle's probability map, so contours are traced at sub-pixel precision by
   :func:`gsmtools.recognition.contours.mask_to_contour`. Grains touching the photo's
   border are dropped (cut grains have neither their true size nor their shape), as are
   grains below ``min_area_px`` photo pixels. A grain's score is its mean foreground
   probability.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence

import cv2
import numpy as np
from scipy import ndimage

from gsmtools.recognition.particles import Particle
from gsmtools.recognition.segmenter import load_segmenter, predict_probs, resize_to_view

log = logging.getLogger("gsmtools")

ZOOM_RANGE = (0.05, 8.0)
"""Least and largest view zoom; a size range or an estimate outside it stops with a message."""
MAX_RATIO = 10.0
"""Widest size range (largest / smallest grain) seen in one pass: the training views hold grains
from ``min_grain_px`` to about ten times that across (the FH photos at 6.3-63 mm, zoom jitter
aside). A wider range is cut into passes of equal ratio, each at its own zoom."""
MAX_VIEW_PX = 60_000_000
"""Largest view (pixels) a photo is resampled to (16 bytes of probabilities per view pixel)."""


def split_grains(prob: np.ndarray, interior_threshold: float, foreground_threshold: float, grow_px: float,
                 min_core_px: int = 4) -> np.ndarray:
    """Instance labels of a view from its class probabilities (module docstring, step 3).

    Parameters
    ----------
    prob : (3, H, W) ndarray of float
        Probabilities of background, interior, boundary.
    interior_threshold, foreground_threshold : float
        In (0, 1).
    grow_px : float
        Farthest a core grows, view pixels.
    min_core_px : int
        Cores of fewer pixels are dropped (noise).

    Returns
    -------
    (H, W) ndarray of int32
        0 background, 1..N a grain.
    """
    if not (0 < interior_threshold < 1 and 0 < foreground_threshold < 1):
        raise ValueError(f"thresholds must lie in (0, 1), got {interior_threshold}, {foreground_threshold}")
    foreground = prob[0] <= 1 - foreground_threshold
    cores, n = ndimage.label(prob[1] >= interior_threshold)
    if n == 0:
        return np.zeros(prob.shape[1:], np.int32)
    sizes = np.bincount(cores.ravel(), minlength=n + 1)
    keep = sizes >= min_core_px
    keep[0] = False
    remap = np.zeros(n + 1, np.int32)
    remap[keep] = np.arange(1, int(keep.sum()) + 1)
    cores = remap[cores]
    if not keep.any():
        return cores
    dist, (ri, ci) = ndimage.distance_transform_edt(cores == 0, return_indices=True)
    grown = cores[ri, ci]
    return np.where((cores > 0) | (foreground & (dist <= grow_px)), grown, 0).astype(np.int32)


class GrainRecogniser:
    """The grain segmenter on whole photos (module docstring).

    Parameters
    ----------
    weights_path : path-like
        Weights of the segmenter (:func:`gsmtools.recognition.segmenter.load_segmenter`).
    mm_per_px : float, optional
        Scale of the photos; needed with ``size_range_mm``.
    size_range_mm : (2,) sequence of float, optional
        Smallest and largest equivalent diameter of the grains to find, mm; default:
        ``min_grain_px`` pixels to half the shorter side of each image. Grains outside it
        are not dropped here (:func:`gsmtools.recognition.recognise.within_sizes` does).
    interior_threshold, foreground_threshold : float
        Of :func:`split_grains`.
    tile_px, overlap_px : int
        Tiles of the view (:func:`gsmtools.recognition.segmenter.predict_probs`).
    min_area_px : int
        Least grain area kept, photo pixels.
    cls : str
        Class of every grain (``"coarse"`` or ``"sand"``).
    flip_tta : bool
        Average the probabilities of the view and its three mirror images (4x the cost).
    """

    def __init__(self, weights_path: str | os.PathLike, mm_per_px: float | None = None,
                 size_range_mm: Sequence[float] | None = None, interior_threshold: float = 0.5,
                 foreground_threshold: float = 0.5, tile_px: int = 384, overlap_px: int = 64, min_area_px: int = 20,
                 cls: str = "coarse", flip_tta: bool = False) -> None:
        self.model, payload = load_segmenter(weights_path)
        self.min_grain_px = float(payload["min_grain_px"])
        self.grow_px = 2 * float(payload["boundary_px"]) + 1
        self.passes: list[tuple[float, float]] = []
        if size_range_mm is not None:
            lo, hi = (float(v) for v in size_range_mm)
            if not 0 < lo < hi:
                raise ValueError(f"a size range needs 0 < smallest < largest (mm), got {lo} and {hi}")
            if mm_per_px is None:
                raise ValueError("size_range_mm needs the scale mm_per_px of the images")
            self.passes = size_passes(lo / mm_per_px, hi / mm_per_px, self.min_grain_px)
            for zoom, _ in self.passes:
                _check_zoom(zoom, f"--size-mm {lo:g} {hi:g} at {mm_per_px:g} mm/px")
        self.zoom = self.passes[-1][0] if self.passes else None
        self.interior_threshold = interior_threshold
        self.foreground_threshold = foreground_threshold
        self.tile_px = tile_px
        self.overlap_px = overlap_px
        self.min_area_px = min_area_px
        self.cls = cls
        self.flip_tta = flip_tta
        self.last_passes: list[tuple[float, float]] = []
        """Passes (zoom, least_px) over the last image recognised (:func:`size_passes`)."""

    def view_labels(self, image: np.ndarray, zoom: float) -> tuple[np.ndarray, np.ndarray]:
        """Instance labels (Hv, Wv) int32 and class probabilities (3, Hv, Wv) of an image seen at ``zoom``."""
        h, w = image.shape[:2]
        if h * w * zoom**2 > MAX_VIEW_PX:
            raise ValueError(f"the view of a {h} x {w} image at zoom {zoom:.2f} exceeds {MAX_VIEW_PX:,} pixels; "
                             "give a larger smallest size (--size-mm) or cut the photo")
        view = resize_to_view(image, zoom)
        prob = predict_probs(self.model, view, self.tile_px, self.overlap_px, self.flip_tta)
        return split_grains(prob, self.interior_threshold, self.foreground_threshold, self.grow_px), prob

    def recognise(self, image: np.ndarray) -> list[Particle]:
        """Grains of an (H, W, 3) uint8 RGB image (module docstring)."""
        passes = self.passes or size_passes(self.min_grain_px, max(min(image.shape[:2]) / 2, self.min_grain_px),
                                            self.min_grain_px)
        self.last_passes = passes
        kept: list[Particle] = []
        cover = np.zeros(image.shape[:2], bool)
        for zoom, smallest_px in passes:
            labels, prob = self.view_labels(image, zoom)
            parts = particles_of(labels, 1.0 - prob[0], image.shape[:2], self.min_area_px, self.cls)
            for p in sorted(parts, key=lambda q: -q.area_px):
                if np.sqrt(4 * p.area_px / np.pi) < smallest_px:
                    continue  # left to a finer pass
                if len(passes) > 1 and not _claim(cover, p):
                    continue  # mostly a grain of a coarser pass
                kept.append(p)
        return kept


def size_passes(smallest_px: float, largest_px: float, min_grain_px: float) -> list[tuple[float, float]]:
    """Passes over a size range of grains (module docstring, step 1), coarsest first.

    Parameters
    ----------
    smallest_px, largest_px : float
        Equivalent diameters of the smallest and largest grains to find, photo pixels.
    min_grain_px : float
        Size of the smallest grain in a view, view pixels.

    Returns
    -------
    list of (zoom, least_px)
        View zoom of each pass and the least equivalent diameter (photo pixels) it keeps
        (0 for the finest pass, which keeps all).
    """
    n = max(1, int(np.ceil(np.log(largest_px / smallest_px) / np.log(MAX_RATIO) - 1e-9)))
    out = []
    for k in range(n - 1, -1, -1):
        least = smallest_px * (largest_px / smallest_px) ** (k / n)
        out.append((min_grain_px / least, least if k else 0.0))
    return out


def _claim(cover: np.ndarray, part: Particle, most: float = 0.3) -> bool:
    """Mark a particle's pixels in ``cover`` unless more than ``most`` of them are covered already."""
    r0, c0 = part.origin
    h, w = part.prob.shape
    ra, ca, rb, cb = max(r0, 0), max(c0, 0), min(r0 + h, cover.shape[0]), min(c0 + w, cover.shape[1])
    mask = part.prob[ra - r0 : rb - r0, ca - c0 : cb - c0] >= 0.5
    window = cover[ra:rb, ca:cb]
    if np.count_nonzero(window & mask) > most * max(np.count_nonzero(mask), 1):
        return False
    window |= mask
    return True


def _check_zoom(zoom: float, what: str) -> None:
    if not ZOOM_RANGE[0] <= zoom <= ZOOM_RANGE[1]:
        raise ValueError(f"{what} asks for a view zoom of {zoom:.3g}, outside {ZOOM_RANGE}: check the scale and the "
                         "size range")


def particles_of(labels: np.ndarray, foreground: np.ndarray, shape: tuple[int, int], min_area_px: int,
                 cls: str) -> list[Particle]:
    """Particles, in the photo's pixels, of the instance labels of its view (module docstring, step 4).

    Parameters
    ----------
    labels : (Hv, Wv) ndarray of int
        Instances in the view.
    foreground : (Hv, Wv) ndarray of float
        Foreground probability in the view (the scores).
    shape : (2,) tuple of int
        Rows and columns of the photo.
    min_area_px : int
        Least area kept, photo pixels.
    cls : str
    """
    h, w = shape
    hv, wv = labels.shape
    zr, zc = hv / h, wv / w
    blur = 0.5 * max(zr, zc) if max(zr, zc) > 1 else 0.0
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        mask = labels[sl] == k
        # photo window holding the grain, one pixel of margin
        r0, r1 = int(np.floor(sl[0].start / zr)) - 1, int(np.ceil(sl[0].stop / zr)) + 1
        c0, c1 = int(np.floor(sl[1].start / zc)) - 1, int(np.ceil(sl[1].stop / zc)) + 1
        pad = int(np.ceil(3 * blur)) + 2
        ind = np.pad(mask.astype(np.float32), pad)
        if blur:
            ind = cv2.GaussianBlur(ind, (0, 0), blur)
        # photo pixel centre (r + 0.5) sits at view coordinate (r + 0.5) z - 0.5
        rr = (np.arange(r0, r1) + 0.5) * zr - 0.5 - (sl[0].start - pad)
        cc = (np.arange(c0, c1) + 0.5) * zc - 0.5 - (sl[1].start - pad)
        mr, mc = np.meshgrid(rr.astype(np.float32), cc.astype(np.float32), indexing="ij")
        prob = cv2.remap(ind, mc, mr, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        inside = prob >= 0.5
        area = int(inside.sum())
        if area < min_area_px:
            continue
        rows, cols = np.nonzero(inside)
        box = (r0 + int(rows.min()), c0 + int(cols.min()), r0 + int(rows.max()) + 1, c0 + int(cols.max()) + 1)
        if box[0] <= 0 or box[1] <= 0 or box[2] >= h or box[3] >= w:
            continue  # cut by the photo's border
        score = float(foreground[sl][mask].mean())
        out.append(Particle(bbox=box, score=score, cls=cls, origin=(r0, c0), prob=prob))
    return out
