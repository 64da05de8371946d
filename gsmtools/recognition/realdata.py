"""Labelled real photographs for training and scoring the grain segmenter.

A *labelled set* is a folder of photographs with instance labels in one of two forms:

``label_image``
    one integer label image per photo, next to it, named ``<photo stem><suffix>``
    (ImageGrains' convention, ``suffix`` ``"_mask.tif"``): 0 background, 1..N a grain.
    Any integer type; it must have the photo's rows and columns.
``coco``
    a COCO instance file (JSON, ``images``, ``annotations`` with ``segmentation``
    polygons, ``categories``). Each image is found by the base name of its
    ``file_name`` in the set's folder (exports often carry a path of their own, such as
    ``../images/x.png``). Images the file lists without any grain annotation are left
    out (logged), whether or not they are in the folder; photos of the folder the file
    does not list are not read (one folder may serve a training and a validation file).
    Annotations of ``grain_categories`` become grains; ``background_categories`` (e.g. the
    belt under the rocks) become known background; other categories are left unknown.
    Pixels covered by two grain polygons (coarse polygons overlap) are unknown: the true
    boundary lies somewhere inside them.

Every photo carries a scale (``mm_per_px``: one value for the set, or a CSV file with a
``name`` column of photo stems and a ``mm_per_px`` or ``resolution`` column) and the
size range of the grains it shows (``size_mm``, smallest and largest equivalent
diameter, mm), which fix the zoom the segmenter sees it at
(:func:`gsmtools.recognition.segmenter.view_zoom`), as ``gsm recognise --size-mm`` does.

``partial: true`` marks sets in which only some grains are outlined: every pixel not
inside a labelled polygon (or label) is *unknown* and left out of the loss, not taken
for background. A fully labelled set's unlabelled pixels are background.

Bad input stops with a ``ValueError`` that names the file: a label image whose shape
differs from its photo, a COCO file naming a labelled image that is not in the folder, a
photo of a ``label_image`` folder without its label image, a scale <= 0.
"""

from __future__ import annotations

import csv
import json
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from gsmtools.io.images import IMAGE_SUFFIXES, read_image

log = logging.getLogger("gsmtools")

LABEL_FORMATS = ("label_image", "coco")


@dataclass(frozen=True, eq=False)
class LabelledPhoto:
    """One photograph with instance labels.

    Parameters
    ----------
    name : str
        Path of the photo (for messages and provenance).
    image : (H, W, 3) ndarray of uint8
        RGB.
    labels : (H, W) ndarray of int32
        0 background (or unknown), 1..N a grain.
    known : (H, W) ndarray of bool
        Pixels whose label is known (all of them in a fully labelled photo).
    mm_per_px : float
        Scale, mm per pixel (> 0).
    size_mm : (2,) tuple of float
        Smallest and largest equivalent diameter of the grains it shows, mm.
    """

    name: str
    image: np.ndarray
    labels: np.ndarray
    known: np.ndarray
    mm_per_px: float
    size_mm: tuple[float, float]

    def __post_init__(self) -> None:
        h, w = self.image.shape[:2]
        if self.image.ndim != 3 or self.image.shape[2] != 3 or self.image.dtype != np.uint8:
            raise ValueError(f"{self.name}: image must be (H, W, 3) uint8, got {self.image.shape} {self.image.dtype}")
        if self.labels.shape != (h, w) or self.known.shape != (h, w):
            raise ValueError(f"{self.name}: labels {self.labels.shape} and known {self.known.shape} must have the "
                             f"photo's shape {(h, w)}")
        if not (np.isfinite(self.mm_per_px) and self.mm_per_px > 0):
            raise ValueError(f"{self.name}: scale must be > 0 mm/px, got {self.mm_per_px}")
        lo, hi = self.size_mm
        if not 0 < lo < hi:
            raise ValueError(f"{self.name}: size range needs 0 < smallest < largest (mm), got {self.size_mm}")

    @property
    def grain_count(self) -> int:
        return int(len(np.unique(self.labels[self.labels > 0])))


