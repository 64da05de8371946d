"""Recognition of real photographs, grain by grain: detector + U-Net, classical baseline, grain segmenter.

    python bench/real_photos.py [--real /work/shared/data/real] [--out bench/results] [--weights DIR]
                                [--config config/config.yaml] [--work results/bench_real_photos] [--folds 1 2 3]
                                [--train-only]

The photos are not in the repository (``/work/shared/data/real``, its README): three FH
photos of cobble-sand (ImageGrains, 0.39 mm/px, hand instance masks), 24 coins
(scikit-image) and 12 whole candies (OpenCV's smarties; 14 with the two cut by the border).

Scores (:mod:`gsmtools.recognition.scoring`): a recognised grain matches a hand grain at
mask IoU >= 0.5; precision, recall, F1 and the mean IoU of the matched grains, over the
grains of at least ``MIN_AREA_PX`` (200 px) that touch no border, on both sides. Grain
sizes (:mod:`gsmtools.recognition.gsd`): D16, D50, D84 of the b-axis (minimum Feret
diameter) and of the equivalent diameter of those grains, recognised against hand, as
relative errors. Throughput: megapixels of photo per second of ``recognise`` (one core,
the machine shared with other jobs: a lower bound).

The grain segmenter is scored by **cross-validation** over the three FH photos: fold k
trains it (``gsmtools.pipeline.train_grain_segmenter``, the config's recipe, with the FH
set cut to the two other photos; rocks_coco and the synthetic scenes as in the config)
and scores it on photo k, which it never saw. Fold weights are kept in ``--work`` and
reused while they record the same training photos and recipe. Nothing was tuned on a
fold's test photo (docs/recognition.md, "The grain segmenter": how the recipe was chosen).

Settings: detector + U-Net with the cobble weights, the shipped config's score threshold
and flips, size range ``FH_SIZE_MM`` (ISO 14688-1 medium and coarse gravel, 6.3-63 mm);
classical baseline with polarity auto; the grain segmenter with the config's thresholds
and the same size range (the view zoom: its smallest size drawn at ``min_grain_px``),
and also on the photo resampled by ``SCALES`` with the size range, a wide one
(``WIDE_SIZE_MM``, two passes) and none (the photo's pixels: ``min_grain_px`` to half
its shorter side). Zoom scan: the median size, in view pixels, of the grains the
segmenter finds at each of ``SCAN_ZOOMS`` (why no size range is not estimated from the
grains found). Threshold sweeps: detector score
(``SWEEP``) and the segmenter's interior threshold (``GRAIN_SWEEP``). Coins and candies
have no scale: read at a nominal 1 mm/px, objects 30-90 px (``OBJECT_SIZE_PX``), counted.

The scores are also pooled over the three photos (each photo scored by the recogniser that
never saw it: for the segmenter, its fold) and set beside the issue's baseline table
(``ISSUE_BASELINE``, issue 14: the same protocol before the segmenter existed). Writes
``real_photos.{json,md,png}``; the figure shows the scores per fold, the hand and recognised
b-axis distributions of each test photo, and fold 3's photo with the outlines.
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as the benchmark; tests import its settings and must not change their env
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")  # one core, set before numpy and torch load

import argparse
import copy
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import torch
from scipy import ndimage

from gsmtools.io.images import read_image
from gsmtools.recognition import WEIGHTS_DIR, shipped_weights
from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
from gsmtools.recognition.contours import mask_to_contour
from gsmtools.recognition.gsd import grain_measures, percentiles
from gsmtools.recognition.particles import particle_contour
from gsmtools.recognition.recognise import NeuralRecogniser, within_sizes
from gsmtools.recognition.scoring import score_grains, scored_labels

from bench_io import save

FH_MM_PER_PX = 0.39
MIN_AREA_PX = 200
MIN_MM = float(np.sqrt(4 * MIN_AREA_PX / np.pi) * FH_MM_PER_PX)
FH_SIZE_MM = (6.3, 63.0)
OBJECT_SIZE_PX = (30.0, 90.0)
SCORE_THRESHOLD = 0.3  # as config/config.yaml ships (recognition.detector.score_threshold)
NMS_IOU = 0.45
FLIP_TTA = True  # as config/config.yaml ships (recognition.detector.flip_tta)
SWEEP = (0.1, 0.2, 0.3, 0.4)
GRAIN_SWEEP = (0.3, 0.4, 0.5, 0.6, 0.7)
SCALES = (0.5, 1.0, 2.0, 3.0)
WIDE_SIZE_MM = (2.0, 63.0)  # ratio 31.5: two passes of the grain segmenter
SCAN_ZOOMS = (0.125, 0.25, 0.5, 0.71, 1.0, 1.41, 2.0)
OTHERS = {"skimage/coins.png": 24, "opencv/smarties.png": 12}
ISSUE_BASELINE = {"unet": {"f1": 0.36, "precision": 0.48, "recall": 0.30, "mean_iou": 0.69},
                  "classical": {"f1": 0.13, "precision": None, "recall": None, "mean_iou": 0.50}}
"""Issue 14's table (FH-like gravel in a sand matrix, grains >= 200 px, IoU >= 0.5, border grains left out)."""
TARGET = {"f1": 0.8, "mean_iou": 0.8, "d50_error": 0.10}
"""Issue 14's "done when" on a photo never trained on."""
SHARED_PREFIX = "../shared/data/real"
FH_SET = "imagegrains_FH"


