"""Training the detector and the U-Net of one material on seeded synthetic scenes.

Data: the scenes of a material's own settings, drawn from a seed of their own
(``derived_seed(cfg, "recognition", material)``), never the seed of the study's scenes.
Scenes ``0 .. n_train-1`` of that seed train, the next ``n_val`` validate (the epoch with
the best validation mAP@0.5, or mask IoU, is kept, as YOLOv5 keeps its "best" weights),
the next ``n_test`` are the held-out test split that only ``bench/recognition.py`` reads.
Only fully visible particles are targets. Augmentation: the eight flips and quarter
turns (exact symmetries of a scene except for the direction of the light), and
photometric randomisation (:func:`_photometric`) of the detector's inputs, and of the
U-Net's where asked (``photometric`` of :func:`train_unet`): a gain per colour channel of
``exp(N(0, colour_jitter))``, an offset of ``N(0, colour_jitter / 2)`` and, for a
fraction ``grey_fraction`` of the images (detector) or windows (U-Net), grey levels
instead of colour, so that they lean less on the scenes' palette (real photographs
differ from it; bench/real_photos.py).

Optimiser: Adam at ``lr``, multiplied by ``lr_decay_factor`` every ``lr_decay_steps``
optimiser steps (the paper's recipe: 1e-3, decayed every 1000 steps, 80 epochs, batch 8,
400/100/100 scenes). The detector is validated, and kept, as an exponential moving
average of its weights when ``ema_decay`` > 0 (YOLOv5's "EMA" model; the decay ramps up
as ``ema_decay (1 - exp(-step / 50))`` so the first steps are not frozen in): on ballast
it smooths the validation mAP@0.5 from epoch to epoch, which makes keeping the best
epoch less of a lottery on a small validation split. Both run on one CPU thread
(``torch.set_num_threads(1)``).
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from scipy import ndimage

from gsmtools.io.atomic import atomic_path
from gsmtools.recognition.detector import (
    CLASSES,
    DetectorArch,
    YoloDetector,
    average_precision,
    detection_loss,
    predict,
    prepare,
)
from gsmtools.recognition.unet import UNet, UNetArch, cut, to_input, weighted_bce, window
from gsmtools.scenes.synthetic import Scene, SceneSettings, generate_scenes

log = logging.getLogger("gsmtools")

SPLITS = ("train", "val", "test")
UNET_EPOCH_WINDOWS = 1280
"""Windows a U-Net epoch draws (at random, without repetition) from the training windows: an
epoch costs the same for sand scenes of 40 grains as for gravel scenes of 15 whole particles."""


@dataclass(frozen=True)
class Recipe:
    """How the networks are trained.

    Parameters
    ----------
    train_scenes, val_scenes, test_scenes : int
        Sizes of the three splits, scenes.
    epochs : int
        Detector epochs (the U-Net's are an argument of :func:`train_unet`).
    batch : int
        Detector images per step (the U-Net takes ``4 * batch`` windows per step).
    lr : float
        Initial learning rate of Adam.
    lr_decay_steps : int
        Optimiser steps between learning-rate decays.
    lr_decay_factor : float
        Factor of each decay, in (0, 1].
    ema_decay : float
        Decay of the detector's weight average per optimiser step, in [0, 1); 0: no
        average (the U-Net never averages).
    colour_jitter : float
        Standard deviation of the log channel gains of the training inputs, >= 0; 0: none.
    grey_fraction : float
        Fraction of the training inputs shown in grey levels, in [0, 1].
    """

    train_scenes: int
    val_scenes: int
    test_scenes: int
    epochs: int
    batch: int
    lr: float
    lr_decay_steps: int
    lr_decay_factor: float
    ema_decay: float = 0.0
    colour_jitter: float = 0.0
    grey_fraction: float = 0.0

    def __post_init__(self) -> None:
        if min(self.train_scenes, self.val_scenes, self.test_scenes, self.epochs, self.batch, self.lr_decay_steps) < 1:
            raise ValueError(f"scene counts, epochs, batch and lr_decay_steps must be >= 1: {self}")
        if not self.lr > 0 or not 0 < self.lr_decay_factor <= 1:
            raise ValueError(f"need lr > 0 and lr_decay_factor in (0, 1]: {self}")
        if not 0 <= self.ema_decay < 1:
            raise ValueError(f"ema_decay must be in [0, 1): {self}")
        if not self.colour_jitter >= 0 or not 0 <= self.grey_fraction <= 1:
            raise ValueError(f"need colour_jitter >= 0 and grey_fraction in [0, 1]: {self}")


def split_scenes(material: str, settings: SceneSettings, seed: int, recipe: Recipe, split: str) -> list[Scene]:
    """The scenes of one split (module docstring)."""
    sizes = {"train": recipe.train_scenes, "val": recipe.val_scenes, "test": recipe.test_scenes}
    if split not in sizes:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    first = sum(sizes[s] for s in SPLITS[: SPLITS.index(split)])
    return generate_scenes(material, dataclasses.replace(settings, count=sizes[split]), seed, first)


def visible_boxes(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Boxes (n, 4) row0, col0, row1, col1 (exclusive), pixels, and labels (n,) of the fully visible particles."""
    slices = ndimage.find_objects(scene.labels)
    labels = [k + 1 for k in np.flatnonzero(scene.fully_visible) if k < len(slices) and slices[k] is not None]
    boxes = [(slices[k - 1][0].start, slices[k - 1][1].start, slices[k - 1][0].stop, slices[k - 1][1].stop)
             for k in labels]
    return np.array(boxes, dtype=np.float64).reshape(-1, 4), np.array(labels, dtype=np.int64)


def median_particle_px(scenes: Sequence[Scene]) -> float:
    """Median equivalent diameter sqrt(4 A / pi) of the fully visible particles of ``scenes``, pixels."""
    areas = [np.bincount(sc.labels.ravel(), minlength=len(sc.fully_visible) + 1)[1:][sc.fully_visible] for sc in scenes]
    areas = np.concatenate(areas) if areas else np.zeros(0)
    if not areas.size:
        raise ValueError("no fully visible particle in the training scenes")
    return float(np.median(np.sqrt(4 * areas / np.pi)))


def _augment(rng: np.random.Generator, x: torch.Tensor,
             boxes: list[np.ndarray]) -> tuple[torch.Tensor, list[np.ndarray]]:
    """One random flip/quarter turn of a square batch (B, C, S, S) and its boxes (input pixels)."""
    s = x.shape[-1]
    k, flip = int(rng.integers(4)), bool(rng.integers(2))
    out = []
    for b in boxes:
        b = b.copy()
        for _ in range(k):  # torch.rot90 by +90 deg: (r, c) -> (s - c, r)
            b = np.column_stack([s - b[:, 3], b[:, 0], s - b[:, 1], b[:, 2]])
        if flip:  # columns mirrored
            b = np.column_stack([b[:, 0], s - b[:, 3], b[:, 2], s - b[:, 1]])
        out.append(b)
    x = torch.rot90(x, k, (2, 3))
    return (torch.flip(x, (3,)) if flip else x), out


def _photometric(rng: np.random.Generator, x: torch.Tensor, colour_jitter: float, grey_fraction: float) -> torch.Tensor:
    """Random channel gains and offset, and grey levels for some images, of a batch (B, 3, S, S) in [0, 1]."""
    b = x.shape[0]
    if colour_jitter > 0:
        gain = torch.from_numpy(np.exp(rng.normal(0.0, colour_jitter, (b, 3, 1, 1)))).float()
        offset = torch.from_numpy(rng.normal(0.0, colour_jitter / 2, (b, 1, 1, 1))).float()
        x = (x * gain + offset).clamp(0, 1)
    grey = torch.from_numpy(rng.random(b) < grey_fraction)
    if grey.any():
        x = x.clone()
        x[grey] = x[grey].mean(1, keepdim=True).expand(-1, 3, -1, -1)
    return x


def _optimiser(model: torch.nn.Module, recipe: Recipe) -> tuple[torch.optim.Optimizer, torch.optim.lr_scheduler.StepLR]:
    opt = torch.optim.Adam(model.parameters(), lr=recipe.lr)
    return opt, torch.optim.lr_scheduler.StepLR(opt, recipe.lr_decay_steps, recipe.lr_decay_factor)


def _step(opt: torch.optim.Optimizer, sched: torch.optim.lr_scheduler.StepLR, loss: torch.Tensor) -> float:
    """One optimiser and scheduler step on ``loss``; returns its value."""
    opt.zero_grad()
    loss.backward()
    opt.step()
    sched.step()
    return float(loss.detach())


class WeightAverage:
    """Exponential moving average of a model's floating-point weights (batch-norm statistics
    included); integer buffers are copied. ``decay`` 0 makes it follow the model exactly."""

    RAMP_STEPS = 50

    def __init__(self, model: torch.nn.Module, decay: float) -> None:
        self.model = copy.deepcopy(model).eval()
        self.decay = decay
        self.steps = 0

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        self.steps += 1
        d = self.decay * (1 - np.exp(-self.steps / self.RAMP_STEPS))
        for avg, new in zip(self.model.state_dict().values(), model.state_dict().values()):
            if avg.is_floating_point():
                avg.mul_(d).add_(new.detach(), alpha=1 - d)
            else:
                avg.copy_(new)


def train_detector(train: Sequence[Scene], val: Sequence[Scene], arch: DetectorArch, recipe: Recipe, seed: int,
                   score_threshold: float = 0.25, nms_iou: float = 0.45) -> tuple[YoloDetector, dict[str, list[float]]]:
    """Train a detector; returns the best-validation-mAP model and the per-epoch history.

    With ``recipe.ema_decay`` > 0 the validated and returned model is the weight average
    (module docstring). History keys: ``train_loss``, ``val_loss``, ``precision`` (at ``score_threshold``),
    ``recall``, ``map50`` (validation mAP@0.5), ``seconds``.
    """
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    model = YoloDetector(arch)
    x_train, scale = prepare(np.stack([s.image for s in train]), arch.input_px)
    t_train = [visible_boxes(s)[0] * np.tile(scale[0], 2) for s in train]
    x_val, _ = prepare(np.stack([s.image for s in val]), arch.input_px)
    t_val = [visible_boxes(s)[0] * np.tile(scale[0], 2) for s in val]
    truth_val = [visible_boxes(s)[0] for s in val]
    cls_id = CLASSES.index(train[0].classes[0]) if len(train[0].classes) else 0
    opt, sched = _optimiser(model, recipe)
    average = WeightAverage(model, recipe.ema_decay)
    history: dict[str, list[float]] = {k: [] for k in ("train_loss", "val_loss", "precision", "recall", "map50",
                                                       "seconds")}
    best, best_state = -1.0, None
    images_val = np.stack([s.image for s in val])
    for epoch in range(recipe.epochs):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(len(train))
        losses = []
        for k in range(0, len(order), recipe.batch):
            idx = order[k : k + recipe.batch]
            x, boxes = _augment(rng, x_train[idx], [t_train[i] for i in idx])
            x = _photometric(rng, x, recipe.colour_jitter, recipe.grey_fraction)
            losses.append(_step(opt, sched, detection_loss(model(x), boxes, [np.full(len(b), cls_id) for b in boxes])))
            average.update(model)
        net = average.model
        with torch.no_grad():
            val_loss = float(detection_loss(net(x_val), t_val, [np.full(len(b), cls_id) for b in t_val]))
        preds = predict(net, images_val, 0.001, nms_iou)
        ap, _, _ = average_precision([(b, s) for b, s, _ in preds], truth_val)
        confident = [(b[s >= score_threshold], s[s >= score_threshold]) for b, s, _ in preds]
        _, precision, recall = average_precision(confident, truth_val)
        for key, value in (("train_loss", float(np.mean(losses))), ("val_loss", val_loss), ("precision", precision),
                           ("recall", recall), ("map50", ap), ("seconds", time.perf_counter() - t0)):
            history[key].append(value)
        log.info("detector epoch %d/%d: train loss %.4f, val loss %.4f, precision %.3f, recall %.3f, mAP@0.5 %.3f "
                 "(%.1f s)", epoch + 1, recipe.epochs, history["train_loss"][-1], val_loss, precision, recall, ap,
                 history["seconds"][-1])
        if ap > best:
            best, best_state = ap, {k: v.clone() for k, v in net.state_dict().items()}
    model.load_state_dict(best_state)
    return model.eval(), history


def unet_samples(rng: np.random.Generator, scenes: Sequence[Scene], arch: UNetArch, jitter: float, copies: int
                 ) -> tuple[torch.Tensor, torch.Tensor]:
    """Windows about the fully visible particles of ``scenes`` and their masks.

    Each box is shifted by ``jitter`` x its size (normal, per axis) and scaled by
    exp(N(0, jitter)) before its window is cut, ``copies`` times, to mimic detector error.

    Returns
    -------
    x : (N, 3, S, S) tensor in [0, 1]
    y : (N, 1, S, S) tensor, fraction of each input pixel inside the particle
    """
    crops, masks = [], []
    for sc in scenes:
        boxes, labels = visible_boxes(sc)
        for box, label in zip(boxes, labels):
            size = box[2:] - box[:2]
            for _ in range(copies):
                centre = 0.5 * (box[:2] + box[2:]) + jitter * size * rng.normal(size=2)
                half = 0.5 * size * np.exp(jitter * rng.normal())
                r0, c0, side = window(np.concatenate([centre - half, centre + half]), arch.margin)
                crops.append(cut(sc.image, r0, c0, side))
                m = cut((sc.labels == label).astype(np.float32), r0, c0, side)
                masks.append(cv2.resize(m, (arch.input_px, arch.input_px), interpolation=cv2.INTER_AREA))
    if not crops:
        raise ValueError("no fully visible particle to train the U-Net on; use more scenes or fewer particles")
    return to_input(crops, arch.input_px), torch.from_numpy(np.stack(masks))[:, None]


def mask_iou(prob: torch.Tensor, target: torch.Tensor) -> np.ndarray:
    """IoU (N,) of ``prob >= 0.5`` against ``target >= 0.5``, maps (N, 1, S, S)."""
    p, t = prob >= 0.5, target >= 0.5
    inter = (p & t).sum((1, 2, 3)).float()
    union = (p | t).sum((1, 2, 3)).float().clamp(min=1)
    return (inter / union).numpy()


def train_unet(train: Sequence[Scene], val: Sequence[Scene], arch: UNetArch, recipe: Recipe, epochs: int, seed: int,
               jitter: float = 0.06, photometric: bool = False) -> tuple[UNet, dict[str, list[float]]]:
    """Train a U-Net for ``epochs`` of at most :data:`UNET_EPOCH_WINDOWS` windows each.

    ``photometric``: randomise the windows' colours with the recipe's ``colour_jitter``
    and ``grey_fraction`` (module docstring). Returns the best-validation-IoU model and
    the per-epoch history.

    History keys: ``train_loss``, ``val_loss``, ``val_iou`` (median mask IoU of the
    validation windows), ``seconds``.
    """
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    model = UNet(arch)
    x_train, y_train = unet_samples(rng, train, arch, jitter, copies=2)
    x_val, y_val = unet_samples(rng, val, arch, jitter, copies=1)
    batch = 4 * recipe.batch
    opt, sched = _optimiser(model, recipe)
    history: dict[str, list[float]] = {k: [] for k in ("train_loss", "val_loss", "val_iou", "seconds")}
    best, best_state = -1.0, None
    for epoch in range(epochs):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(len(x_train))[:UNET_EPOCH_WINDOWS]
        losses = []
        for k in range(0, len(order), batch):
            idx = torch.from_numpy(order[k : k + batch])
            turns, flip = int(rng.integers(4)), bool(rng.integers(2))
            x, y = torch.rot90(x_train[idx], turns, (2, 3)), torch.rot90(y_train[idx], turns, (2, 3))
            if flip:
                x, y = torch.flip(x, (3,)), torch.flip(y, (3,))
            if photometric:
                x = _photometric(rng, x, recipe.colour_jitter, recipe.grey_fraction)
            losses.append(_step(opt, sched, weighted_bce(model(x), y)))
        model.eval()
        with torch.no_grad():
            logits = model(x_val)
            val_loss = float(weighted_bce(logits, y_val))
            iou = float(np.median(mask_iou(torch.sigmoid(logits), y_val)))
        for key, value in (("train_loss", float(np.mean(losses))), ("val_loss", val_loss), ("val_iou", iou),
                           ("seconds", time.perf_counter() - t0)):
            history[key].append(value)
        log.info("U-Net epoch %d/%d: train loss %.4f, val loss %.4f, median val IoU %.4f (%.1f s)", epoch + 1,
                 epochs, history["train_loss"][-1], val_loss, iou, history["seconds"][-1])
        if iou > best:
            best, best_state = iou, {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state)
    return model.eval(), history


def plot_history(history: dict[str, list[float]], panels: Sequence[tuple[str, Sequence[str]]], title: str,
                 out_png: str) -> None:
    """One panel per (y label, history keys) against epoch, saved atomically as PNG."""
    fig = Figure(figsize=(4.5 * len(panels), 3.6), dpi=110, layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (ylabel, keys) in zip(axes, panels):
        for key in keys:
            ax.plot(np.arange(1, len(history[key]) + 1), history[key], label=key.replace("_", " "))
        ax.set_xlabel("epoch")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp)
