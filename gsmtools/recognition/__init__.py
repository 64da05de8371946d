"""Particle recognition: calibration, mosaics, detection, segmentation, masks to contours."""

from pathlib import Path

WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
"""Where the shipped weights live (package data): ``{detector,unet}_{material}.pt`` and ``grains.pt``."""


def shipped_weights(kind: str, material: str | None = None) -> Path:
    """Path of the shipped weights (it may not exist): ``kind`` "detector" or "unet" of a
    material, or "grains" (the grain segmenter, one for all materials; ``material`` unused)."""
    if kind == "grains":
        return WEIGHTS_DIR / "grains.pt"
    if kind not in ("detector", "unet"):
        raise ValueError(f"kind must be 'detector', 'unet' or 'grains', got {kind!r}")
    if material is None:
        raise ValueError(f"the {kind} weights are per material; name one")
    return WEIGHTS_DIR / f"{kind}_{material}.pt"
