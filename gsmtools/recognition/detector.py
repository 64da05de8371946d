"""A single-stage YOLO-style particle detector in torch (paper 2.2.1, Fig. 5).

Architecture (``width`` = w channels), input (B, 3, S, S) RGB in [0, 1]:

- **backbone**: five 3x3 stride-2 conv + batch-norm + SiLU stages of w, 2w, 4w, 8w, 8w
  channels (strides 2 to 32), each followed by a residual 3x3 block from the third on;
- **neck**: a top-down feature pyramid: stride 32 is upsampled x2 and concatenated with
  stride 16, fused by a 3x3 conv, upsampled x2 again and fused with stride 8;
- **head**: 3x3 conv + 1x1 conv to ``5 + n_classes`` maps on the stride-8 grid:
  box (tx, ty, tw, th), objectness, class logits.

One output scale is enough here: within one material particle sizes vary by a factor of
about two (YOLOv5's three scales serve datasets whose objects vary by 100). A cell
(i, j) predicts a box centred at ``((j + 2 sigmoid(tx) - 0.5) s, (i + 2 sigmoid(ty) -
0.5) s)`` with side ``4 s exp(tw)`` by ``4 s exp(th)``, s = 8 pixels (YOLOv5's centre
parametrisation, anchor-free sizes). Targets: a ground-truth box (only fully visible
particles) is assigned to its centre cell and to the two neighbouring cells nearest its
centre (YOLOv5's rule). Loss = ``box_gain`` (1 - GIoU) over assigned cells + BCE of the
objectness against the predicted box's IoU (detached) over all cells + BCE of the class
over assigned cells. Scores are objectness times class probability; greedy NMS, optionally over the boxes of
the image and its mirror images (``flips`` of :func:`predict`, test-time augmentation).

Weights: :mod:`gsmtools.recognition.checkpoint` (kind ``"detector"``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np
import torch
from torch import nn

from gsmtools.recognition.checkpoint import load_weights

STRIDE = 8
CLASSES = ("coarse", "sand")


@dataclass(frozen=True)
class DetectorArch:
    """Shape of the detector.

    Parameters
    ----------
    input_px : int
        Side of the square network input, pixels (a multiple of 32); images are resized to it.
    width : int
        Channels of the first backbone stage.
    """

    input_px: int = 256
    width: int = 12

    def __post_init__(self) -> None:
        if self.input_px < 64 or self.input_px % 32:
            raise ValueError(f"input_px must be a multiple of 32 and >= 64, got {self.input_px}")
        if self.width < 4:
            raise ValueError(f"width must be >= 4, got {self.width}")


def _conv(cin: int, cout: int, stride: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout), nn.SiLU())


class _Residual(nn.Module):
    def __init__(self, c: int) -> None:
        super().__init__()
        self.body = nn.Sequential(_conv(c, c // 2, k=1), _conv(c // 2, c))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class YoloDetector(nn.Module):
    """Backbone, neck and head (module docstring); ``forward`` gives (B, 5 + C, S/8, S/8) maps."""

    def __init__(self, arch: DetectorArch, n_classes: int = len(CLASSES)) -> None:
        super().__init__()
        w = arch.width
        self.arch = arch
        self.n_classes = n_classes
        self.stem = nn.Sequential(_conv(3, w, 2), _conv(w, 2 * w, 2))
        self.c3 = nn.Sequential(_conv(2 * w, 4 * w, 2), _Residual(4 * w))
        self.c4 = nn.Sequential(_conv(4 * w, 8 * w, 2), _Residual(8 * w))
        self.c5 = nn.Sequential(_conv(8 * w, 8 * w, 2), _Residual(8 * w))
        self.up = nn.Upsample(scale_factor=2, mode="nearest")
        self.fuse4 = _conv(16 * w, 4 * w)
        self.fuse3 = _conv(8 * w, 4 * w)
        self.head = nn.Sequential(_conv(4 * w, 4 * w), nn.Conv2d(4 * w, 5 + n_classes, 1))
        with torch.no_grad():  # objectness prior of about 1 % (YOLOv5's bias initialisation)
            self.head[-1].bias[4] = -4.5

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p3 = self.c3(self.stem(x))
        p4 = self.c4(p3)
        p5 = self.c5(p4)
        n4 = self.fuse4(torch.cat([self.up(p5), p4], 1))
        n3 = self.fuse3(torch.cat([self.up(n4), p3], 1))
        return self.head(n3)


def decode(out: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Boxes, objectness logits and class logits of a head output.

    Parameters
    ----------
    out : (B, 5 + C, G, G) tensor

    Returns
    -------
    boxes : (B, G*G, 4) tensor
        row0, col0, row1, col1 in input pixels.
    obj : (B, G*G) tensor
        Objectness logits.
    cls : (B, G*G, C) tensor
        Class logits.
    """
    b, _, g, _ = out.shape
    out = out.permute(0, 2, 3, 1).reshape(b, g * g, -1)
    ii, jj = torch.meshgrid(torch.arange(g, dtype=out.dtype), torch.arange(g, dtype=out.dtype), indexing="ij")
    cy = (ii.reshape(-1) + 2 * torch.sigmoid(out[..., 1]) - 0.5) * STRIDE
    cx = (jj.reshape(-1) + 2 * torch.sigmoid(out[..., 0]) - 0.5) * STRIDE
    hh = 4 * STRIDE * torch.exp(out[..., 3].clamp(max=4))
    ww = 4 * STRIDE * torch.exp(out[..., 2].clamp(max=4))
    boxes = torch.stack([cy - hh / 2, cx - ww / 2, cy + hh / 2, cx + ww / 2], -1)
    return boxes, out[..., 4], out[..., 5:]


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU (N, M) of boxes (N, 4) and (M, 4) given as row0, col0, row1, col1."""
    a, b = np.asarray(a, dtype=np.float64).reshape(-1, 4), np.asarray(b, dtype=np.float64).reshape(-1, 4)
    r0 = np.maximum(a[:, None, 0], b[None, :, 0])
    c0 = np.maximum(a[:, None, 1], b[None, :, 1])
    r1 = np.minimum(a[:, None, 2], b[None, :, 2])
    c1 = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(r1 - r0, 0, None) * np.clip(c1 - c0, 0, None)
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-12)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float) -> np.ndarray:
    """Greedy non-maximum suppression.

    Parameters
    ----------
    boxes : (N, 4) ndarray of float
        row0, col0, row1, col1.
    scores : (N,) ndarray of float
    iou_threshold : float
        A box is dropped when its IoU with a kept, higher-scoring box exceeds this.

    Returns
    -------
    (K,) ndarray of int
        Indices of the kept boxes, highest score first.
    """
    order = np.argsort(-np.asarray(scores), kind="stable")
    iou = box_iou(boxes, boxes)
    keep = []
    suppressed = np.zeros(len(order), dtype=bool)
    for i in order:
        if suppressed[i]:
            continue
        keep.append(int(i))
        suppressed |= iou[i] > iou_threshold
    return np.array(keep, dtype=np.int64)


def _giou(a: torch.Tensor, b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """IoU and generalised IoU of paired boxes (N, 4) row0, col0, row1, col1."""
    r0, c0 = torch.maximum(a[:, 0], b[:, 0]), torch.maximum(a[:, 1], b[:, 1])
    r1, c1 = torch.minimum(a[:, 2], b[:, 2]), torch.minimum(a[:, 3], b[:, 3])
    inter = (r1 - r0).clamp(min=0) * (c1 - c0).clamp(min=0)
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    union = area_a + area_b - inter + 1e-9
    iou = inter / union
    hull = (torch.maximum(a[:, 2], b[:, 2]) - torch.minimum(a[:, 0], b[:, 0])) * (
        torch.maximum(a[:, 3], b[:, 3]) - torch.minimum(a[:, 1], b[:, 1])) + 1e-9
    return iou, iou - (hull - union) / hull


def assign(targets: list[np.ndarray], classes: list[np.ndarray],
           grid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells responsible for each target box (centre cell and its two nearest neighbours).

    Parameters
    ----------
    targets : list of B (n_b, 4) ndarray of float
        Target boxes of each image, input pixels.
    classes : list of B (n_b,) ndarray of int
        Class index of each box.
    grid : int
        Cells per side.

    Returns
    -------
    cell : (P,) ndarray of int
        ``b * grid**2 + i * grid + j`` of each assignment.
    box : (P, 4) ndarray of float
        Its target box.
    cls : (P,) ndarray of int
    """
    cells, boxes, cl = [], [], []
    for b, (tb, tc) in enumerate(zip(targets, classes)):
        for box, c in zip(tb, tc):
            cy, cx = 0.5 * (box[0] + box[2]) / STRIDE, 0.5 * (box[1] + box[3]) / STRIDE
            i, j = int(np.clip(cy, 0, grid - 1)), int(np.clip(cx, 0, grid - 1))
            di = -1 if cy - i < 0.5 else 1
            dj = -1 if cx - j < 0.5 else 1
            for ii, jj in ((i, j), (i + di, j), (i, j + dj)):
                if 0 <= ii < grid and 0 <= jj < grid:
                    cells.append(b * grid * grid + ii * grid + jj)
                    boxes.append(box)
                    cl.append(c)
    return (np.array(cells, dtype=np.int64), np.array(boxes, dtype=np.float32).reshape(-1, 4),
            np.array(cl, dtype=np.int64))