def whole_hand_labels(mask: np.ndarray, mm_per_px: float, min_mm: float) -> np.ndarray:
    """Labels of a (H, W) int instance mask that touch no border and are at least ``min_mm`` across."""
    return scored_labels(mask, np.pi / 4 * (min_mm / mm_per_px) ** 2)


def recognisers(weights: Path, mm_per_px: float, size_range_mm: tuple[float, float]) -> dict:
    """Detector + U-Net (cobble weights in ``weights``) and the classical baseline."""
    det, unet = weights / "detector_cobble.pt", weights / "unet_cobble.pt"
    return {"unet": NeuralRecogniser(det, unet, SCORE_THRESHOLD, NMS_IOU, mm_per_px, size_range_mm, FLIP_TTA),
            "classical": ClassicalRecogniser(ClassicalSettings(min_area_px=1, polarity="auto"))}


def grain_recogniser(weights: Path, cfg: dict, mm_per_px: float | None, size_range_mm):
    """The grain segmenter with the config's knobs (``recognition.grains``)."""
    from gsmtools.pipeline import grain_recogniser as make

    return make(weights, cfg["recognition"]["grains"], mm_per_px, size_range_mm, "coarse", min_area_px=1)


def fh_photos(real: Path) -> list[Path]:
    return sorted((real / "imagegrains_FH").glob("*_[0-9].jpg"))


def hand_mask(photo: Path) -> np.ndarray:
    return cv2.imread(str(photo.with_name(photo.stem + "_mask.tif")), cv2.IMREAD_UNCHANGED).astype(np.int64)


def _grains_cfg(cfg: dict, real: Path, train_photos: list[str]) -> dict:
    """``recognition.grains`` with the real photos read from ``real`` and the FH set cut to ``train_photos``."""
    grains = copy.deepcopy(cfg["recognition"]["grains"])
    for s in grains["sets"]:
        for key in ("folder", "coco", "mm_per_px_csv"):
            if isinstance(s.get(key), str) and s[key].startswith(SHARED_PREFIX):
                s[key] = os.fspath(real) + s[key][len(SHARED_PREFIX):]
        if s["name"] == FH_SET:
            s["photos"] = list(train_photos)
    return grains


def _recipe_of(grains: dict) -> dict:
    """What makes a training: ``recognition.grains`` less the photos' paths and the FH set's photo list."""
    out = {k: v for k, v in grains.items() if k != "sets"}
    out["sets"] = [{k: v for k, v in s.items() if k not in ("folder", "coco", "mm_per_px_csv", "photos")}
                   for s in grains.get("sets", [])]
    return out


