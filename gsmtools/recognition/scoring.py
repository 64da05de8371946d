"""Grain-by-grain scores of a recognition against hand-labelled instances.

A recognised grain *matches* a hand grain when their masks overlap with IoU >= 0.5; at
that threshold a grain can match at most one hand grain and the other way round, so the
matching is unique without any assignment step. Scores are over *scored* grains: those
of at least ``min_area_px`` pixels that touch no image border (cut grains have neither
their size nor their shape), on both sides, the rule the COCO benchmark uses for its
"ignore" regions for what lies outside:

- recall: scored hand grains matched (by any recognised grain) / scored hand grains;
- precision: scored recognised grains matched to a scored hand grain / scored recognised
  grains, leaving out those matched to a hand grain that is not scored (a grain just
  under ``min_area_px``, or cut by the border: neither right nor wrong here);
- F1 = 2 P R / (P + R); mean matched IoU over the matched scored hand grains.

Where labels are partial (``known`` given), only recall and the matched IoU mean
anything: a recognised grain in the unlabelled area may be a real grain nobody outlined.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

MATCH_IOU = 0.5


@dataclass(frozen=True)
class GrainScores:
    """Scores of one image (module docstring).

    Attributes
    ----------
    precision, recall, f1, mean_iou : float
        NaN where undefined (no scored grain on that side, or no match).
    hand, recognised, matched : int
        Scored hand grains, scored recognised grains (those matched to a hand grain that
        is not scored left out), matched scored hand grains.
    hits : int
        Scored recognised grains matched to a scored hand grain (precision's numerator).
    ious : (matched,) ndarray of float
        IoU of each matched scored hand grain.
    """

    precision: float
    recall: float
    f1: float
    mean_iou: float
    hand: int
    recognised: int
    matched: int
    hits: int
    ious: np.ndarray

    def as_dict(self) -> dict[str, float | int]:
        return {"precision": self.precision, "recall": self.recall, "f1": self.f1, "mean_iou": self.mean_iou,
                "hand": self.hand, "recognised": self.recognised, "matched": self.matched, "hits": self.hits}


def scored_labels(labels: np.ndarray, min_area_px: float) -> np.ndarray:
    """Labels of an (H, W) instance image with at least ``min_area_px`` pixels that touch no border."""
    h, w = labels.shape
    areas = np.bincount(labels.ravel())
    out = [k for k, sl in enumerate(ndimage.find_objects(labels), start=1)
           if sl is not None and sl[0].start > 0 and sl[1].start > 0 and sl[0].stop < h and sl[1].stop < w
           and areas[k] >= min_area_px]
    return np.array(out, dtype=np.int64)


def labels_to_masks(labels: np.ndarray) -> list[np.ndarray]:
    """Flat pixel indices of each instance 1..N of an (H, W) label image (empty labels left out)."""
    flat = labels.ravel()
    order = np.argsort(flat, kind="stable")
    bounds = np.searchsorted(flat[order], np.arange(1, int(flat.max(initial=0)) + 2))
    return [order[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def score_grains(masks: Sequence[np.ndarray], truth: np.ndarray, min_area_px: float,
                 known: np.ndarray | None = None) -> GrainScores:
    """Grain-by-grain scores (module docstring).

    Parameters
    ----------
    masks : sequence of 1-D ndarray of int
        Flat pixel indices (row * W + col) of each recognised grain.
    truth : (H, W) ndarray of int
        Hand instance labels, 0 background.
    min_area_px : float
        Least area of a scored grain, pixels.
    known : (H, W) ndarray of bool, optional
        Labelled pixels of a partially labelled image: precision is then NaN.
    """
    h, w = truth.shape
    truth = np.asarray(truth, dtype=np.int64)
    t_area = np.bincount(truth.ravel())
    scored_t = np.zeros(len(t_area), bool)
    scored_t[scored_labels(truth, min_area_px)] = True
    best_iou = np.zeros(len(t_area))
    n_pred, pred_hits = 0, 0
    for idx in masks:
        idx = np.asarray(idx, dtype=np.int64)
        if not idx.size:
            continue
        rows, cols = idx // w, idx % w
        scored_p = idx.size >= min_area_px and rows.min() > 0 and cols.min() > 0 and rows.max() < h - 1 \
            and cols.max() < w - 1
        under = truth.ravel()[idx]
        inter = np.bincount(under, minlength=len(t_area))
        inter[0] = 0
        k = int(np.argmax(inter))
        iou = inter[k] / (idx.size + t_area[k] - inter[k]) if inter[k] else 0.0
        if iou >= MATCH_IOU:
            best_iou[k] = max(best_iou[k], iou)
        if not scored_p:
            continue
        if iou >= MATCH_IOU and not scored_t[k]:
            continue  # matched to a hand grain that is not scored: neither right nor wrong
        n_pred += 1
        pred_hits += int(iou >= MATCH_IOU)
    matched = scored_t & (best_iou >= MATCH_IOU)
    n_hand = int(scored_t.sum())
    precision = pred_hits / n_pred if n_pred and known is None else np.nan
    recall = matched.sum() / n_hand if n_hand else np.nan
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else precision + recall
    ious = best_iou[matched]
    return GrainScores(precision=float(precision), recall=float(recall), f1=float(f1),
                       mean_iou=float(ious.mean()) if ious.size else np.nan, hand=n_hand, recognised=n_pred,
                       matched=int(matched.sum()), hits=pred_hits, ious=ious)