def detection_loss(out: torch.Tensor, targets: list[np.ndarray], classes: list[np.ndarray],
                   box_gain: float = 5.0, cls_gain: float = 0.5) -> torch.Tensor:
    """YOLO loss of a batch (module docstring); ``out`` is (B, 5 + C, G, G)."""
    b, _, g, _ = out.shape
    boxes, obj, cls = decode(out)
    cell, tbox, tcls = assign(targets, classes, g)
    obj_target = torch.zeros(b * g * g)
    loss = torch.zeros(())
    if cell.size:
        pbox = boxes.reshape(-1, 4)[torch.from_numpy(cell)]
        iou, giou = _giou(pbox, torch.from_numpy(tbox))
        loss = loss + box_gain * (1 - giou).mean()
        obj_target[torch.from_numpy(cell)] = iou.detach().clamp(min=0)
        onehot = torch.zeros(len(cell), cls.shape[-1])
        onehot[torch.arange(len(cell)), torch.from_numpy(tcls)] = 1.0
        loss = loss + cls_gain * nn.functional.binary_cross_entropy_with_logits(
            cls.reshape(-1, cls.shape[-1])[torch.from_numpy(cell)], onehot)
    bce = nn.functional.binary_cross_entropy_with_logits(obj.reshape(-1), obj_target, reduction="sum")
    return loss + bce / b / 64.0


