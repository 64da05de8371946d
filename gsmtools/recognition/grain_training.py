"""Training the grain segmenter on labelled real photos and synthetic scenes.

Data: *sets* of labelled photos (:mod:`gsmtools.recognition.realdata`: label images, COCO
polygons, partial or full) and, optionally, the seeded synthetic scenes of a material
(:func:`synthetic_photos`; every particle's visible part is a grain, the bed of fines is
background). Every photo is first resampled to its view
(:func:`gsmtools.recognition.segmenter.view_zoom`: its smallest grain size drawn at
``min_grain_px``), the zoom inference uses for the same photo. Sets marked ``val`` are
the validation split: never trained on, scored grain by grain every ``val_every`` steps
(:mod:`gsmtools.recognition.scoring`; recall only for partial labels).

A training sample is a ``crop_px`` square cut from one photo, the set drawn with the
set's weight and the photo uniformly within it, through a random affine map: zoom by
exp(U(-log j, log j)) for ``zoom_jitter`` j (a user's size range is never exact), any
rotation, a mirror flip, centred on a random labelled pixel. The image is extended by
reflection beyond the photo, where the labels are unknown. Then photometric
randomisation (:func:`photometric`): the per-window standardisation of the network's
input already removes gains and offsets of the channels, so what is randomised is what
it leaves: a random colour mixing matrix, gamma, a smooth illumination gradient,
saturation, grey levels, blur and sensor noise.

Targets (:func:`targets`): every grain pixel within ``boundary_px`` (square
neighbourhood) of a pixel of another label, of background, or of an unlabelled pixel,
is *boundary*, other grain pixels *interior*, the rest *background*; unknown pixels
(unlabelled area of a partial photo, overlapping polygons, beyond the photo) are left out
of the loss, and neighbours beyond the photo do not make a boundary (a grain cut by the
photo's edge is not outlined there). Loss: cross-entropy with the boundary class weighted
by ``boundary_weight`` (it is the thin, rare and decisive one).

Optimiser: AdamW at ``lr`` (``weight_decay``), a linear warm-up over the first 5 % of
the ``steps`` and a cosine decay to zero; the weights kept are an exponential moving
average (``ema_decay`` per step, batch-norm statistics included) of the last step, not
a best epoch: the validation sets are other domains than a user's photos (another
camera; synthetic scenes) and picking by them would be noise. One CPU thread.

A long training (a larger network, more steps) may outlast a session: given a state file,
:func:`train_segmenter` saves its state every few minutes and a training started again
resumes where it stopped, to the same weights as an unbroken run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from scipy import ndimage
from torch import nn

from gsmtools.io.atomic import atomic_path
from gsmtools.recognition.checkpoint import load_training_state, save_training_state
from gsmtools.recognition.grains import split_grains
from gsmtools.recognition.realdata import LabelledPhoto
from gsmtools.recognition.scoring import labels_to_masks, score_grains
from gsmtools.recognition.segmenter import (
    GrainNet,
    SegmenterArch,
    predict_probs,
    resize_to_view,
    standardise,
    view_zoom,
)
from gsmtools.recognition.training import WeightAverage
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes

log = logging.getLogger("gsmtools")

IGNORE = -1
_WARMUP = 0.05
STATE_EVERY_S = 300.0
"""Seconds of training between two saves of a training's state (:func:`train_segmenter`)."""


@dataclass(frozen=True)
class GrainRecipe:
    """How the grain segmenter is trained (module docstring).

    Parameters
    ----------
    steps : int
        Optimiser steps.
    batch : int
        Crops per step.
    crop_px : int
        Side of a training crop, view pixels (a multiple of ``2**depth``).
    lr : float
        Peak learning rate of AdamW.
    weight_decay : float
        AdamW's decoupled weight decay.
    boundary_px : int
        Width of the boundary band, view pixels.
    boundary_weight : float
        Loss weight of the boundary class (the others weigh 1).
    zoom_jitter : float
        Largest random zoom factor about the view, >= 1.
    colour_jitter : float
        Standard deviation of the colour mixing, gamma and gradient randomisation.
    grey_fraction : float
        Fraction of crops shown in grey levels.
    ema_decay : float
        Decay per step of the weight average, in [0, 1).
    val_every : int
        Steps between validations.
    """

    steps: int
    batch: int
    crop_px: int
    lr: float
    weight_decay: float
    boundary_px: int
    boundary_weight: float
    zoom_jitter: float
    colour_jitter: float
    grey_fraction: float
    ema_decay: float
    val_every: int

    def __post_init__(self) -> None:
        if min(self.steps, self.batch, self.crop_px, self.boundary_px, self.val_every) < 1:
            raise ValueError(f"steps, batch, crop_px, boundary_px and val_every must be >= 1: {self}")
        if not (self.lr > 0 and self.weight_decay >= 0 and self.boundary_weight > 0 and self.zoom_jitter >= 1):
            raise ValueError(f"need lr > 0, weight_decay >= 0, boundary_weight > 0, zoom_jitter >= 1: {self}")
        if not (self.colour_jitter >= 0 and 0 <= self.grey_fraction <= 1 and 0 <= self.ema_decay < 1):
            raise ValueError(f"need colour_jitter >= 0, grey_fraction and ema_decay in [0, 1]: {self}")