def fold_weights(cfg: dict, real: Path, work: Path, test: Path, others: list[Path]) -> Path:
    """Weights of the fold that holds ``test`` out (trained here unless ``work`` has them)."""
    from gsmtools.config import derived_seed
    from gsmtools.pipeline import grain_state_path, train_grain_segmenter
    from gsmtools.recognition.checkpoint import save_weights
    from gsmtools.recognition.segmenter import SegmenterArch, load_segmenter

    path = work / f"grains_without_{test.stem}.pt"
    grains = _grains_cfg(cfg, real, [p.stem for p in others])
    for candidate in (shipped_weights("grains"), path):  # the shipped weights are the fold of the config's FH photos
        if candidate.exists():
            _, payload = load_segmenter(candidate)
            trained = {Path(n).stem for n in payload["train_photos"]}
            fh = {p.stem for p in fh_photos(real)}
            if _recipe_of(payload.get("config", {})) == _recipe_of(grains) and trained & fh == {p.stem for p in others}:
                return candidate
    print(f"training the fold without {test.name} ...", flush=True)
    model, history, extra = train_grain_segmenter(grains, cfg["materials"], derived_seed(cfg, "recognition", "grains"),
                                                  grain_state_path(path))
    assert test.stem not in {Path(n).stem for n in extra["train_photos"]}
    save_weights(path, "grains", SegmenterArch(**grains["arch"]), model.state_dict(), history, extra)
    return path


def contours_of_parts(parts, mm_per_px: float, height: int) -> list[np.ndarray]:
    return [particle_contour(p, mm_per_px, height, 0.7) for p in parts]


def contours_of_labels(mask: np.ndarray, labels: np.ndarray, mm_per_px: float) -> list[np.ndarray]:
    out = []
    for k in labels:
        sl = ndimage.find_objects((mask == k).astype(np.int32))[0]
        r0, c0 = max(sl[0].start - 2, 0), max(sl[1].start - 2, 0)
        crop = mask[r0 : sl[0].stop + 2, c0 : sl[1].stop + 2] == k
        out.append(mask_to_contour(crop, mm_per_px, (r0, c0), image_height=mask.shape[0], smooth_px=0.7))
    return out


def scores(parts, mask: np.ndarray, hand_sizes: tuple[np.ndarray, np.ndarray], mm_per_px: float = FH_MM_PER_PX,
           min_area_px: float = MIN_AREA_PX) -> dict:
    """Grain-by-grain scores and D16/D50/D84 errors (b-axis, equivalent diameter) of recognised grains on one photo."""
    shape = mask.shape
    s = score_grains([np.flatnonzero(p.full_mask(shape)) for p in parts], mask, min_area_px)
    h, w = shape
    scored = [p for p in parts if p.area_px >= min_area_px and p.bbox[0] > 0 and p.bbox[1] > 0 and p.bbox[2] < h
              and p.bbox[3] < w]
    b, d = grain_measures(contours_of_parts(scored, mm_per_px, h))
    out = {**s.as_dict(), "grain_b_axis_mm": b.tolist()}
    for name, mine, hand in (("b_axis", b, hand_sizes[0]), ("d_equiv", d, hand_sizes[1])):
        out[f"{name}_mm"] = percentiles(mine).tolist()
        out[f"{name}_error"] = (percentiles(mine) / percentiles(hand) - 1).tolist()
    return out


def _brief(row: dict) -> dict:
    """A score row without its per-grain sizes (the sweeps keep only the percentiles)."""
    return {k: v for k, v in row.items() if k != "grain_b_axis_mm"}


