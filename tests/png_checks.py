"""What a figure the tests drew shows, read from its pixels (not only that the file is a PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.image import imread

CYCLE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
"""Matplotlib's first default line colours (C0-C3), which the project's curves take."""


def pixels(path: Path) -> np.ndarray:
    """(H, W, 3) float RGB in [0, 1] of a PNG (that it decodes is the first check)."""
    image = imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4), f"{path}: not an RGB(A) image"
    return image[..., :3]


def colour_mask(image: np.ndarray, colour: str, tol: float = 0.03) -> np.ndarray:
    """(H, W) bool: the pixels within ``tol`` of ``colour`` (a Matplotlib colour) in every channel."""
    return np.all(np.abs(image - np.asarray(to_rgb(colour))) <= tol, axis=-1)


def colour_share(path: Path, colour: str, tol: float = 0.03) -> float:
    """Fraction of the figure's pixels that are ``colour``."""
    return float(colour_mask(pixels(path), colour, tol).mean())


def nearest_colour_shares(path: Path, colours: dict[str, str]) -> dict[str, float]:
    """Fraction of the figure's pixels nearest (RGB distance) to each of ``colours`` (name -> colour):
    an anti-aliased edge pixel goes to whichever side it is closer to, so a filled shape's share
    is its area's share without the bias of an exact-colour count."""
    image = pixels(path)
    names = list(colours)
    ref = np.array([to_rgb(colours[n]) for n in names])
    nearest = np.argmin(((image[..., None, :] - ref) ** 2).sum(axis=-1), axis=-1)
    return {n: float((nearest == k).mean()) for k, n in enumerate(names)}


def ink(path: Path) -> float:
    """Fraction of the figure's pixels that are not white."""
    return float((pixels(path).min(axis=-1) < 0.97).mean())


def cells_with(path: Path, colour: str, rows: int, cols: int, least: int = 20) -> int:
    """How many cells of a rows x cols grid over the figure hold at least ``least`` pixels of ``colour``
    (a figure of panels: how many panels drew that series)."""
    mask = colour_mask(pixels(path), colour)
    h, w = mask.shape
    return sum(int(mask[r * h // rows:(r + 1) * h // rows, c * w // cols:(c + 1) * w // cols].sum() >= least)
               for r in range(rows) for c in range(cols))