@dataclass(frozen=True)
class LabelledSet:
    """Where a set of labelled photos lives and how to read it (module docstring).

    Parameters
    ----------
    name : str
        Short name (logs, weights provenance).
    folder : path-like
        Folder of the photos.
    format : str
        ``"label_image"`` or ``"coco"``.
    size_mm : (2,) sequence of float
        Smallest and largest equivalent diameter of the grains, mm.
    mm_per_px : float, optional
        Scale of every photo, mm per pixel; or give ``mm_per_px_csv``.
    mm_per_px_csv : path-like, optional
        CSV of per-photo scales (``name`` = photo stem; ``mm_per_px`` or ``resolution``).
    suffix : str
        Label image of photo ``x.jpg`` is ``x<suffix>`` (``label_image``).
    coco : path-like, optional
        The COCO file (``coco``).
    grain_categories, background_categories : sequence of str
        COCO category names taken for grains and for known background.
    partial : bool
        Only some grains are labelled: unlabelled pixels are unknown (module docstring).
    photos : sequence of str, optional
        Photo stems to use (default all): how a cross-validation fold holds one out.
    """

    name: str
    folder: str | os.PathLike
    format: str
    size_mm: Sequence[float]
    mm_per_px: float | None = None
    mm_per_px_csv: str | os.PathLike | None = None
    suffix: str = "_mask.tif"
    coco: str | os.PathLike | None = None
    grain_categories: Sequence[str] = ("grain",)
    background_categories: Sequence[str] = ()
    partial: bool = False
    photos: Sequence[str] | None = field(default=None)

    def __post_init__(self) -> None:
        if self.format not in LABEL_FORMATS:
            raise ValueError(f"labelled set {self.name}: format must be one of {LABEL_FORMATS}, got {self.format!r}")
        if (self.mm_per_px is None) == (self.mm_per_px_csv is None):
            raise ValueError(f"labelled set {self.name}: give the scale as mm_per_px or as mm_per_px_csv (one of them)")
        if self.mm_per_px is not None and not self.mm_per_px > 0:
            raise ValueError(f"labelled set {self.name} ({os.fspath(self.folder)}): mm_per_px must be > 0, got "
                             f"{self.mm_per_px}")
        if self.format == "coco" and self.coco is None:
            raise ValueError(f"labelled set {self.name}: format coco needs the COCO file (coco)")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> LabelledSet:
        """From one entry of ``recognition.grains.training.real`` (a mapping of the fields above)."""
        args = dict(cfg)
        for key in ("size_mm", "grain_categories", "background_categories", "photos"):
            if args.get(key) is not None:
                args[key] = tuple(args[key])
        args.pop("split", None)
        return cls(**args)

    def load(self) -> list[LabelledPhoto]:
        """Every photo of the set with its labels (module docstring); raises ValueError naming a bad file."""
        folder = Path(self.folder)
        if not folder.is_dir():
            raise ValueError(f"labelled set {self.name}: {os.fspath(folder)} is not a folder "
                             "(see docs/recognition.md: the real photos are not in the repository)")
        photos = _read_coco(self, folder) if self.format == "coco" else _read_label_images(self, folder)
        if self.photos is not None:
            missing = set(self.photos) - {Path(p[0]).stem for p in photos}
            if missing:
                raise ValueError(f"labelled set {self.name}: photos {sorted(missing)} are not in {os.fspath(folder)}")
            photos = [p for p in photos if Path(p[0]).stem in self.photos]
        scales = self._scales([Path(p[0]) for p in photos])
        lo, hi = (float(v) for v in self.size_mm)
        return [LabelledPhoto(name=os.fspath(path), image=img, labels=lab, known=known, mm_per_px=scales[Path(path)],
                              size_mm=(lo, hi)) for path, img, lab, known in photos]

    def _scales(self, paths: Sequence[Path]) -> dict[Path, float]:
        if self.mm_per_px is not None:
            return {p: float(self.mm_per_px) for p in paths}
        table = read_scales(self.mm_per_px_csv)
        out = {}
        for p in paths:
            if p.stem not in table:
                raise ValueError(f"{os.fspath(self.mm_per_px_csv)} gives no scale for photo {p.stem} ({p}); add a row")
            out[p] = table[p.stem]
        return out


def read_scales(path: str | os.PathLike) -> dict[str, float]:
    """Per-photo scales of a CSV (columns ``name`` and ``mm_per_px`` or ``resolution``), mm per pixel."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "name" not in rows[0] or not ({"mm_per_px", "resolution"} & set(rows[0])):
        raise ValueError(f"{os.fspath(path)} needs the columns name and mm_per_px (or resolution)")
    column = "mm_per_px" if "mm_per_px" in rows[0] else "resolution"
    out = {}
    for row in rows:
        try:
            value = float(row[column])
        except (TypeError, ValueError):
            raise ValueError(f"{os.fspath(path)}: scale {row[column]!r} of {row['name']} is not a number") from None
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{os.fspath(path)}: scale of {row['name']} must be > 0 mm/px, got {value}")
        out[row["name"]] = value
    return out


def _read_label_images(spec: LabelledSet, folder: Path) -> list[tuple[Path, np.ndarray, np.ndarray, np.ndarray]]:
    suffix = spec.suffix.lower()
    paths = sorted(p for p in folder.iterdir()
                   if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.lower().endswith(suffix))
    if spec.photos is not None:
        paths = [p for p in paths if p.stem in spec.photos]
    if not paths:
        raise ValueError(f"labelled set {spec.name}: no photo ({', '.join(IMAGE_SUFFIXES)}) in {os.fspath(folder)}")
    out = []
    for path in paths:
        label_path = path.with_name(path.stem + spec.suffix)
        if not label_path.exists():
            raise ValueError(f"{path} has no label image {label_path.name} (unlabelled photo in a training folder); "
                             f"label it, move it out of {os.fspath(folder)}, or list the photos to use")
        image = read_image(path)
        labels = cv2.imread(os.fspath(label_path), cv2.IMREAD_UNCHANGED)
        if labels is None:
            raise ValueError(f"{label_path} is not a readable label image")
        if labels.ndim != 2 or labels.dtype.kind not in "iu":
            raise ValueError(f"{label_path} must be a one-channel integer label image, got shape {labels.shape} "
                             f"{labels.dtype}")
        if labels.shape != image.shape[:2]:
            raise ValueError(f"{label_path} has shape {labels.shape} but its photo {path.name} has "
                             f"{image.shape[:2]}; label images must match their photo pixel for pixel")
        labels = labels.astype(np.int64)
        if labels.min() < 0:
            raise ValueError(f"{label_path} has negative labels")
        if not labels.any() and spec.partial:
            raise ValueError(f"{label_path} labels no grain, and the set is partial: nothing is known in {path}")
        known = labels > 0 if spec.partial else np.ones(labels.shape, dtype=bool)
        out.append((path, image, _compact(labels), known))
    return out


def _compact(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 1..N (int32), 0 kept."""
    values, inverse = np.unique(labels, return_inverse=True)
    if values[0] != 0:
        inverse = inverse + 1
    return inverse.reshape(labels.shape).astype(np.int32)