def pooled(rows: list[dict]) -> list[dict]:
    """Scores of each method pooled over its rows (photos): counts summed, mean IoU weighted by matches."""
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        hits, rec, matched, hand = (sum(r[k] for r in sel) for k in ("hits", "recognised", "matched", "hand"))
        precision = hits / rec if rec else float("nan")
        recall = matched / hand if hand else float("nan")
        iou = sum(r["mean_iou"] * r["matched"] for r in sel if r["matched"]) / matched if matched else float("nan")
        f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else float("nan")
        out.append({"method": method, "photos": len(sel), "f1": f1, "precision": precision, "recall": recall,
                    "mean_iou": iou, "matched": matched, "hand": hand, "hits": hits, "recognised": rec})
    return out


def outline_overlay(image: np.ndarray, mask: np.ndarray, parts, scored: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB: the photo with the scored hand grains outlined, green where a recognised grain
    matches (IoU >= 0.5) and red where none does, and the recognised grains in blue."""
    area = np.bincount(mask.ravel())
    recognised = np.zeros(mask.shape, np.int32)
    matched = set()
    for i, p in enumerate(parts, start=1):
        m = p.full_mask(mask.shape)
        recognised[m] = i
        inter = np.bincount(mask[m], minlength=len(area))
        inter[0] = 0
        j = int(np.argmax(inter))
        if inter[j] and inter[j] / (m.sum() + area[j] - inter[j]) >= 0.5:
            matched.add(j)
    out = image.copy()
    found = np.isin(mask, [k for k in scored if k in matched])
    missed = np.isin(mask, [k for k in scored if k not in matched])
    for labels, colour in ((recognised, (40, 90, 255)), (np.where(found, mask, 0), (0, 230, 0)),
                           (np.where(missed, mask, 0), (255, 0, 0))):
        edge = np.zeros(mask.shape, bool)
        edge[:-1] |= labels[:-1] != labels[1:]
        edge[:, :-1] |= labels[:, :-1] != labels[:, 1:]
        out[edge & (labels > 0)] = colour
    return out


def figure(result: dict, overlays: dict, out_png: Path) -> None:
    """Scores per fold and method, hand and recognised b-axis distributions, and fold 3's outlines (PNG)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from gsmtools.io.atomic import atomic_path

    fig = Figure(figsize=(15, 5.0), dpi=110, layout="constrained")
    ax_s, ax_g, ax_o = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.3, 1.0, 1.0]})
    keys = ("f1", "precision", "recall", "mean_iou")
    methods = ("unet", "classical", "grains")
    names = {"unet": "detector + U-Net", "classical": "classical", "grains": "grain segmenter"}
    groups = [(r["fold"], r["photo"]) for r in result["rows"] if r["method"] == "grains"]
    width = 0.8 / len(methods)
    for j, method in enumerate(methods):
        for i, key in enumerate(keys):
            vals = []
            for fold, _ in groups:
                row = next(r for r in result["rows"] if r["fold"] == fold and r["method"] == method)
                vals.append(np.nan_to_num(row[key]))
            x = i * (len(groups) + 1) + np.arange(len(groups))
            ax_s.bar(x + (j - 1) * width, vals, width, color=f"C{j}", label=names[method] if i == 0 else None)
    ticks = [i * (len(groups) + 1) + g for i in range(len(keys)) for g in range(len(groups))]
    short = {"f1": "F1", "precision": "P", "recall": "R", "mean_iou": "IoU"}
    ax_s.set_xticks(ticks, [f"{short[k]}\n{f}" for k in keys for f, _ in groups], fontsize=7)
    ax_s.set_xlabel("score and fold (test photo)", fontsize=8)
    ax_s.axhline(TARGET["f1"], color="k", lw=0.8, ls="--", label="target F1, IoU 0.8")
    ax_s.set_ylim(0, 1)
    ax_s.set_ylabel("grain by grain, grains >= 200 px, IoU >= 0.5")
    ax_s.legend(fontsize=7, loc="upper left")
    ax_s.set_title("FH photos, each scored by a recogniser never trained on it", fontsize=9)
    for j, (fold, photo) in enumerate(groups):
        hand = np.sort(result["hand"][photo]["grain_b_axis_mm"])
        row = next(r for r in result["rows"] if r["fold"] == fold and r["method"] == "grains")
        mine = np.sort(row["grain_b_axis_mm"])
        for values, style, who in ((hand, "-", "hand"), (mine, "--", "segmenter")):
            if values.size:
                ax_g.step(values, 100 * np.arange(1, values.size + 1) / values.size, style, where="post",
                          color=f"C{j + 3}", label=f"fold {fold} {who} (n={values.size})")
    ax_g.set_xscale("log")
    ax_g.xaxis.set_major_formatter(ScalarFormatter())
    ax_g.xaxis.set_minor_formatter(NullFormatter())
    ax_g.set_xticks([5, 10, 20, 50])
    ax_g.set_xlabel("b-axis (minimum Feret), mm")
    ax_g.set_ylabel("percent finer by number")
    ax_g.grid(alpha=0.3, which="both")
    ax_g.legend(fontsize=7, loc="lower right")
    ax_g.set_title("grain sizes of the scored grains", fontsize=9)
    photo = groups[-1][1] if groups else None
    if photo in overlays:
        ax_o.imshow(overlays[photo])
        ax_o.set_title(f"fold {groups[-1][0]}, {photo}:\nscored hand grains found (green), missed (red); "
                       "segmenter (blue)", fontsize=8)
    ax_o.set_axis_off()
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp)