@dataclass(frozen=True, eq=False)
class View:
    """A labelled photo resampled to its view (module docstring).

    Attributes
    ----------
    name : str
    image : (H, W, 3) ndarray of uint8
    labels : (H, W) ndarray of int32
    known : (H, W) ndarray of bool
    partial : bool
    zoom : float
        View pixels per photo pixel.
    """

    name: str
    image: np.ndarray
    labels: np.ndarray
    known: np.ndarray
    partial: bool
    zoom: float

    @classmethod
    def of(cls, photo: LabelledPhoto, min_grain_px: float, partial: bool) -> View:
        zoom = view_zoom(photo.mm_per_px, photo.size_mm[0], min_grain_px)
        image = resize_to_view(photo.image, zoom)
        h, w = image.shape[:2]
        rows = np.minimum(((np.arange(h) + 0.5) * photo.labels.shape[0] / h).astype(np.int64),
                          photo.labels.shape[0] - 1)
        cols = np.minimum(((np.arange(w) + 0.5) * photo.labels.shape[1] / w).astype(np.int64),
                          photo.labels.shape[1] - 1)
        return cls(name=photo.name, image=image, labels=photo.labels[np.ix_(rows, cols)],
                   known=photo.known[np.ix_(rows, cols)], partial=partial, zoom=zoom)


def synthetic_photos(material: str, settings: SceneSettings, seed: int, count: int, first: int,
                     size_mm: Sequence[float]) -> list[LabelledPhoto]:
    """Scenes ``first .. first + count - 1`` of a material's seeded synthetic scenes as labelled photos."""
    scenes = generate_scenes(material, dataclasses.replace(settings, count=count), seed, first)
    lo, hi = (float(v) for v in size_mm)
    return [LabelledPhoto(name=f"synthetic {material} scene {first + i}", image=s.image, labels=s.labels,
                          known=np.ones(s.labels.shape, bool), mm_per_px=settings.mm_per_px, size_mm=(lo, hi))
            for i, s in enumerate(scenes)]


def targets(labels: np.ndarray, known: np.ndarray, inside: np.ndarray, boundary_px: int) -> np.ndarray:
    """Classes (H, W) int64 of a crop: 0 background, 1 interior, 2 boundary, :data:`IGNORE` unknown.

    ``labels`` (H, W) int, ``known`` and ``inside`` (within the photo) (H, W) bool
    (module docstring).
    """
    size = 2 * boundary_px + 1
    big = np.iinfo(np.int32).max
    lab = labels.astype(np.int32)
    hi = ndimage.maximum_filter(np.where(inside, lab, -1), size=size, mode="constant", cval=-1)
    lo = ndimage.minimum_filter(np.where(inside, lab, big), size=size, mode="constant", cval=big)
    grain = lab > 0
    boundary = grain & ((hi != lab) | (lo != lab))
    out = np.where(grain, np.where(boundary, 2, 1), 0).astype(np.int64)
    out[~(known & inside)] = IGNORE
    return out


