"""Recognition of whole images and files: detector + U-Net, or the classical baseline.

:class:`NeuralRecogniser` runs the YOLO-style detector (:mod:`~gsmtools.recognition.detector`)
and then the U-Net (:mod:`~gsmtools.recognition.unet`) on each detected box. An image
is first resampled to the scale the networks were trained at (``mm_per_px`` stored in
the weights) or, given the range of grain sizes to find (``size_range_mm``), so that
the geometric mean of that range takes the size of the median training particle
(``particle_px`` in the weights: the networks know particle sizes in pixels, and real
grains are rarely the size of the synthetic ones); when larger than the training
images, it is cut into tiles of the training size that overlap by half; boxes that
touch an inner tile edge are dropped (the particle is whole in a neighbouring tile) and
one NMS over the image merges the rest. The classical baseline
(:mod:`~gsmtools.recognition.classical`) sits behind the same ``recognise(image)``
interface.

The file-level functions write the detections file D_m
(:mod:`~gsmtools.recognition.particles`) and the contours file U_m
(:mod:`~gsmtools.recognition.contours`, root attribute ``source`` = ``"unet"`` or
``"classical"``; ``records/confidence`` the detector score or the region's solidity).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import h5py
import numpy as np

from gsmtools.io.images import folder_images, read_image
from gsmtools.recognition.calibration import find_board
from gsmtools.recognition.classical import ClassicalRecogniser
from gsmtools.recognition.contours import ContourRecords, ContourSettings, write_contours
from gsmtools.recognition.detector import CLASSES, load_detector, nms, predict
from gsmtools.recognition.gsd import GrainSizes, gsd_figure
from gsmtools.recognition.particles import Particle, Recogniser, particle_contour, read_detections, write_detections
from gsmtools.recognition.unet import load_unet, segment_boxes
from gsmtools.scenes.board import BOARD_MM
from gsmtools.shapes.polygon import resample_by_arclength

log = logging.getLogger("gsmtools")

_EDGE_PX = 2


class NeuralRecogniser:
    """Detector + U-Net on whole images (module docstring).

    Parameters
    ----------
    detector_path : path-like
        Detector weights (:mod:`gsmtools.recognition.checkpoint`).
    unet_path : path-like or None
        U-Net weights; ``None`` for a recogniser that only detects.
    score_threshold : float
        Least detection score kept, in [0, 1].
    nms_iou : float
        IoU above which NMS drops the lower-scoring of two boxes.
    mm_per_px : float, optional
        Scale of the images; default: the training scale (no resampling).
    size_range_mm : (2,) sequence of float, optional
        Smallest and largest equivalent diameter of the grains to find, mm (needs
        ``mm_per_px``): the image is resampled so that their geometric mean becomes the
        median training particle; default: resampled to the training scale. It does not
        drop particles outside the range (:func:`within_sizes` does).
    flip_tta : bool
        Detect on the image and its three mirror images, one NMS over all (4x the detector's cost).
    """

    def __init__(self, detector_path: str | os.PathLike, unet_path: str | os.PathLike | None, score_threshold: float,
                 nms_iou: float, mm_per_px: float | None = None,
                 size_range_mm: Sequence[float] | None = None, flip_tta: bool = False) -> None:
        self.detector, det = load_detector(detector_path)
        self.unet = None if unet_path is None else load_unet(unet_path)
        self.train_mm_per_px = float(det["mm_per_px"])
        self.tile_px = int(det["image_px"])
        self.zoom = 1.0 if mm_per_px is None else mm_per_px / self.train_mm_per_px
        if size_range_mm is not None:
            lo, hi = _size_range(size_range_mm)
            if mm_per_px is None:
                raise ValueError("size_range_mm needs the scale mm_per_px of the images")
            if "particle_px" not in det:
                raise ValueError(f"{os.fspath(detector_path)} does not record its training particles' size "
                                 "(particle_px); retrain it (make weights) to recognise by size range")
            self.zoom = float(det["particle_px"]) * mm_per_px / np.sqrt(lo * hi)
        self.score_threshold = score_threshold
        self.nms_iou = nms_iou
        self.flip_tta = flip_tta

    def _resampled(self, image: np.ndarray) -> np.ndarray:
        """The image at the training scale."""
        if self.zoom == 1.0:
            return image
        return cv2.resize(image, None, fx=self.zoom, fy=self.zoom,
                          interpolation=cv2.INTER_AREA if self.zoom < 1 else cv2.INTER_LINEAR)

    def detect(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Boxes (K, 4) row0, col0, row1, col1 in image pixels, scores (K,), class names (K,)."""
        img = self._resampled(image)
        h, w = img.shape[:2]
        t = self.tile_px
        rows = _starts(h, t)
        cols = _starts(w, t)
        tiles, origins = [], []
        for r in rows:
            for c in cols:
                tile = np.zeros((t, t, 3), dtype=np.uint8)
                part = img[r : r + t, c : c + t]
                tile[: part.shape[0], : part.shape[1]] = part
                tiles.append(tile)
                origins.append((r, c))
        boxes, scores, cls = [], [], []
        found = predict(self.detector, np.stack(tiles), self.score_threshold, self.nms_iou, self.flip_tta)
        for tile_out, (r, c) in zip(found, origins):
            b, s, k = tile_out
            inner = np.ones(len(b), dtype=bool)
            if len(rows) > 1 or len(cols) > 1:  # drop boxes cut by an inner tile edge
                inner &= (b[:, 0] > _EDGE_PX) | (r == 0)
                inner &= (b[:, 1] > _EDGE_PX) | (c == 0)
                inner &= (b[:, 2] < t - _EDGE_PX) | (r + t >= h)
                inner &= (b[:, 3] < t - _EDGE_PX) | (c + t >= w)
            boxes.append(b[inner] + [r, c, r, c])
            scores.append(s[inner])
            cls.append(k[inner])
        b, s, k = np.concatenate(boxes), np.concatenate(scores), np.concatenate(cls)
        keep = nms(b, s, self.nms_iou) if len(b) else np.zeros(0, dtype=np.int64)
        return b[keep] / self.zoom, s[keep], np.array([CLASSES[i] for i in k[keep]], dtype=str)

    def segment(self, image: np.ndarray, boxes: np.ndarray, scores: np.ndarray,
                classes: Sequence[str]) -> list[Particle]:
        """Particles of given boxes (K, 4) in image pixels: the U-Net's map over each box's window."""
        if self.unet is None:
            raise ValueError("this recogniser was made without U-Net weights; it can only detect")
        if len(boxes) == 0:
            return []
        img = self._resampled(image)
        out = []
        for box, score, cls, ((r0, c0), prob) in zip(boxes, scores, classes,
                                                     segment_boxes(self.unet, img, np.asarray(boxes) * self.zoom)):
            if self.zoom != 1.0:  # back to the image's own pixels
                side = max(int(round(prob.shape[0] / self.zoom)), 4)
                prob = cv2.resize(prob, (side, side), interpolation=cv2.INTER_LINEAR)
                r0, c0 = int(round(r0 / self.zoom)), int(round(c0 / self.zoom))
            bbox = tuple(int(v) for v in np.rint(box))
            if bbox[2] <= bbox[0] or bbox[3] <= bbox[1]:
                continue
            out.append(Particle(bbox=bbox, score=float(score), cls=str(cls), origin=(r0, c0), prob=prob))
        return out

    def recognise(self, image: np.ndarray) -> list[Particle]:
        """Particles of an (H, W, 3) uint8 RGB image."""
        return self.segment(image, *self.detect(image))


def _size_range(size_range_mm: Sequence[float]) -> tuple[float, float]:
    """A checked (smallest, largest) grain size, mm."""
    lo, hi = (float(v) for v in size_range_mm)
    if not 0 < lo < hi:
        raise ValueError(f"a size range needs 0 < smallest < largest (mm), got {lo} and {hi}")
    return lo, hi


def within_sizes(parts: Sequence[Particle], mm_per_px: float, size_range_mm: Sequence[float]) -> list[Particle]:
    """The particles whose equivalent diameter sqrt(4 A / pi) lies in ``size_range_mm`` (mm), at ``mm_per_px``."""
    lo, hi = _size_range(size_range_mm)
    return [p for p in parts if lo <= np.sqrt(4 * p.area_px / np.pi) * mm_per_px <= hi]


def _starts(n: int, tile: int) -> list[int]:
    """Tile origins covering ``n`` pixels with tiles of ``tile`` overlapping by half."""
    if n <= tile:
        return [0]
    step = tile // 2
    starts = list(range(0, n - tile, step))
    return starts + [n - tile]


def contours_of(per_image: Sequence[Sequence[Particle]], mm_per_px: Sequence[float], heights: Sequence[int],
                settings: ContourSettings, src: Sequence[str]) -> tuple[list[np.ndarray], ContourRecords]:
    """Contours (mm) and records of recognised particles; masks below ``min_area_px`` are skipped."""
    contours, rows, conf, scale, source = [], [], [], [], []
    for i, parts in enumerate(per_image):
        for k, p in enumerate(parts, start=1):
            if p.area_px < settings.min_area_px:
                continue
            xy = particle_contour(p, mm_per_px[i], heights[i], settings.smooth_px)
            contours.append(resample_by_arclength(xy, settings.resample_points))
            rows.append((i, k, p.cls, p.bbox))
            conf.append(p.score)
            scale.append(mm_per_px[i])
            source.append(src[i])
    return contours, ContourRecords.build(rows, np.array(conf), np.array(scale), source)


def _read_scene_images(scenes_path: str | os.PathLike) -> tuple[str, float, np.ndarray]:
    """Material, scale (mm/px) and (S, H, W, 3) images of a scenes file."""
    with h5py.File(scenes_path, "r") as f:
        return str(f.attrs["material"]), float(f.attrs["mm_per_px"]), f["images"][...]


def detect_scenes(scenes_path: str | os.PathLike, detector_path: str | os.PathLike, score_threshold: float,
                  nms_iou: float, out_path: str | os.PathLike, provenance: Mapping[str, Any] | None = None,
                  flip_tta: bool = False) -> int:
    """Detections file D_m of every image of a scenes file; returns the box count."""
    material, mm_per_px, images = _read_scene_images(scenes_path)
    rec = NeuralRecogniser(detector_path, None, score_threshold, nms_iou, mm_per_px, flip_tta=flip_tta)
    t0 = time.perf_counter()
    per_image = []
    for i, img in enumerate(images):
        boxes, scores, classes = rec.detect(img)
        per_image.append([Particle(bbox=tuple(int(v) for v in np.rint(b)), score=float(s), cls=str(c), origin=(0, 0),
                                   prob=np.zeros((1, 1), np.float32))
                          for b, s, c in zip(boxes, scores, classes) if np.rint(b[2]) > np.rint(b[0])
                          and np.rint(b[3]) > np.rint(b[1])])
        log.info("detect %s: image %d/%d, %d boxes", material, i + 1, len(images), len(per_image[-1]))
    n = write_detections(out_path, material, os.fspath(scenes_path), images.shape[1:3], per_image, provenance)
    log.info("%d boxes in %.1f s", n, time.perf_counter() - t0)
    return n


def unet_contours(scenes_path: str | os.PathLike, detections_path: str | os.PathLike, detector_path: str | os.PathLike,
                  unet_path: str | os.PathLike, settings: ContourSettings, out_path: str | os.PathLike,
                  provenance: Mapping[str, Any] | None = None) -> int:
    """Contours file U_m: the U-Net on every box of a detections file; returns the contour count.

    ``detector_path`` only supplies the training scale the U-Net's windows are resampled to.
    """
    material, mm_per_px, images = _read_scene_images(scenes_path)
    det = read_detections(detections_path)
    rec = NeuralRecogniser(detector_path, unet_path, 0.0, 1.0, mm_per_px)
    per_image = []
    for i, img in enumerate(images):
        sel = det["scene"] == i
        per_image.append(rec.segment(img, det["boxes_px"][sel], det["scores"][sel], det["class"][sel]))
        log.info("U-Net %s: image %d/%d, %d particles", material, i + 1, len(images), len(per_image[-1]))
    return _write(material, "unet", per_image, mm_per_px, images.shape[1], settings, scenes_path, out_path, provenance)


def classical_contours(scenes_path: str | os.PathLike, recogniser: ClassicalRecogniser, settings: ContourSettings,
                       out_path: str | os.PathLike, provenance: Mapping[str, Any] | None = None) -> int:
    """Contours file U_m from the classical baseline; returns the contour count."""
    return scene_contours(scenes_path, recogniser, "classical", settings, out_path, provenance)


def scene_contours(scenes_path: str | os.PathLike, recogniser: Recogniser, source: str, settings: ContourSettings,
                   out_path: str | os.PathLike, provenance: Mapping[str, Any] | None = None) -> int:
    """Contours file U_m (root attribute ``source``) from any recogniser of whole images; returns the contour count."""
    material, mm_per_px, images = _read_scene_images(scenes_path)
    per_image = []
    for i, img in enumerate(images):
        per_image.append(recogniser.recognise(img))
        log.info("%s %s: image %d/%d, %d particles", source, material, i + 1, len(images), len(per_image[-1]))
    return _write(material, source, per_image, mm_per_px, images.shape[1], settings, scenes_path, out_path,
                  provenance)


def _write(material: str, source: str, per_image: list[list[Particle]], mm_per_px: float, height: int,
           settings: ContourSettings, scenes_path: str | os.PathLike, out_path: str | os.PathLike,
           provenance: Mapping[str, Any] | None) -> int:
    n_img = len(per_image)
    contours, records = contours_of(per_image, [mm_per_px] * n_img, [height] * n_img, settings,
                                    [os.fspath(scenes_path)] * n_img)
    if not contours:
        raise ValueError(f"no particle of at least {settings.min_area_px} px was recognised in "
                         f"{os.fspath(scenes_path)}; check the images, or lower contours.min_area_px")
    write_contours(out_path, material, source, contours, records, provenance)
    return len(contours)


def recognise_folder(folder: str | os.PathLike, out_path: str | os.PathLike, recogniser_for: Any, source: str,
                     material: str, mm_per_px: float | None, settings: ContourSettings,
                     size_range_mm: Sequence[float] | None = None,
                     gsd_png: str | os.PathLike | None = None) -> tuple[int, int]:
    """Recognise every image of a folder into one contours file U_m, with each photo's
    grain-size distribution (group ``gsd``, :mod:`gsmtools.recognition.gsd`).

    Parameters
    ----------
    folder : path-like
        Folder of photographs, read in name order (:func:`gsmtools.io.images.folder_images`).
    out_path : path-like
        Contours file to write.
    recogniser_for : callable
        ``recogniser_for(mm_per_px) -> Recogniser`` for the scale of an image.
    source : str
        Root attribute ``source`` of the file (``"unet"`` or ``"classical"``).
    material : str
        Root attribute ``material`` of the file.
    mm_per_px : float or None
        Scale of every image; ``None``: found from the calibration board in each image
        (particles on the board are dropped).
    settings : ContourSettings
    size_range_mm : (2,) sequence of float, optional
        Keep only the particles of equivalent diameter in this range, mm (:func:`within_sizes`).
    gsd_png : path-like, optional
        Where to draw the grain-size distributions (:func:`gsmtools.recognition.gsd.gsd_figure`).

    Returns
    -------
    images, contours : int
    """
    paths = folder_images(folder)
    per_image, scales, heights = [], [], []
    for i, path in enumerate(paths):
        img = read_image(path)
        scale = mm_per_px
        board = None
        if scale is None:
            try:
                cal = find_board(img)
            except ValueError as exc:
                raise ValueError(f"{path}: {exc}; or give the scale with --mm-per-px") from None
            scale, board = cal.mm_per_px, cal
            log.info("%s: board found, %.4f mm/px, control-point error %.2f mm", path.name, scale, cal.control_error_mm)
        recogniser: Recogniser = recogniser_for(scale)
        t0 = time.perf_counter()
        parts = recogniser.recognise(img)
        if board is not None:
            centre = board.points_rc.mean(axis=0)
            half = 0.5 * BOARD_MM / scale
            parts = [p for p in parts if np.max(np.abs(0.5 * (np.array(p.bbox[:2]) + p.bbox[2:]) - centre)) > half]
        if size_range_mm is not None:
            parts = within_sizes(parts, scale, size_range_mm)
        log.info("%s (%d/%d): %d particles in %.2f s", path.name, i + 1, len(paths), len(parts),
                 time.perf_counter() - t0)
        per_image.append(parts)
        scales.append(scale)
        heights.append(img.shape[0])
    contours, records = contours_of(per_image, scales, heights, settings, [os.fspath(p) for p in paths])
    if not contours:
        raise ValueError(f"no particle was recognised in the images of {os.fspath(folder)}; check --mm-per-px "
                         "and --method")
    image_of = [src.rsplit("#scene=", 1)[0] for src in records.source]
    sizes = GrainSizes.of(contours, image_of, [os.fspath(p) for p in paths])
    write_contours(out_path, material, source, contours, records, {"folder": os.fspath(folder)}, sizes)
    for im, n, d in zip(sizes.image, sizes.count, sizes.b_axis_mm):
        log.info("%s: %d grains, b-axis D16 %.2f, D50 %.2f, D84 %.2f mm", Path(im).name, n, *d)
    if gsd_png is not None:
        gsd_figure(sizes, image_of, gsd_png, f"{source}: {os.fspath(folder)}")
    return len(paths), len(contours)