def _timed(rec, image):
    t0 = time.perf_counter()
    parts = rec.recognise(image)
    return parts, time.perf_counter() - t0


def run(real: Path, weights: Path, cfg: dict, work: Path, folds: list[int], train_only: bool) -> tuple[dict, dict]:
    """The result (JSON) and, per test photo, its outline overlay (for the figure)."""
    torch.set_num_threads(1)
    photos = fh_photos(real)
    rows, sweeps, autos, scans, hand, overlays = [], [], [], [], {}, {}
    for k in folds:
        test = photos[k - 1]
        others = [p for p in photos if p != test]
        wpath = fold_weights(cfg, real, work, test, others)
        if train_only:
            continue
        mask = hand_mask(test)
        labels = whole_hand_labels(mask, FH_MM_PER_PX, MIN_MM)
        b, d = grain_measures(contours_of_labels(mask, labels, FH_MM_PER_PX))
        hand[test.name] = {"count": len(labels), "b_axis_mm": percentiles(b).tolist(),
                           "d_equiv_mm": percentiles(d).tolist(), "grain_b_axis_mm": b.tolist()}
        image = read_image(test)
        mp = image.shape[0] * image.shape[1] / 1e6
        methods = {**recognisers(weights, FH_MM_PER_PX, FH_SIZE_MM),
                   "grains": grain_recogniser(wpath, cfg, FH_MM_PER_PX, FH_SIZE_MM)}
        for method, rec in methods.items():
            parts, seconds = _timed(rec, image)
            rows.append({"fold": k, "photo": test.name, "method": method, **scores(parts, mask, (b, d)),
                         "seconds": seconds, "mp_per_s": mp / seconds, "weights": os.fspath(wpath)
                         if method == "grains" else os.fspath(weights)})
            print({key: v for key, v in rows[-1].items() if key != "grain_b_axis_mm"}, flush=True)
            if method == "grains":
                overlays[test.name] = outline_overlay(image, mask, parts, labels)
        for th in SWEEP:
            methods["unet"].score_threshold = th
            sweeps.append({"photo": test.name, "method": "unet", "threshold": th,
                           **_brief(scores(methods["unet"].recognise(image), mask, (b, d)))})
        for th in GRAIN_SWEEP:
            methods["grains"].interior_threshold = th
            sweeps.append({"photo": test.name, "method": "grains", "threshold": th,
                           **_brief(scores(methods["grains"].recognise(image), mask, (b, d)))})
        for factor in SCALES:  # the photo resampled: another camera distance, same grains
            img_f = image if factor == 1 else cv2.resize(image, None, fx=factor, fy=factor, interpolation=(
                cv2.INTER_AREA if factor < 1 else cv2.INTER_LINEAR))
            mask_f = mask if factor == 1 else cv2.resize(mask.astype(np.int32), (img_f.shape[1], img_f.shape[0]),
                                                         interpolation=cv2.INTER_NEAREST).astype(np.int64)
            scale = FH_MM_PER_PX / factor
            for size_range in (FH_SIZE_MM, WIDE_SIZE_MM, None):
                rec = grain_recogniser(wpath, cfg, scale, size_range)
                parts, seconds = _timed(rec, img_f)
                autos.append({"photo": test.name, "factor": factor, "mm_per_px": scale,
                              "size_range": None if size_range is None else list(size_range),
                              "passes": len(rec.last_passes), "zoom": rec.last_passes[-1][0],
                              **_brief(scores(parts, mask_f, (b, d), scale, factor**2 * MIN_AREA_PX)),
                              "seconds": seconds})
                print(autos[-1], flush=True)
        rec = methods["grains"]
        for zoom in SCAN_ZOOMS:
            view, _ = rec.view_labels(image, zoom)
            d = np.sqrt(4 * np.bincount(view.ravel())[1:] / np.pi)
            d = d[d >= rec.min_grain_px / 2]
            scans.append({"photo": test.name, "zoom": zoom, "grains": int(d.size),
                          "median_view_px": float(np.median(d)) if d.size else None})
    others_rows = []
    shipped = shipped_weights("grains")
    for name, count in OTHERS.items():
        if train_only or not (real / name).exists():
            continue
        image = read_image(real / name)
        methods = recognisers(weights, 1.0, OBJECT_SIZE_PX)
        if shipped.exists():
            methods["grains"] = grain_recogniser(shipped, cfg, 1.0, OBJECT_SIZE_PX)
        for method, rec in methods.items():
            parts = within_sizes(rec.recognise(image), 1.0, OBJECT_SIZE_PX)
            d = np.array([np.sqrt(4 * p.area_px / np.pi) for p in parts])
            others_rows.append({"photo": name, "method": method, "count": len(parts), "true_count": count,
                                "median_px": float(np.median(d)) if len(d) else None})
            print(others_rows[-1], flush=True)
    return {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
            "weights": os.fspath(weights), "fh_size_mm": FH_SIZE_MM, "object_size_px": OBJECT_SIZE_PX,
            "score_threshold": SCORE_THRESHOLD, "min_area_px": MIN_AREA_PX,
            "grains": {k: cfg["recognition"]["grains"][k] for k in ("arch", "min_grain_px", "interior_threshold",
                                                                   "foreground_threshold", "recipe")},
            "hand": hand, "rows": rows, "pooled": pooled(rows), "issue_baseline": ISSUE_BASELINE, "target": TARGET,
            "sweeps": sweeps, "auto_zoom": autos, "zoom_scan": scans, "others": others_rows}, overlays


