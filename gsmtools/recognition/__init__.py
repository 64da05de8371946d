"""Particle recognition: calibration, mosaics, detection, segmentation, masks to contours."""

from pathlib import Path

WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
"""Where the shipped weights live (package data): ``{detector,unet}_{material}.pt``."""


def shipped_weights(kind: str, material: str) -> Path:
    """Path of the shipped ``kind`` ("detector" or "unet") weights of a material (it may not exist)."""
    if kind not in ("detector", "unet"):
        raise ValueError(f"kind must be 'detector' or 'unet', got {kind!r}")
    return WEIGHTS_DIR / f"{kind}_{material}.pt"