def _read_coco(spec: LabelledSet, folder: Path) -> list[tuple[Path, np.ndarray, np.ndarray, np.ndarray]]:
    coco_path = Path(spec.coco)
    try:
        data = json.loads(coco_path.read_text())
        images, annotations, categories = data["images"], data["annotations"], data["categories"]
    except FileNotFoundError:
        raise ValueError(f"labelled set {spec.name}: COCO file {os.fspath(coco_path)} does not exist") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{os.fspath(coco_path)} is not a COCO instance file ({exc})") from None
    names = {c["id"]: c["name"] for c in categories}
    grain = {i for i, n in names.items() if n in spec.grain_categories}
    ground = {i for i, n in names.items() if n in spec.background_categories}
    if not grain:
        raise ValueError(f"{os.fspath(coco_path)} has none of the grain categories {list(spec.grain_categories)} "
                         f"(it has {sorted(names.values())})")
    by_image: dict[int, list[dict]] = {}
    for ann in annotations:
        by_image.setdefault(ann["image_id"], []).append(ann)
    wanted = [im for im in images if (spec.photos is None or Path(im["file_name"]).stem in spec.photos)
              and any(a["category_id"] in grain for a in by_image.get(im["id"], []))]
    if len(wanted) < len(images):
        log.info("%s: %d of the %d images of %s have no %s annotation and are left out", spec.name,
                 len(images) - len(wanted), len(images), os.fspath(coco_path), "/".join(spec.grain_categories))
    if not wanted:
        raise ValueError(f"{os.fspath(coco_path)} labels no grain ({'/'.join(spec.grain_categories)}) in any image "
                         f"{'of ' + str(list(spec.photos)) if spec.photos is not None else ''}")
    missing = [im["file_name"] for im in wanted if not (folder / Path(im["file_name"]).name).exists()]
    if missing:
        raise ValueError(f"{os.fspath(coco_path)} names {len(missing)} labelled image(s) not in {os.fspath(folder)}, "
                         f"e.g. {missing[0]!r}; put them there or point the set's folder at them")
    out = []
    for im in wanted:
        path = folder / Path(im["file_name"]).name
        anns = by_image[im["id"]]
        image = read_image(path)
        h, w = image.shape[:2]
        if (im.get("height", h), im.get("width", w)) != (h, w):
            raise ValueError(f"{os.fspath(coco_path)} gives {path.name} the size {im.get('height')} x {im.get('width')}"
                             f" but the image is {h} x {w}")
        labels = np.zeros((h, w), dtype=np.int32)
        cover = np.zeros((h, w), dtype=np.int32)
        ground_mask = np.zeros((h, w), dtype=np.uint8)
        k = 0
        for ann in anns:
            polys = [np.round(np.asarray(s, dtype=np.float64).reshape(-1, 2)).astype(np.int32)
                     for s in ann.get("segmentation", []) if isinstance(s, list) and len(s) >= 6]
            if not polys:
                continue
            if ann["category_id"] in ground:
                cv2.fillPoly(ground_mask, polys, 1)
            elif ann["category_id"] in grain:
                k += 1
                one = np.zeros((h, w), dtype=np.uint8)
                cv2.fillPoly(one, polys, 1)
                labels[one > 0] = k
                cover += one
        overlap = cover > 1
        labels[overlap] = 0
        if spec.partial:
            known = (cover == 1) | ((ground_mask > 0) & (cover == 0))
        else:
            known = ~overlap
        out.append((path, image, _compact(labels), known))
    return out
