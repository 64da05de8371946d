"""What every recogniser returns, and the detections file D_m.

A recogniser (the YOLO-style detector with the U-Net, :mod:`gsmtools.recognition.recognise`,
or the classical baseline, :mod:`gsmtools.recognition.classical`) turns an RGB image into
a list of :class:`Particle`: a box, a score, a class and a probability map of the
particle over a window of the image. :func:`particle_contour` turns one into a contour in
mm with the sub-pixel code of :mod:`gsmtools.recognition.contours`.

Detections file format (D_m, one HDF5 file per material, D boxes over S images):

``boxes_px`` (D, 4) float64
    row0, col0, row1, col1 of each box in the full image, pixels (row1, col1 exclusive).
``scores`` (D,) float64
    detector confidence (objectness times class probability), in [0, 1].
``scene`` (D,) int64
    index of the image in the scenes file.
``class`` (D,) str
    ``"coarse"`` or ``"sand"``.
root attributes ``material`` (str), ``scenes_file`` (str), ``image_size_px`` (rows, cols
of the images), ``method`` (``"yolo"``), plus the provenance attributes of
:func:`gsmtools.io.h5.atomic_h5`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import h5py
import numpy as np

from gsmtools.io.h5 import atomic_h5
from gsmtools.recognition.contours import mask_to_contour


@dataclass(frozen=True, eq=False)
class Particle:
    """One recognised particle.

    Parameters
    ----------
    bbox : (4,) tuple of int
        row0, col0, row1, col1 (exclusive) of its box in the image, pixels.
    score : float
        Confidence in [0, 1].
    cls : str
        ``"coarse"`` or ``"sand"``.
    origin : (2,) tuple of int
        (row, col) in the image of ``prob[0, 0]``.
    prob : (h, w) ndarray of float
        Probability that each pixel of the window belongs to the particle, in [0, 1].
    """

    bbox: tuple[int, int, int, int]
    score: float
    cls: str
    origin: tuple[int, int]
    prob: np.ndarray

    def __post_init__(self) -> None:
        r0, c0, r1, c1 = self.bbox
        if not (r1 > r0 and c1 > c0):
            raise ValueError(f"empty box {self.bbox}")
        if self.prob.ndim != 2:
            raise ValueError(f"prob must be 2-D, got shape {self.prob.shape}")

    @property
    def area_px(self) -> int:
        """Pixels with probability >= 0.5."""
        return int(np.count_nonzero(self.prob >= 0.5))

    def full_mask(self, shape: tuple[int, int]) -> np.ndarray:
        """Boolean (H, W) mask of the particle in an image of ``shape``."""
        out = np.zeros(shape, dtype=bool)
        r0, c0 = self.origin
        h, w = self.prob.shape
        ra, ca, rb, cb = max(r0, 0), max(c0, 0), min(r0 + h, shape[0]), min(c0 + w, shape[1])
        if rb > ra and cb > ca:
            out[ra:rb, ca:cb] = self.prob[ra - r0 : rb - r0, ca - c0 : cb - c0] >= 0.5
        return out


class Recogniser(Protocol):
    """Anything that finds particles in an RGB image."""

    def recognise(self, image: np.ndarray) -> list[Particle]:
        """Particles of an (H, W, 3) uint8 RGB image."""


def particle_contour(particle: Particle, mm_per_px: float, image_height: int, smooth_px: float) -> np.ndarray:
    """Contour (n, 2) in mm, CCW, of the largest component of a particle's mask.

    See :func:`gsmtools.recognition.contours.mask_to_contour` for the frame and the smoothing.
    """
    return mask_to_contour(particle.prob, mm_per_px, particle.origin, image_height=image_height,
                           smooth_px=smooth_px)


def write_detections(
    path: str | os.PathLike,
    material: str,
    scenes_file: str,
    image_size_px: tuple[int, int],
    per_image: Sequence[Sequence[Particle]],
    provenance: Mapping[str, Any] | None = None,
) -> int:
    """Write the detections file D_m (format in the module docstring); returns the box count."""
    boxes = [p.bbox for ps in per_image for p in ps]
    with atomic_h5(path, provenance) as f:
        f.attrs["material"] = material
        f.attrs["scenes_file"] = scenes_file
        f.attrs["image_size_px"] = np.asarray(image_size_px, dtype=np.int64)
        f.attrs["method"] = "yolo"
        d = f.create_dataset("boxes_px", data=np.asarray(boxes, dtype=np.float64).reshape(-1, 4))
        d.attrs["columns"] = "row0, col0, row1, col1 (exclusive), pixels"
        f.create_dataset("scores", data=np.array([p.score for ps in per_image for p in ps], dtype=np.float64))
        f.create_dataset("scene", data=np.concatenate(
            [np.full(len(ps), i, dtype=np.int64) for i, ps in enumerate(per_image)] or [np.zeros(0, np.int64)]))
        f.create_dataset("class", data=[p.cls for ps in per_image for p in ps], dtype=h5py.string_dtype())
    return len(boxes)


def read_detections(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a detections file: ``boxes_px`` (D, 4), ``scores`` (D,), ``scene`` (D,), ``class`` (D,) str."""
    with h5py.File(path, "r") as f:
        return {
            "boxes_px": f["boxes_px"][...],
            "scores": f["scores"][...],
            "scene": f["scene"][...],
            "class": np.asarray(f["class"].asstr()[...], dtype=str),
        }
