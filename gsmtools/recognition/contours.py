"""Masks to sub-pixel particle contours, and the ground-truth contours file U_m.

A mask (binary, or a float probability map from a segmenter) becomes a closed polygon by
marching squares on its 0.5 iso-line, after a light Gaussian smoothing. Only the outer
boundary of the largest connected component is kept. Positions go from image (row, col)
to physical (x, y) millimetres through :mod:`gsmtools.shapes.frame`; the result is
counter-clockwise in the physical frame (x right, y up).

Contours file format (written by :func:`write_contours`, read by
:func:`read_contours`), one HDF5 file per material, N records:

``contours/points`` (P, 2) float64, mm; ``contours/offsets`` (N + 1,) int64
    ragged contours (see :func:`gsmtools.io.h5.write_ragged`); each closed, CCW, resampled
    to uniform arc length, last point not repeated.
``records/scene`` (N,) int64
    index of the scene in the scenes file.
``records/instance`` (N,) int64
    label value of the particle in that scene's label map (ground truth), or the 1-based
    number of the detection in that scene (recognised contours).
``records/class`` (N,) str
    ``"coarse"`` or ``"sand"``.
``records/bbox_px`` (N, 4) int64
    tight pixel box of the mask: row0, col0, row1, col1 (row1, col1 exclusive).
``records/confidence`` (N,) float64
    1.0 for ground truth; the detector's score (U-Net) or the region's solidity (classical).
``records/mm_per_px`` (N,) float64
    image scale, mm per pixel.
``records/source`` (N,) str
    ``"<scenes file>#scene=<index>"``.
``gsd/...``, only in files of photographs (``gsm recognise``)
    the grain-size distribution of each photo: :mod:`gsmtools.recognition.gsd`.
root attributes ``material`` (str), ``source`` (``"ground_truth"``, ``"unet"``,
``"classical"`` or ``"grains"``: see :mod:`gsmtools.recognition.recognise` and
:mod:`gsmtools.recognition.grains`), plus the provenance attributes of
:func:`gsmtools.io.h5.atomic_h5`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import cv2
import h5py
import numpy as np
from scipy import ndimage

from gsmtools.io.h5 import atomic_h5, read_ragged, write_ragged
from gsmtools.shapes.frame import pixels_to_mm
from gsmtools.shapes.polygon import ensure_ccw, resample_by_arclength, signed_area

if TYPE_CHECKING:
    from gsmtools.recognition.gsd import GrainSizes

_CROP_MARGIN_PX = 3


@dataclass(frozen=True)
class ContourSettings:
    """Knobs of contour extraction.

    Parameters
    ----------
    resample_points : int
        Number of vertices of each stored contour (uniform arc length), default 256.
    min_area_px : int
        Masks with fewer pixels than this are skipped (default 20).
    smooth_px : float
        Standard deviation, pixels, of the Gaussian applied to the mask before the
        0.5 iso-line is traced (default 0.7; 0 disables it).
    """

    resample_points: int = 256
    min_area_px: int = 20
    smooth_px: float = 0.7

    def __post_init__(self) -> None:
        if self.resample_points < 8:
            raise ValueError(f"resample_points must be >= 8, got {self.resample_points}")
        if self.min_area_px < 1:
            raise ValueError(f"min_area_px must be >= 1, got {self.min_area_px}")
        if self.smooth_px < 0:
            raise ValueError(f"smooth_px must be >= 0, got {self.smooth_px}")


def _segment_table() -> dict[int, list[tuple[int, int]]]:
    """Marching-squares segments per cell case, oriented with the inside on the left.

    Corners of a cell: a (top-left, bit 1), b (top-right, 2), c (bottom-right, 4),
    d (bottom-left, 8). Edges: 0 top (a-b), 1 right (b-c), 2 bottom (d-c), 3 left (a-d).
    Saddle cases 5 and 10 appear twice: key 5 / 10 with the two inside corners joined
    through the cell centre, keys 16 + 5 / 16 + 10 with them apart.
    """
    corner = {0: (0.0, 0.0), 1: (1.0, 0.0), 2: (1.0, 1.0), 3: (0.0, 1.0)}  # (u=col, v=row)
    mid = {0: (0.5, 0.0), 1: (1.0, 0.5), 2: (0.5, 1.0), 3: (0.0, 0.5)}
    ends = {0: {0, 1}, 1: {1, 2}, 2: {3, 2}, 3: {0, 3}}  # corners of each edge
    pairs = {  # unoriented edge pairs of each case
        1: [(3, 0)], 2: [(0, 1)], 3: [(3, 1)], 4: [(1, 2)], 5: [(0, 1), (2, 3)],
        6: [(0, 2)], 7: [(3, 2)], 8: [(2, 3)], 9: [(0, 2)], 10: [(3, 0), (1, 2)],
        11: [(1, 2)], 12: [(3, 1)], 13: [(0, 1)], 14: [(3, 0)],
        21: [(3, 0), (1, 2)], 26: [(0, 1), (2, 3)],
    }
    table = {}
    for case, edges in pairs.items():
        inside = [bool(case >> k & 1) for k in range(4)]
        oriented = []
        for p, q in edges:
            shared = ends[p] & ends[q]
            k = shared.pop() if shared else 0  # the cut-off corner, or any corner for a straight cut
            (pu, pv), (qu, qv), (cu, cv) = mid[p], mid[q], corner[k]
            left = (qu - pu) * (cv - pv) - (qv - pv) * (cu - pu) < 0  # left of p->q, v pointing down
            oriented.append((p, q) if left == inside[k] else (q, p))
        table[case] = oriented
    return table


_SEGMENTS = _segment_table()


def _iso_loops(f: np.ndarray, level: float = 0.5) -> list[np.ndarray]:
    """All closed iso-lines of ``f`` at ``level``, as (n, 2) (row, col) arrays.

    ``f`` must be below ``level`` on its whole border so that every loop closes.
    """
    h, w = f.shape
    inside = f >= level
    a, b, c, d = inside[:-1, :-1], inside[:-1, 1:], inside[1:, 1:], inside[1:, :-1]
    case = a * 1 + b * 2 + c * 4 + d * 8
    centre = 0.25 * (f[:-1, :-1] + f[:-1, 1:] + f[1:, 1:] + f[1:, :-1]) >= level
    case = np.where(((case == 5) | (case == 10)) & ~centre, case + 16, case)
    n_h = h * (w - 1)  # horizontal edges first: (i, j)-(i, j+1), then vertical (i, j)-(i+1, j)
    starts, ends = [], []
    for key, segs in _SEGMENTS.items():
        ii, jj = np.nonzero(case == key)
        if ii.size == 0:
            continue
        edge_id = (ii * (w - 1) + jj, ii * w + jj + 1 + n_h, (ii + 1) * (w - 1) + jj, ii * w + jj + n_h)
        for p, q in segs:
            starts.append(edge_id[p])
            ends.append(edge_id[q])
    if not starts:
        return []
    start = np.concatenate(starts)
    end = np.concatenate(ends)
    by_start = np.full(n_h + (h - 1) * w, -1, dtype=np.int64)
    by_start[start] = np.arange(start.size)
    nxt = by_start[end]
    pos = _edge_positions(f, start, n_h, level)
    seen = np.zeros(start.size, dtype=bool)
    loops = []
    for s0 in range(start.size):
        if seen[s0]:
            continue
        order = []
        s = s0
        while not seen[s]:
            seen[s] = True
            order.append(s)
            s = nxt[s]
        loops.append(pos[order])
    return loops


def _edge_positions(f: np.ndarray, edge: np.ndarray, n_h: int, level: float) -> np.ndarray:
    """Sub-pixel (row, col) where the iso-line crosses each edge (linear interpolation)."""
    w = f.shape[1]
    horiz = edge < n_h
    r = np.where(horiz, edge // (w - 1), (edge - n_h) // w)
    c = np.where(horiz, edge % (w - 1), (edge - n_h) % w)
    r2 = np.where(horiz, r, r + 1)
    c2 = np.where(horiz, c + 1, c)
    f1, f2 = f[r, c], f[r2, c2]
    t = np.clip((level - f1) / (f2 - f1), 0.0, 1.0)
    return np.column_stack([r + t * (r2 - r), c + t * (c2 - c)])


def mask_to_contour(
    mask: np.ndarray,
    mm_per_px: float,
    origin_rc: tuple[float, float] = (0, 0),
    *,
    image_height: int,
    smooth_px: float = 0.7,
) -> np.ndarray:
    """Sub-pixel outer contour of the largest connected component of a mask.

    Parameters
    ----------
    mask : (h, w) ndarray of bool, int or float
        Binary mask or probability map in [0, 1]; foreground is ``>= 0.5``.
    mm_per_px : float
        Image scale, millimetres per pixel.
    origin_rc : (2,) tuple of float
        (row, col) in the full image of the mask's element [0, 0] (a crop's offset).
    image_height : int
        Number of rows of the full image (fixes the physical y axis).
    smooth_px : float
        Standard deviation, pixels, of a Gaussian smoothing before tracing (0: none).

    Returns
    -------
    (n, 2) ndarray of float, mm
        Closed counter-clockwise polygon (x, y) in the physical frame, last vertex not
        repeated; vertices about one per pixel of perimeter.

    Raises
    ------
    ValueError
        If the mask has no foreground pixel.
    """
    f = np.asarray(mask, dtype=np.float64)
    if f.ndim != 2:
        raise ValueError(f"mask must be 2-D, got shape {f.shape}")
    count, comp = cv2.connectedComponents((f >= 0.5).astype(np.uint8), connectivity=8)
    if count < 2:
        raise ValueError("mask has no foreground pixel (nothing >= 0.5)")
    areas = np.bincount(comp.ravel())[1:]
    keep = comp == 1 + int(np.argmax(areas))
    near = cv2.dilate(keep.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    f = np.where(near, f, 0.0)
    pad = 2 + int(np.ceil(3 * smooth_px))
    f = np.pad(f, pad)
    if smooth_px > 0:
        f = ndimage.gaussian_filter(f, smooth_px, mode="constant", truncate=3.0)
    loops = _iso_loops(f)
    outer = max(loops, key=lambda rc: abs(signed_area(rc)))
    outer = outer + (np.asarray(origin_rc, dtype=np.float64) - pad)
    return ensure_ccw(pixels_to_mm(outer, image_height, mm_per_px))


def extract_ground_truth(
    scenes_path: str | os.PathLike,
    out_path: str | os.PathLike,
    settings: ContourSettings,
    provenance: Mapping[str, Any] | None = None,
) -> int:
    """Write the contours file U_m of every fully visible particle of a scenes file.

    Parameters
    ----------
    scenes_path : path-like
        Scenes file written by :func:`gsmtools.scenes.synthetic.write_scenes`.
    out_path : path-like
        Contours file to write (format in the module docstring).
    settings : ContourSettings
    provenance : mapping, optional
        Config values stored with the file.

    Returns
    -------
    int
        Number of contours written.

    Raises
    ------
    ValueError
        If no particle of the scenes file is fully visible and large enough.
    """
    src = os.fspath(scenes_path)
    contours, rows = [], []
    with h5py.File(scenes_path, "r") as f:
        material = str(f.attrs["material"])
        mm_per_px = float(f.attrs["mm_per_px"])
        inst = f["instances"]
        inst_scene = inst["scene"][...]
        inst_label = inst["label"][...]
        inst_class = np.asarray(inst["class"].asstr()[...], dtype=str)
        visible = inst["fully_visible"][...]
        labels_ds = f["labels"]
        h, w = labels_ds.shape[1:]
        for s in np.unique(inst_scene[visible]):
            labels = labels_ds[s]
            boxes = ndimage.find_objects(labels)
            for i in np.nonzero(visible & (inst_scene == s))[0]:
                label = int(inst_label[i])
                rs, cs = boxes[label - 1]
                r0, c0 = max(rs.start - _CROP_MARGIN_PX, 0), max(cs.start - _CROP_MARGIN_PX, 0)
                r1, c1 = min(rs.stop + _CROP_MARGIN_PX, h), min(cs.stop + _CROP_MARGIN_PX, w)
                mask = labels[r0:r1, c0:c1] == label
                if mask.sum() < settings.min_area_px:
                    continue
                xy = mask_to_contour(mask, mm_per_px, (r0, c0), image_height=h, smooth_px=settings.smooth_px)
                contours.append(resample_by_arclength(xy, settings.resample_points))
                rows.append((int(s), label, inst_class[i], (rs.start, cs.start, rs.stop, cs.stop)))
    if not contours:
        raise ValueError(
            f"no fully visible particle of at least {settings.min_area_px} px in {src}; "
            "use fewer or smaller particles per scene, or bigger images"
        )
    write_contours(out_path, material, "ground_truth", contours,
                   ContourRecords.build(rows, np.ones(len(rows)), mm_per_px, src), provenance)
    return len(contours)


@dataclass(frozen=True)
class ContourRecords:
    """Per-contour provenance columns of a contours file (N records).

    Parameters
    ----------
    scene, instance : (N,) ndarray of int64
        Scene index and instance number in that scene (ground truth: label value;
        recognised: 1-based detection number).
    classes : (N,) ndarray of str
        ``"coarse"`` or ``"sand"``.
    bbox_px : (N, 4) ndarray of int64
        row0, col0, row1, col1 (exclusive), pixels.
    confidence : (N,) ndarray of float
        1.0 for ground truth, the recogniser's score otherwise.
    mm_per_px : (N,) ndarray of float
        Image scale of each record, mm per pixel.
    source : (N,) ndarray of str
        ``"<image file>#scene=<index>"``.
    """

    scene: np.ndarray
    instance: np.ndarray
    classes: np.ndarray
    bbox_px: np.ndarray
    confidence: np.ndarray
    mm_per_px: np.ndarray
    source: np.ndarray

    @classmethod
    def build(cls, rows: list[tuple[int, int, str, tuple[int, int, int, int]]], confidence: np.ndarray,
              mm_per_px: float | np.ndarray, src: str | Sequence[str]) -> ContourRecords:
        """Columns from rows ``(scene, instance, class, (row0, col0, row1, col1))``.

        ``mm_per_px`` and ``src`` (the image file) are one value for all rows or one per row.
        """
        n = len(rows)
        src = [src] * n if isinstance(src, str) else list(src)
        return cls(
            scene=np.array([r[0] for r in rows], dtype=np.int64),
            instance=np.array([r[1] for r in rows], dtype=np.int64),
            classes=np.array([r[2] for r in rows], dtype=str),
            bbox_px=np.array([r[3] for r in rows], dtype=np.int64).reshape(-1, 4),
            confidence=np.asarray(confidence, dtype=np.float64),
            mm_per_px=np.broadcast_to(np.asarray(mm_per_px, dtype=np.float64), (n,)).copy(),
            source=np.array([f"{s}#scene={r[0]}" for s, r in zip(src, rows)], dtype=str).reshape(n),
        )


def write_contours(
    out_path: str | os.PathLike,
    material: str,
    source: str,
    contours: list[np.ndarray],
    records: ContourRecords,
    provenance: Mapping[str, Any] | None = None,
    gsd: GrainSizes | None = None,
) -> None:
    """Write a contours file U_m atomically (format in the module docstring).

    Parameters
    ----------
    out_path : path-like
    material : str
        Root attribute ``material``.
    source : str
        Root attribute ``source``: ``"ground_truth"``, ``"unet"``, ``"classical"`` or ``"grains"``.
    contours : list of N (n, 2) ndarray of float, mm
    records : ContourRecords
        One row per contour.
    provenance : mapping, optional
        Config values stored with the file.
    gsd : GrainSizes, optional
        Grain-size distribution of the photos, written as group ``gsd``.
    """
    if len(records.scene) != len(contours):
        raise ValueError(f"{len(contours)} contours but {len(records.scene)} records")
    with atomic_h5(out_path, provenance) as f:
        f.attrs["material"] = material
        f.attrs["source"] = source
        write_ragged(f.create_group("contours"), contours, unit="mm")
        rec = f.create_group("records")
        rec.create_dataset("scene", data=records.scene)
        rec.create_dataset("instance", data=records.instance)
        rec.create_dataset("class", data=records.classes.astype(object), dtype=h5py.string_dtype())
        box = rec.create_dataset("bbox_px", data=records.bbox_px)
        box.attrs["columns"] = "row0, col0, row1, col1 (exclusive)"
        rec.create_dataset("confidence", data=records.confidence)
        scale = rec.create_dataset("mm_per_px", data=records.mm_per_px)
        scale.attrs["unit"] = "mm/px"
        rec.create_dataset("source", data=records.source.astype(object), dtype=h5py.string_dtype())
        if gsd is not None:
            gsd.write(f.create_group("gsd"))


def read_contours(path: str | os.PathLike) -> tuple[list[np.ndarray], dict[str, np.ndarray], dict[str, Any]]:
    """Read a contours file.

    Returns
    -------
    contours : list of (n, 2) ndarray of float, mm
    records : dict of str to (N, ...) ndarray
        ``scene``, ``instance``, ``class``, ``bbox_px``, ``confidence``, ``mm_per_px``,
        ``source`` (string columns as ``str`` arrays).
    attrs : dict
        Root attributes (``material``, ``source``, provenance).
    """
    with h5py.File(path, "r") as f:
        contours = read_ragged(f["contours"])
        records = {}
        for name, ds in f["records"].items():
            records[name] = np.asarray(ds.asstr()[...], dtype=str) if ds.dtype.kind == "O" else ds[...]
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return contours, records, attrs