def _f(v, spec: str = ".2f") -> str:
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, spec)


def _pct(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{100 * v:+.0f} %"


def _mean(rows, key):
    values = [r[key] for r in rows if r[key] is not None and np.isfinite(r[key])]
    return float(np.mean(values)) if values else None


def markdown(result: dict) -> str:
    g = result["grains"]
    lines = ["# Recognition of real photographs, grain by grain", "",
             f"`{result['command']}` (figure: `real_photos.png`).", "",
             "FH photos (cobble-sand, 0.39 mm/px) against the hand masks; scored grains: at least "
             f"{result['min_area_px']} px, not touching the border, on both sides; a match is mask IoU >= 0.5. "
             f"Detector + U-Net: cobble weights, score threshold {result['score_threshold']}, flips, size range "
             f"{result['fh_size_mm'][0]}-{result['fh_size_mm'][1]} mm; classical: polarity auto; grain segmenter: "
             f"cross-validated (fold k trained on the two other FH photos, rocks_coco and synthetic scenes, tested "
             f"on photo k), base {g['arch']['base']}, depth {g['arch']['depth']}, min_grain_px {g['min_grain_px']}, "
             f"thresholds interior {g['interior_threshold']} / foreground {g['foreground_threshold']}, "
             f"{g['recipe']['steps']} steps, same size range. D errors: recognised / hand - 1 of the percentiles "
             f"by number. One core ({result['machine']}), shared with other jobs.", "",
             "| fold: test photo | method | F1 | precision | recall | mean matched IoU | matched / hand | "
             "b-axis D16 / D50 / D84 error | equiv. D50 error | MP/s |",
             "|---|---|---:|---:|---:|---:|---:|---|---:|---:|"]
    for r in result["rows"]:
        err = " / ".join(_pct(v) for v in r["b_axis_error"])
        lines.append(f"| {r['fold']}: {r['photo']} | {r['method']} | {_f(r['f1'])} | {_f(r['precision'])} | "
                     f"{_f(r['recall'])} | {_f(r['mean_iou'])} | {r['matched']} / {r['hand']} | {err} | "
                     f"{_pct(r['d_equiv_error'][1])} | {_f(r['mp_per_s'], '.3f')} |")
    for method in ("unet", "classical", "grains"):
        sel = [r for r in result["rows"] if r["method"] == method]
        if sel:
            lines.append(f"| mean of the folds | {method} | {_f(_mean(sel, 'f1'))} | {_f(_mean(sel, 'precision'))} | "
                         f"{_f(_mean(sel, 'recall'))} | {_f(_mean(sel, 'mean_iou'))} | | "
                         f"D50 {_pct(np.mean([r['b_axis_error'][1] for r in sel]))} | "
                         f"{_pct(np.mean([r['d_equiv_error'][1] for r in sel]))} | "
                         f"{_f(_mean(sel, 'mp_per_s'), '.3f')} |")
    lines += ["", "Pooled over the three photos (counts summed; mean IoU over every match), beside issue 14's table "
              "(same protocol, before the grain segmenter; its second set, river gravel and beach pebbles from "
              "another camera, is not among the photos here). Targets on a photo never trained on: F1 >= "
              f"{TARGET['f1']}, mean matched IoU >= {TARGET['mean_iou']}, D50 within "
              f"{100 * TARGET['d50_error']:.0f} %.",
              "", "| method | F1 | precision | recall | mean matched IoU | matched / hand | issue 14: F1 | precision | "
              "recall | mean IoU |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["pooled"]:
        base = result["issue_baseline"].get(r["method"], {})
        lines.append(f"| {r['method']} | {_f(r['f1'])} | {_f(r['precision'])} | {_f(r['recall'])} | "
                     f"{_f(r['mean_iou'])} | {r['matched']} / {r['hand']} | {_f(base.get('f1'))} | "
                     f"{_f(base.get('precision'))} | {_f(base.get('recall'))} | {_f(base.get('mean_iou'))} |")
    lines += ["", "Hand grain sizes (scored grains), mm:", "", "| photo | count | b-axis D16 / D50 / D84 | "
              "equiv. D16 / D50 / D84 |", "|---|---:|---|---|"]
    for photo, h in result["hand"].items():
        lines.append(f"| {photo} | {h['count']} | {' / '.join(f'{v:.1f}' for v in h['b_axis_mm'])} | "
                     f"{' / '.join(f'{v:.1f}' for v in h['d_equiv_mm'])} |")
    lines += ["", "Threshold sweeps (detector score; segmenter interior threshold): F1, precision / recall, "
              "mean matched IoU, b-axis D50 error.", "",
              "| photo | method | threshold | F1 | precision / recall | mean IoU | b-axis D50 error |",
              "|---|---|---:|---:|---|---:|---:|"]
    for r in result["sweeps"]:
        lines.append(f"| {r['photo']} | {r['method']} | {r['threshold']} | {_f(r['f1'])} | {_f(r['precision'])} / "
                     f"{_f(r['recall'])} | {_f(r['mean_iou'])} | {_pct(r['b_axis_error'][1])} |")
    lines += ["", "Grain segmenter across scales: each test photo resampled by a factor (its scale divided by it; "
              f"scored grains of at least {result['min_area_px']} px times the factor squared), with the size range "
              f"{result['fh_size_mm'][0]}-{result['fh_size_mm'][1]} mm (one pass), {WIDE_SIZE_MM[0]}-{WIDE_SIZE_MM[1]} "
              "mm (two passes), or none (photo px: from min_grain_px pixels, zoom 1, to half the photo's shorter "
              "side); zoom: of the finest pass. Upsampled photos (factor > 1) are blurred versions of the same "
              "pixels, which no training view was: what their finer passes see is not a sharper camera's photo.", "",
              "| photo | factor | mm/px | size range | passes | zoom | F1 | precision / recall | mean IoU | "
              "b-axis D50 error |", "|---|---:|---:|---|---:|---:|---:|---|---:|---:|"]
    for r in result["auto_zoom"]:
        rng = "photo px" if r["size_range"] is None else f"{r['size_range'][0]:g}-{r['size_range'][1]:g} mm"
        lines.append(f"| {r['photo']} | {r['factor']:g} | {r['mm_per_px']:.3f} | {rng} | {r['passes']} | "
                     f"{r['zoom']:.2f} | {_f(r['f1'])} | {_f(r['precision'])} / {_f(r['recall'])} | "
                     f"{_f(r['mean_iou'])} | {_pct(r['b_axis_error'][1])} |")
    lines += ["", "Zoom scan: grains the segmenter finds on each test photo seen at a zoom (of at least "
              "min_grain_px / 2 view pixels across) and their median size in view pixels. It hardly follows the "
              "zoom: a gravel-sand mixture offers grains of every size, so the size of the grains found does not "
              "tell the scale.", "",
              "| photo | " + " | ".join(f"zoom {z:g}" for z in SCAN_ZOOMS) + " |",
              "|---|" + "---:|" * len(SCAN_ZOOMS)]
    for photo in dict.fromkeys(r["photo"] for r in result["zoom_scan"]):
        cells = [f"{r['grains']}, {_f(r['median_view_px'], '.1f')} px" for r in result["zoom_scan"]
                 if r["photo"] == photo]
        lines.append(f"| {photo} | " + " | ".join(cells) + " |")
    lines += ["", "Objects without a scale, read at a nominal 1 mm/px, size range "
              f"{result['object_size_px'][0]:.0f}-{result['object_size_px'][1]:.0f} px "
              "(grain segmenter: the shipped weights, never trained on them):", "",
              "| photo | method | count | true count | median px |", "|---|---|---:|---:|---:|"]
    for r in result["others"]:
        lines.append(f"| {r['photo']} | {r['method']} | {r['count']} | {r['true_count']} | "
                     f"{_f(r['median_px'], '.1f')} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    from gsmtools.config import load_config

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", type=Path, default=Path("/work/shared/data/real"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--weights", type=Path, default=WEIGHTS_DIR, help="folder of {detector,unet}_cobble.pt")
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--work", type=Path, default=Path("results/bench_real_photos"), help="fold weights")
    parser.add_argument("--folds", type=int, nargs="+", default=[1, 2, 3], choices=[1, 2, 3])
    parser.add_argument("--train-only", action="store_true", help="train the missing fold weights and stop")
    args = parser.parse_args()
    if len(fh_photos(args.real)) != 3:
        raise SystemExit(f"no FH photos in {args.real}/imagegrains_FH (see the README there)")
    import logging

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    result, overlays = run(args.real, args.weights, load_config(args.config), args.work, args.folds, args.train_only)
    if not args.train_only:
        result["command"] = " ".join(["python bench/real_photos.py", *sys.argv[1:]])
        save(args.out, "real_photos", result, markdown(result))
        figure(result, overlays, args.out / "real_photos.png")


if __name__ == "__main__":
    main()