def prepare(images: np.ndarray, input_px: int) -> tuple[torch.Tensor, np.ndarray]:
    """Resize (N, H, W, 3) uint8 images to the network input; also return the (N, 2) scales (input/original)."""
    batch, scales = [], []
    for img in images:
        h, w = img.shape[:2]
        batch.append(cv2.resize(img, (input_px, input_px), interpolation=cv2.INTER_AREA))
        scales.append((input_px / h, input_px / w))
    x = torch.from_numpy(np.stack(batch)).permute(0, 3, 1, 2).float() / 255.0
    return x, np.array(scales)


_FLIPS = ((), (3,), (2,), (2, 3))
"""Test-time flips of :func:`predict`: none, columns, rows, both (dims of a (B, C, S, S) batch)."""


@torch.no_grad()
def predict(model: YoloDetector, images: np.ndarray, score_threshold: float, nms_iou: float, flips: bool = False
            ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Detections of each image: (boxes (K, 4) in image pixels, scores (K,), class indices (K,)).

    ``flips``: test-time augmentation; the boxes of the image and of its three mirror
    images (columns, rows, both), mapped back, go through one NMS together (4x the cost).
    """
    model.eval()
    x, scales = prepare(images, model.arch.input_px)
    side = model.arch.input_px
    all_boxes, all_obj, all_cls = [], [], []
    for dims in _FLIPS if flips else _FLIPS[:1]:
        boxes, obj, cls = decode(model(torch.flip(x, dims) if dims else x))
        if 3 in dims:  # columns mirrored back
            boxes = torch.stack([boxes[..., 0], side - boxes[..., 3], boxes[..., 2], side - boxes[..., 1]], -1)
        if 2 in dims:  # rows mirrored back
            boxes = torch.stack([side - boxes[..., 2], boxes[..., 1], side - boxes[..., 0], boxes[..., 3]], -1)
        all_boxes.append(boxes)
        all_obj.append(obj)
        all_cls.append(cls)
    boxes, obj, cls = torch.cat(all_boxes, 1), torch.cat(all_obj, 1), torch.cat(all_cls, 1)
    prob = torch.sigmoid(cls)
    score = (torch.sigmoid(obj)[..., None] * prob).max(-1)
    out = []
    for k in range(len(images)):
        s = score.values[k].numpy()
        keep = np.flatnonzero(s >= score_threshold)
        bx = boxes[k].numpy()[keep] / np.tile(scales[k], 2)
        kept = nms(bx, s[keep], nms_iou)
        out.append((bx[kept], s[keep][kept], score.indices[k].numpy()[keep][kept]))
    return out


def average_precision(pred: list[tuple[np.ndarray, np.ndarray]], truth: list[np.ndarray],
                      iou_threshold: float = 0.5) -> tuple[float, float, float]:
    """AP at an IoU threshold (all-point interpolated), precision and recall of all predictions.

    Parameters
    ----------
    pred : list of (boxes (K, 4), scores (K,)) per image
    truth : list of (n, 4) ndarray per image
    iou_threshold : float

    Returns
    -------
    ap, precision, recall : float
    """
    scores, hits = [], []
    n_true = sum(len(t) for t in truth)
    for (boxes, s), t in zip(pred, truth):
        order = np.argsort(-s, kind="stable")
        used = np.zeros(len(t), dtype=bool)
        iou = box_iou(boxes[order], t) if len(t) and len(boxes) else np.zeros((len(boxes), len(t)))
        for r, k in enumerate(order):
            hit = False
            if len(t):
                cand = np.where(used, -1.0, iou[r])
                best = int(np.argmax(cand))
                if cand[best] >= iou_threshold:
                    used[best], hit = True, True
            scores.append(s[k])
            hits.append(hit)
    if n_true == 0 or not hits:
        return 0.0, 0.0, 0.0
    order = np.argsort(-np.array(scores), kind="stable")
    tp = np.cumsum(np.array(hits)[order])
    precision = tp / np.arange(1, len(tp) + 1)
    recall = tp / n_true
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    ap = float(np.sum(np.diff(np.concatenate([[0.0], recall])) * envelope))
    return ap, float(tp[-1] / len(tp)), float(recall[-1])


def load_detector(path: str | os.PathLike) -> tuple[YoloDetector, dict]:
    """A detector in eval mode from a weights file, and the file's contents (training scale, history)."""
    payload = load_weights(path, "detector")
    model = YoloDetector(DetectorArch(**payload["arch"]))
    model.load_state_dict(payload["state_dict"])
    return model.eval(), payload
