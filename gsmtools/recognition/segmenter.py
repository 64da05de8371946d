"""A whole-image grain segmenter: per pixel background, grain interior or grain boundary.

Why this method (docs/recognition.md, "The grain segmenter"): real photos of gravel-sand
mixtures are crowded; most grains touch a neighbour or sink into sand, and the
detector + U-Net of the paper, which first proposes boxes of fully visible particles,
never proposes two thirds of the grains a person outlines on them. A fully
convolutional network that labels every pixel sees all grains at once, and the third
class, a band of ``boundary_px`` just inside each grain's outline, is what separates
touching grains: their interiors are apart even where their masks touch, so the
connected interiors are the grains, and each grows back over its band
(:mod:`gsmtools.recognition.grains`). This is the three-class formulation that won the
2018 Data Science Bowl's crowded-nuclei segmentation in its simplest form (Caicedo et al.
2019, Cytometry A 95: 952); it trains from scratch on one CPU core in minutes, where
Cellpose-style flow fields or SAM-sized models (ImageGrains 2.0, OrthoSAM) would not.

Network (``base`` = b channels, ``depth`` = d levels): a U-Net whose levels repeat
[3x3 conv + batch norm + ReLU] x 2, 2x2 max-pool between levels (b, 2b, ... 2^d b
channels), 2x2 transposed convolutions up with the skip connection of the level, and a
1x1 conv to three logits (:data:`CLASSES`). Inputs are standardised per window (each
channel to zero mean and unit variance over the window), so that a photo's exposure and
white balance do not reach the network.

Scale: the segmenter knows grains in pixels. A photo is seen at the *view* zoom
(:func:`view_zoom`) that makes the smallest grain to find (``size_mm[0]``)
``min_grain_px`` pixels across; training views follow the same rule, with random zooms
about it. Large views are predicted tile by tile (:func:`predict_probs`): square tiles
of ``tile_px`` overlapping by ``overlap_px``, the view padded by reflection, each tile's
probabilities weighted by a ramp that falls to zero over the overlap, so that seams
carry no edge artefacts.

Weights: :mod:`gsmtools.recognition.checkpoint` (kind ``"grains"``; extra keys
``min_grain_px``, ``median_view_px``, ``boundary_px``, ``datasets``, ``recipe``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np
import torch

from gsmtools.recognition.checkpoint import load_weights
from gsmtools.recognition.unet import UNetCore

CLASSES = ("background", "interior", "boundary")
_STD_FLOOR = 0.02


@dataclass(frozen=True)
class SegmenterArch:
    """Shape of the grain segmenter.

    Parameters
    ----------
    base : int
        Channels of the first level.
    depth : int
        Number of 2x2 max-pools; inputs must be multiples of ``2**depth`` pixels.
    """

    base: int = 8
    depth: int = 4

    def __post_init__(self) -> None:
        if self.base < 2 or not 1 <= self.depth <= 6:
            raise ValueError(f"need base >= 2 and depth in 1..6, got {self.base}, {self.depth}")


class GrainNet(UNetCore):
    """The U-Net of the module docstring: (B, 3, S, S) standardised -> (B, 3, S, S) logits."""

    def __init__(self, arch: SegmenterArch) -> None:
        super().__init__(arch.base, arch.depth, len(CLASSES), batch_norm=True)
        self.arch = arch


def standardise(windows: np.ndarray) -> torch.Tensor:
    """(B, 3, S, S) float tensor from (B, S, S, 3) uint8 RGB windows: each channel of each
    window to zero mean and unit variance (the standard deviation floored at 0.02 of the range)."""
    x = torch.from_numpy(np.ascontiguousarray(windows)).permute(0, 3, 1, 2).float() / 255.0
    mean = x.mean((2, 3), keepdim=True)
    std = x.std((2, 3), keepdim=True).clamp(min=_STD_FLOOR)
    return (x - mean) / std


def view_zoom(mm_per_px: float, smallest_mm: float, min_grain_px: float) -> float:
    """Zoom (view pixels per image pixel) that draws a grain of ``smallest_mm`` at ``min_grain_px`` pixels."""
    if not (mm_per_px > 0 and smallest_mm > 0 and min_grain_px > 0):
        raise ValueError(f"need a scale, a smallest grain and min_grain_px > 0, got {mm_per_px}, {smallest_mm}, "
                         f"{min_grain_px}")
    return min_grain_px * mm_per_px / smallest_mm


def resize_to_view(image: np.ndarray, zoom: float) -> np.ndarray:
    """An image resampled by ``zoom`` (area averaging down, bilinear up); at least one pixel per side."""
    if zoom == 1.0:
        return image
    h, w = image.shape[:2]
    size = (max(int(round(w * zoom)), 1), max(int(round(h * zoom)), 1))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA if zoom < 1 else cv2.INTER_LINEAR)


def _ramp(tile: int, overlap: int) -> np.ndarray:
    """(tile, tile) blending weight: 1 inside, falling linearly to ~0 over ``overlap`` at each edge."""
    if overlap <= 0:
        return np.ones((tile, tile), np.float32)
    r = np.minimum(np.arange(tile) + 0.5, tile - np.arange(tile) - 0.5)
    one = np.clip(r / overlap, 1e-3, 1.0).astype(np.float32)
    return np.outer(one, one)


def _starts(n: int, tile: int, step: int) -> list[int]:
    if n <= tile:
        return [0]
    return list(range(0, n - tile, step)) + [n - tile]


def predict_probs(model: GrainNet, view: np.ndarray, tile_px: int, overlap_px: int, flips: bool = False,
                  batch: int = 4) -> np.ndarray:
    """Class probabilities of every pixel of a view, tile by tile, optionally averaged over
    the view and its three mirror images (``flips``: test-time augmentation, 4x the cost).

    Parameters and result as :func:`predict_tiles`.
    """
    if not flips:
        return predict_tiles(model, view, tile_px, overlap_px, batch)
    out = np.zeros((len(CLASSES), *view.shape[:2]), np.float32)
    for axes in ((), (0,), (1,), (0, 1)):
        flipped = np.flip(view, axes) if axes else view
        prob = predict_tiles(model, np.ascontiguousarray(flipped), tile_px, overlap_px, batch)
        out += np.flip(prob, tuple(a + 1 for a in axes)) if axes else prob
    return out / 4


@torch.no_grad()
def predict_tiles(model: GrainNet, view: np.ndarray, tile_px: int, overlap_px: int, batch: int = 4) -> np.ndarray:
    """Class probabilities of every pixel of a view, tile by tile (module docstring).

    Parameters
    ----------
    model : GrainNet
    view : (H, W, 3) ndarray of uint8
        RGB image at the view zoom.
    tile_px : int
        Side of a tile, pixels (a multiple of ``2**depth``).
    overlap_px : int
        Overlap of neighbouring tiles, pixels (< tile_px / 2).
    batch : int
        Tiles per forward pass.

    Returns
    -------
    (3, H, W) ndarray of float32
        Probabilities of :data:`CLASSES`, summing to 1 at each pixel.
    """
    unit = 2**model.arch.depth
    if tile_px % unit or not 0 <= 2 * overlap_px < tile_px:
        raise ValueError(f"tile_px must be a multiple of {unit} and overlap_px below tile_px / 2, got {tile_px}, "
                         f"{overlap_px}")
    model.eval()
    h, w = view.shape[:2]
    pad = overlap_px // 2
    ph, pw = max(h + 2 * pad, tile_px), max(w + 2 * pad, tile_px)
    big = np.pad(view, ((pad, ph - h - pad), (pad, pw - w - pad), (0, 0)), mode="reflect" if min(h, w) > 1 else "edge")
    step = tile_px - overlap_px
    origins = [(r, c) for r in _starts(ph, tile_px, step) for c in _starts(pw, tile_px, step)]
    weight = _ramp(tile_px, overlap_px)
    acc = np.zeros((len(CLASSES), ph, pw), np.float32)
    norm = np.zeros((ph, pw), np.float32)
    for k in range(0, len(origins), batch):
        part = origins[k : k + batch]
        x = standardise(np.stack([big[r : r + tile_px, c : c + tile_px] for r, c in part]))
        prob = torch.softmax(model(x), 1).numpy()
        for (r, c), p in zip(part, prob):
            acc[:, r : r + tile_px, c : c + tile_px] += p * weight
            norm[r : r + tile_px, c : c + tile_px] += weight
    acc /= norm
    return acc[:, pad : pad + h, pad : pad + w]


def load_segmenter(path: str | os.PathLike) -> tuple[GrainNet, dict]:
    """The grain segmenter in eval mode and its weights file's payload (:mod:`gsmtools.recognition.checkpoint`)."""
    payload = load_weights(path, "grains")
    model = GrainNet(SegmenterArch(**payload["arch"]))
    model.load_state_dict(payload["state_dict"])
    return model.eval(), payload
