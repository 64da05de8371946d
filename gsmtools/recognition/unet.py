"""A U-Net that segments the particle of one detected box (paper 2.2.2, Fig. 8).

Window: the detected box grown by ``margin`` of its longer side on every side, made
square about the box's centre, cut from the image (zero padding outside it) and resized
to ``input_px`` x ``input_px``. Network (``base`` = b channels, ``depth`` = d levels):
the contracting path repeats [3x3 conv (zero padding) + ReLU] x 2 then 2x2 max-pool,
doubling the channels each level (b, 2b, ... 2^d b at the bottom); the expansive path
up-samples by a 2x2 transposed convolution, concatenates the skip connection of the
same level and applies [3x3 conv + ReLU] x 2; a 1x1 conv gives one logit per pixel.
Trained with weighted binary cross-entropy (the foreground weighted by the batch's
background-to-foreground pixel ratio, so the small particle of a large window counts
as much as its surroundings) and Adam. The probability map goes back to the window's
size (bilinear), and :func:`gsmtools.recognition.contours.mask_to_contour` keeps its
largest component and traces the contour.

Weights: :mod:`gsmtools.recognition.checkpoint` (kind ``"unet"``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np
import torch
from torch import nn

from gsmtools.recognition.checkpoint import load_weights


@dataclass(frozen=True)
class UNetArch:
    """Shape of the U-Net.

    Parameters
    ----------
    input_px : int
        Side of the square window fed to the network, pixels (a multiple of 2**depth).
    base : int
        Channels of the first level.
    depth : int
        Number of 2x2 max-pools.
    margin : float
        Growth of the detected box on each side, as a fraction of its longer side.
    """

    input_px: int = 64
    base: int = 8
    depth: int = 3
    margin: float = 0.2

    def __post_init__(self) -> None:
        if self.depth < 1 or self.input_px % (2**self.depth) or self.input_px < 16:
            raise ValueError(f"input_px must be >= 16 and a multiple of 2**depth, got {self.input_px}, {self.depth}")
        if self.base < 2:
            raise ValueError(f"base must be >= 2, got {self.base}")
        if not 0 <= self.margin <= 1:
            raise ValueError(f"margin must be in [0, 1], got {self.margin}")


def _double(cin: int, cout: int, batch_norm: bool) -> nn.Sequential:
    """[3x3 conv + ReLU] x 2, with batch norm after each conv (which then has no bias) if asked."""
    if not batch_norm:
        return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.ReLU(inplace=True),
                             nn.Conv2d(cout, cout, 3, padding=1), nn.ReLU(inplace=True))
    return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
                         nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class UNetCore(nn.Module):
    """The network of the module docstring with ``outputs`` logit maps: (B, 3, S, S) -> (B, outputs, S, S).

    Also the body of the whole-image grain segmenter (:mod:`gsmtools.recognition.segmenter`,
    with batch norm and three outputs).
    """

    def __init__(self, base: int, depth: int, outputs: int, batch_norm: bool = False) -> None:
        super().__init__()
        chans = [base * 2**k for k in range(depth + 1)]
        self.down = nn.ModuleList([_double(3, chans[0], batch_norm)] + [_double(chans[k - 1], chans[k], batch_norm)
                                                                        for k in range(1, depth + 1)])
        self.pool = nn.MaxPool2d(2)
        self.upconv = nn.ModuleList([nn.ConvTranspose2d(chans[k], chans[k - 1], 2, stride=2)
                                     for k in range(depth, 0, -1)])
        self.up = nn.ModuleList([_double(2 * chans[k - 1], chans[k - 1], batch_norm) for k in range(depth, 0, -1)])
        self.out = nn.Conv2d(chans[0], outputs, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        for k, block in enumerate(self.down):
            x = block(x if k == 0 else self.pool(x))
            skips.append(x)
        x = skips.pop()
        for upconv, block in zip(self.upconv, self.up):
            x = block(torch.cat([upconv(x), skips.pop()], 1))
        return self.out(x)


class UNet(UNetCore):
    """The U-Net of the module docstring: (B, 3, S, S) in [0, 1] -> (B, 1, S, S) logits."""

    def __init__(self, arch: UNetArch) -> None:
        super().__init__(arch.base, arch.depth, 1)
        self.arch = arch


def window(box: np.ndarray, margin: float) -> tuple[int, int, int]:
    """Square window (row0, col0, side) about a box (row0, col0, row1, col1), grown by ``margin``."""
    r0, c0, r1, c1 = (float(v) for v in box)
    side = max(r1 - r0, c1 - c0) * (1 + 2 * margin)
    side_px = max(int(np.ceil(side)), 4)
    return int(np.floor(0.5 * (r0 + r1) - side_px / 2)), int(np.floor(0.5 * (c0 + c1) - side_px / 2)), side_px


def cut(image: np.ndarray, r0: int, c0: int, side: int) -> np.ndarray:
    """The ``side`` x ``side`` window at (r0, c0) of an (H, W, ...) array, zero outside the image."""
    h, w = image.shape[:2]
    out = np.zeros((side, side, *image.shape[2:]), dtype=image.dtype)
    ra, ca, rb, cb = max(r0, 0), max(c0, 0), min(r0 + side, h), min(c0 + side, w)
    if rb > ra and cb > ca:
        out[ra - r0 : rb - r0, ca - c0 : cb - c0] = image[ra:rb, ca:cb]
    return out


def weighted_bce(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy with the foreground weighted by the batch's background/foreground ratio."""
    fg = target.sum().clamp(min=1.0)
    pos_weight = ((target.numel() - fg) / fg).clamp(min=1.0, max=100.0)
    return nn.functional.binary_cross_entropy_with_logits(logits, target, pos_weight=pos_weight)


def to_input(crops: list[np.ndarray], input_px: int) -> torch.Tensor:
    """(B, 3, S, S) float tensor in [0, 1] from square uint8 RGB crops."""
    batch = [cv2.resize(c, (input_px, input_px), interpolation=cv2.INTER_AREA if c.shape[0] > input_px
                        else cv2.INTER_LINEAR) for c in crops]
    return torch.from_numpy(np.stack(batch)).permute(0, 3, 1, 2).float() / 255.0


@torch.no_grad()
def segment_boxes(model: UNet, image: np.ndarray, boxes: np.ndarray, batch: int = 64
                  ) -> list[tuple[tuple[int, int], np.ndarray]]:
    """Probability maps of the particle in each box.

    Parameters
    ----------
    model : UNet
    image : (H, W, 3) ndarray of uint8
    boxes : (K, 4) ndarray of float
        row0, col0, row1, col1 in image pixels.
    batch : int
        Windows per forward pass.

    Returns
    -------
    list of K ((row0, col0), (side, side) ndarray of float32)
        Window origin in the image and the probability map over it.
    """
    model.eval()
    arch = model.arch
    wins = [window(b, arch.margin) for b in boxes]
    out = []
    for k in range(0, len(wins), batch):
        part = wins[k : k + batch]
        x = to_input([cut(image, r0, c0, side) for r0, c0, side in part], arch.input_px)
        prob = torch.sigmoid(model(x))[:, 0].numpy()
        for (r0, c0, side), p in zip(part, prob):
            out.append(((r0, c0), cv2.resize(p, (side, side), interpolation=cv2.INTER_LINEAR)))
    return out


def load_unet(path: str | os.PathLike) -> UNet:
    """A U-Net in eval mode from a weights file (:mod:`gsmtools.recognition.checkpoint`)."""
    payload = load_weights(path, "unet")
    model = UNet(UNetArch(**payload["arch"]))
    model.load_state_dict(payload["state_dict"])
    return model.eval()