def random_crop(rng: np.random.Generator, view: View, crop_px: int, zoom_jitter: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A random affine crop of a view (module docstring): image (S, S, 3) uint8, labels (S, S) int32,
    known and inside (S, S) bool."""
    h, w = view.labels.shape
    if view.partial:
        flat = np.flatnonzero(view.known.ravel())
        centre = np.array(divmod(int(flat[rng.integers(len(flat))]), w), dtype=np.float64)
    else:
        centre = rng.uniform((0, 0), (h, w))
    scale = float(np.exp(rng.uniform(-np.log(zoom_jitter), np.log(zoom_jitter))))
    angle = rng.uniform(0, 2 * np.pi)
    flip = -1.0 if rng.integers(2) else 1.0
    c, s = np.cos(angle), np.sin(angle)
    # crop (x, y) -> view (x, y): rotate and flip about the crop centre, then scale
    a = np.array([[c, -s], [s, c]]) @ np.diag([flip, 1.0]) / scale
    half = crop_px / 2 - 0.5
    offset = centre[::-1] - a @ np.array([half, half])
    m = np.hstack([a, offset[:, None]]).astype(np.float64)
    flags = cv2.WARP_INVERSE_MAP
    size = (crop_px, crop_px)
    image = cv2.warpAffine(view.image, m, size, flags=cv2.INTER_LINEAR | flags, borderMode=cv2.BORDER_REFLECT_101)
    labels = cv2.warpAffine(view.labels.astype(np.float32), m, size, flags=cv2.INTER_NEAREST | flags,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0)
    known = cv2.warpAffine(view.known.astype(np.uint8), m, size, flags=cv2.INTER_NEAREST | flags,
                           borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    inside = labels >= 0
    return image, np.where(inside, labels, 0).astype(np.int32), known.astype(bool), inside


def photometric(rng: np.random.Generator, image: np.ndarray, colour_jitter: float, grey_fraction: float) -> np.ndarray:
    """Photometric randomisation of an (S, S, 3) uint8 crop (module docstring); returns uint8."""
    x = image.astype(np.float32) / 255.0
    if colour_jitter > 0:
        mix = np.eye(3) + rng.normal(0.0, colour_jitter / 2, (3, 3))
        x = np.clip(x @ mix.T.astype(np.float32), 0, 1)
        x = x ** np.float32(np.exp(rng.normal(0.0, colour_jitter)))
        n = x.shape[0]
        ramp = np.linspace(-0.5, 0.5, n, dtype=np.float32)
        gx, gy = rng.normal(0.0, colour_jitter, 2)
        x = x * np.exp(gx * ramp[None, :, None] + gy * ramp[:, None, None])
        grey = x.mean(axis=2, keepdims=True)
        x = grey + (x - grey) * np.float32(np.exp(rng.normal(0.0, colour_jitter)))
    if rng.random() < 0.3:
        x = cv2.GaussianBlur(x, (0, 0), float(rng.uniform(0.3, 1.2)))
    if rng.random() < 0.5:
        x = x + rng.normal(0.0, rng.uniform(0.0, 0.03), x.shape).astype(np.float32)
    if rng.random() < grey_fraction:
        x = np.repeat(x.mean(axis=2, keepdims=True), 3, axis=2)
    return (np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)


def _batch(rng: np.random.Generator, sets: Sequence[tuple[Sequence[View], float]], recipe: GrainRecipe
           ) -> tuple[torch.Tensor, torch.Tensor]:
    weights = np.array([wt for _, wt in sets], dtype=np.float64)
    images, classes = [], []
    for k in rng.choice(len(sets), size=recipe.batch, p=weights / weights.sum()):
        views = sets[k][0]
        view = views[rng.integers(len(views))]
        image, labels, known, inside = random_crop(rng, view, recipe.crop_px, recipe.zoom_jitter)
        images.append(photometric(rng, image, recipe.colour_jitter, recipe.grey_fraction))
        classes.append(targets(labels, known, inside, recipe.boundary_px))
    return standardise(np.stack(images)), torch.from_numpy(np.stack(classes))


def validate(model: GrainNet, views: Sequence[View], min_grain_px: float, boundary_px: int,
             tile_px: int = 256, overlap_px: int = 32) -> dict[str, float]:
    """Grain-by-grain scores of the validation views, pooled: ``precision`` (fully labelled
    views only), ``recall``, ``f1``, ``mean_iou``; grains of at least ``min_grain_px`` across."""
    min_area = np.pi / 4 * min_grain_px**2
    hits = n_pred = 0
    found = n_hand = 0
    ious = []
    for view in views:
        prob = predict_probs(model, view.image, tile_px, overlap_px)
        labels = split_grains(prob, 0.5, 0.5, 2 * boundary_px + 1)
        score = score_grains(labels_to_masks(labels), view.labels, min_area, view.known if view.partial else None)
        if not view.partial:
            hits += score.hits
            n_pred += score.recognised
        found += score.matched
        n_hand += score.hand
        ious.extend(score.ious.tolist())
    precision = hits / n_pred if n_pred else np.nan
    recall = found / n_hand if n_hand else np.nan
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else np.nan
    return {"precision": float(precision), "recall": float(recall), "f1": float(f1),
            "mean_iou": float(np.mean(ious)) if ious else np.nan}


def training_fingerprint(train: Sequence[tuple[Sequence[View], float]], val: Mapping[str, Sequence[View]],
                         arch: SegmenterArch, recipe: GrainRecipe, min_grain_px: float, seed: int) -> str:
    """SHA-256 (hex) of everything a training's outcome depends on: the architecture, the
    recipe, ``min_grain_px``, the seed, and every training and validation view's name, set
    weight, pixels, labels and known mask."""
    h = hashlib.sha256()
    h.update(json.dumps([dataclasses.asdict(arch), dataclasses.asdict(recipe), float(min_grain_px), int(seed)],
                        sort_keys=True).encode())
    sets = [(f"train {k} weight {wt!r}", views) for k, (views, wt) in enumerate(train)]
    sets += [(f"val {name}", views) for name, views in val.items()]
    for tag, views in sets:
        h.update(tag.encode())
        for v in views:
            h.update(f"{v.name} {v.partial} {v.zoom!r} {v.image.shape}".encode())
            for a in (v.image, v.labels, v.known):
                h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def train_segmenter(train: Sequence[tuple[Sequence[View], float]], val: Mapping[str, Sequence[View]],
                    arch: SegmenterArch, recipe: GrainRecipe, min_grain_px: float, seed: int,
                    state_path: str | os.PathLike | None = None, state_every_s: float = STATE_EVERY_S
                    ) -> tuple[GrainNet, dict[str, list[float]]]:
    """Train the grain segmenter (module docstring).

    Parameters
    ----------
    train : sequence of (views, weight)
        Training sets and their sampling weights (> 0).
    val : mapping of str to views
        Validation sets by name.
    arch : SegmenterArch
    recipe : GrainRecipe
    min_grain_px : float
        The views' smallest grain, pixels (only scores grains at least this size).
    seed : int
    state_path : path-like, optional
        Training state file (:func:`gsmtools.recognition.checkpoint.save_training_state`):
        written every ``state_every_s`` seconds of training (at the end of a step), resumed
        from when it holds this training (:func:`training_fingerprint`), removed when the
        training ends. A training stopped and started again ends with the same weights and
        history (``seconds`` aside) as one never stopped.
    state_every_s : float
        Seconds of training between two saves of the state.

    Returns
    -------
    model : GrainNet
        The weight average, in eval mode.
    history : dict of str to list of float
        ``step`` and ``train_loss`` (mean over the steps since the last entry) at each
        validation, and ``<set>_<score>`` for every validation set and score of :func:`validate`.
    """
    if recipe.crop_px % 2**arch.depth:
        raise ValueError(f"crop_px {recipe.crop_px} must be a multiple of 2**depth = {2**arch.depth}")
    if not train or any(wt <= 0 or not views for views, wt in train):
        raise ValueError("every training set needs photos and a weight > 0")
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    model = GrainNet(arch)
    opt = torch.optim.AdamW(model.parameters(), lr=recipe.lr, weight_decay=recipe.weight_decay)
    warm = max(int(_WARMUP * recipe.steps), 1)
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda t: min(1.0, (t + 1) / warm) * 0.5 * (1 + np.cos(np.pi * min(t, recipe.steps) / recipe.steps)))
    average = WeightAverage(model, recipe.ema_decay)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor([1.0, 1.0, recipe.boundary_weight]), ignore_index=IGNORE)
    history: dict[str, list[float]] = {"step": [], "train_loss": [], "seconds": []}
    losses: list[float] = []
    first, spent = 1, 0.0
    fingerprint = training_fingerprint(train, val, arch, recipe, min_grain_px, seed) if state_path else ""
    state = load_training_state(state_path, fingerprint) if state_path else None
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimiser"])
        sched.load_state_dict(state["schedule"])
        average.model.load_state_dict(state["average"])
        average.steps = int(state["average_steps"])
        rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        history, losses, spent = state["history"], list(state["losses"]), float(state["seconds"])
        first = int(state["step"]) + 1
        log.info("grain segmenter: resuming at step %d/%d from %s", first, recipe.steps, os.fspath(state_path))
    t0 = time.perf_counter() - spent
    saved = time.perf_counter()
    for step in range(first, recipe.steps + 1):
        model.train()
        x, y = _batch(rng, train, recipe)
        if (y != IGNORE).any():
            loss = loss_fn(model(x), y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        sched.step()
        average.update(model)
        if step % recipe.val_every == 0 or step == recipe.steps:
            history["step"].append(step)
            history["train_loss"].append(float(np.mean(losses)) if losses else np.nan)
            scores = []
            for name, views in val.items():
                for key, value in validate(average.model, views, min_grain_px, recipe.boundary_px).items():
                    history.setdefault(f"{name}_{key}", []).append(value)
                    scores.append(f"{name} {key} {value:.3f}")
            history["seconds"].append(time.perf_counter() - t0)
            log.info("grain segmenter step %d/%d: train loss %.4f; %s (%.0f s)", step, recipe.steps,
                     history["train_loss"][-1], ", ".join(scores) or "no validation set", history["seconds"][-1])
            losses = []
        if state_path and step < recipe.steps and time.perf_counter() - saved >= state_every_s:
            save_training_state(state_path, fingerprint, {
                "step": step, "model": model.state_dict(), "optimiser": opt.state_dict(),
                "schedule": sched.state_dict(), "average": average.model.state_dict(),
                "average_steps": average.steps, "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "history": history, "losses": losses, "seconds": time.perf_counter() - t0})
            saved = time.perf_counter()
    if state_path:
        Path(state_path).unlink(missing_ok=True)
    return average.model.eval(), history


def median_view_px(views: Sequence[View], min_grain_px: float) -> float:
    """Median equivalent diameter of the labelled grains of at least ``min_grain_px`` in the views, pixels."""
    sizes = []
    for view in views:
        areas = np.bincount(view.labels.ravel())[1:]
        d = np.sqrt(4 * areas[areas > 0] / np.pi)
        sizes.append(d[d >= min_grain_px])
    sizes = np.concatenate(sizes) if sizes else np.zeros(0)
    if not sizes.size:
        raise ValueError(f"no labelled grain of at least {min_grain_px} px in the training views")
    return float(np.median(sizes))


def training_views(sets: Sequence[Mapping], synthetic: Mapping, scene_settings: SceneSettings | None,
                   min_grain_px: float, seed: int) -> tuple[list[tuple[str, list[View], float]], dict[str, list[View]]]:
    """The training and validation views of ``recognition.grains`` (its ``sets`` and ``synthetic``).

    Parameters
    ----------
    sets : sequence of mapping
        Labelled sets (:meth:`gsmtools.recognition.realdata.LabelledSet.from_config`, plus
        ``split`` and ``weight``).
    synthetic : mapping
        ``material``, ``train_scenes``, ``val_scenes``, ``size_mm``, ``weight``.
    scene_settings : SceneSettings or None
        Scene settings of ``synthetic["material"]`` (None when no scene is asked for).
    min_grain_px : float
    seed : int
        Seed of the synthetic scenes.

    Returns
    -------
    train : list of (name, views, weight)
    val : dict of name to views
    """
    from gsmtools.recognition.realdata import LabelledSet

    train, val = [], {}
    for cfg in sets:
        spec = LabelledSet.from_config({k: v for k, v in cfg.items() if k != "weight"})
        photos = spec.load()
        views = [View.of(p, min_grain_px, spec.partial) for p in photos]
        log.info("%s (%s): %d photos, %d labelled grains, views %s px", spec.name, cfg["split"], len(photos),
                 sum(p.grain_count for p in photos), sorted({v.image.shape[0] for v in views}))
        if cfg["split"] == "val":
            val[spec.name] = views
        else:
            train.append((spec.name, views, float(cfg.get("weight", 1.0))))
    n_train, n_val = synthetic["train_scenes"], synthetic["val_scenes"]
    if n_train + n_val:
        if scene_settings is None:
            raise ValueError("synthetic scenes asked for, but no scene settings given")
        photos = synthetic_photos(synthetic["material"], scene_settings, seed, n_train + n_val, 0, synthetic["size_mm"])
        views = [View.of(p, min_grain_px, False) for p in photos]
        log.info("synthetic %s: %d training and %d validation scenes", synthetic["material"], n_train, n_val)
        if n_val:
            val[f"synthetic_{synthetic['material']}"] = views[:n_val]
        if n_train and synthetic["weight"] > 0:
            train.append((f"synthetic_{synthetic['material']}", views[n_val:], float(synthetic["weight"])))
    if not train:
        raise ValueError("recognition.grains has no training set (split: train, or synthetic train_scenes)")
    return train, val


def plot_training(history: Mapping[str, Sequence[float]], out_png: str) -> None:
    """Training loss and the validation scores (F1, recall, mean matched IoU) against step, saved atomically as PNG."""
    fig = Figure(figsize=(10, 3.6), dpi=110, layout="constrained")
    loss_ax, score_ax = fig.subplots(1, 2)
    loss_ax.plot(history["step"], history["train_loss"])
    loss_ax.set_ylabel("training loss (weighted cross-entropy)")
    for key in history:
        if key.endswith(("_f1", "_recall", "_mean_iou")):
            score_ax.plot(history["step"], history[key], label=key.replace("_", " "))
    score_ax.set_ylabel("validation, grains >= min_grain_px")
    score_ax.legend(fontsize=7)
    for ax in (loss_ax, score_ax):
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    fig.suptitle("grain segmenter: training", fontsize=10)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp)
