"""Recognition of real photographs against hand counts: detector + U-Net vs classical baseline.

    python bench/real_photos.py [--real /work/shared/data/real] [--out bench/results] [--weights DIR]

The photos are not in the repository (``/work/shared/data/real``, its README): three FH
photos of cobble-sand (ImageGrains, 0.39 mm/px, hand instance masks), 24 coins
(scikit-image) and 12 whole candies (OpenCV's smarties; 14 with the two cut by the
border). Nothing is trained on them; the masks only score.

Hand count of an FH photo: the labels that touch no image border (whole grains) with at
least ``MIN_MM`` equivalent diameter (200 px, what the recognisers are also limited
to). Each recogniser is scored by its count, the median and quartiles of its grains'
equivalent diameters sqrt(4 A / pi), and, matched to the hand masks (each recognised
grain to the hand grain it overlaps most), the median mask IoU and the share of hand
grains found with IoU >= 0.5.

Settings: the cobble weights with the shipped config's score threshold and flips
(``SCORE_THRESHOLD``, ``FLIP_TTA``; nothing is tuned on these photos) and the size range
``FH_SIZE_MM`` (ISO 14688-1 medium and coarse gravel, 6.3-63 mm); coins and candies have
no scale, so they are read at a nominal 1 mm/px with the size range ``OBJECT_SIZE_PX``
(objects 30-90 px across, by eye). The classical baseline runs with ``polarity auto``
and the same size ranges. The networks' count on the FH photos is also given at the
score thresholds ``SWEEP`` (the count is the knob a user can turn).
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # run as the benchmark; tests import its settings and must not change their env
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")  # one core, set before numpy and torch load

import argparse
import platform
import time
from pathlib import Path

import cv2
import numpy as np
import torch
from bench_io import save
from scipy import ndimage

from gsmtools.recognition import WEIGHTS_DIR
from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
from gsmtools.recognition.recognise import NeuralRecogniser, read_image, within_sizes

FH_MM_PER_PX = 0.39
MIN_MM = float(np.sqrt(4 * 200 / np.pi) * FH_MM_PER_PX)
FH_SIZE_MM = (6.3, 63.0)
OBJECT_SIZE_PX = (30.0, 90.0)
SCORE_THRESHOLD = 0.3  # as config/config.yaml ships (recognition.detector.score_threshold)
NMS_IOU = 0.45
FLIP_TTA = True  # as config/config.yaml ships (recognition.detector.flip_tta)
SWEEP = (0.1, 0.2, 0.3, 0.4)
OTHERS = {"skimage/coins.png": 24, "opencv/smarties.png": 12}


def whole_hand_labels(mask: np.ndarray, mm_per_px: float, min_mm: float) -> np.ndarray:
    """Labels of a (H, W) int instance mask that touch no border and are at least ``min_mm`` across."""
    h, w = mask.shape
    areas = np.bincount(mask.ravel())
    keep = [k for k, sl in enumerate(ndimage.find_objects(mask), start=1)
            if sl is not None and sl[0].start > 0 and sl[1].start > 0 and sl[0].stop < h and sl[1].stop < w]
    return np.array([k for k in keep if np.sqrt(4 * areas[k] / np.pi) * mm_per_px >= min_mm], dtype=np.int64)


def recognisers(weights: Path, mm_per_px: float, size_range_mm: tuple[float, float]) -> dict:
    det, unet = weights / "detector_cobble.pt", weights / "unet_cobble.pt"
    return {"unet": NeuralRecogniser(det, unet, SCORE_THRESHOLD, NMS_IOU, mm_per_px, size_range_mm, FLIP_TTA),
            "classical": ClassicalRecogniser(ClassicalSettings(min_area_px=1, polarity="auto"))}


def sizes_mm(parts, mm_per_px: float) -> np.ndarray:
    return np.array([np.sqrt(4 * p.area_px / np.pi) * mm_per_px for p in parts])


def match(parts, mask: np.ndarray, hand: np.ndarray) -> tuple[float, float]:
    """Median IoU of the recognised grains with the hand grain each overlaps most, and the
    share of the hand grains ``hand`` found at IoU >= 0.5."""
    ious, found = [], set()
    for p in parts:
        m = p.full_mask(mask.shape)
        labels, counts = np.unique(mask[m], return_counts=True)
        counts, labels = counts[labels > 0], labels[labels > 0]
        if not len(labels):
            ious.append(0.0)
            continue
        k = int(labels[np.argmax(counts)])
        truth = mask == k
        iou = float(np.sum(m & truth) / np.sum(m | truth))
        ious.append(iou)
        if iou >= 0.5 and k in hand:
            found.add(k)
    return (float(np.median(ious)) if ious else 0.0), len(found) / max(len(hand), 1)


def run(real: Path, weights: Path) -> dict:
    torch.set_num_threads(1)
    rows = []
    for photo in sorted((real / "imagegrains_FH").glob("*_[0-9].jpg")):
        mask = cv2.imread(str(photo.with_name(photo.stem + "_mask.tif")), cv2.IMREAD_UNCHANGED)
        hand = whole_hand_labels(mask, FH_MM_PER_PX, MIN_MM)
        areas = np.bincount(mask.ravel())
        hand_mm = np.sqrt(4 * areas[hand] / np.pi) * FH_MM_PER_PX
        image = read_image(photo)
        for method, rec in recognisers(weights, FH_MM_PER_PX, FH_SIZE_MM).items():
            t0 = time.perf_counter()
            parts = within_sizes(rec.recognise(image), FH_MM_PER_PX, (MIN_MM, FH_SIZE_MM[1]))
            seconds = time.perf_counter() - t0
            d = sizes_mm(parts, FH_MM_PER_PX)
            iou, recall = match(parts, mask, set(hand.tolist()))
            rows.append({"photo": photo.name, "method": method, "count": len(parts), "hand_count": len(hand),
                         "median_mm": float(np.median(d)) if len(d) else None,
                         "quartiles_mm": [float(v) for v in np.percentile(d, [25, 75])] if len(d) else None,
                         "hand_median_mm": float(np.median(hand_mm)),
                         "hand_quartiles_mm": [float(v) for v in np.percentile(hand_mm, [25, 75])],
                         "median_iou": iou, "hand_found": recall, "seconds": seconds})
            print(rows[-1], flush=True)
            if method == "unet":
                rows[-1]["sweep"] = {}
                for th in SWEEP:
                    rec.score_threshold = th
                    d = sizes_mm(within_sizes(rec.recognise(image), FH_MM_PER_PX, (MIN_MM, FH_SIZE_MM[1])), FH_MM_PER_PX)
                    rows[-1]["sweep"][str(th)] = [len(d), float(np.median(d)) if len(d) else None]
                rec.score_threshold = SCORE_THRESHOLD
    for name, count in OTHERS.items():
        if not (real / name).exists():
            continue
        image = read_image(real / name)
        for method, rec in recognisers(weights, 1.0, OBJECT_SIZE_PX).items():
            parts = within_sizes(rec.recognise(image), 1.0, OBJECT_SIZE_PX)
            d = sizes_mm(parts, 1.0)
            rows.append({"photo": name, "method": method, "count": len(parts), "hand_count": count,
                         "median_px": float(np.median(d)) if len(d) else None})
            print(rows[-1], flush=True)
    return {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
            "weights": os.fspath(weights), "fh_size_mm": FH_SIZE_MM, "object_size_px": OBJECT_SIZE_PX,
            "score_threshold": SCORE_THRESHOLD, "min_mm": MIN_MM, "rows": rows}


def _f(v, spec: str = ".1f") -> str:
    return "-" if v is None else format(v, spec)


def markdown(result: dict) -> str:
    lines = ["# Recognition of real photographs", "",
             f"Cobble weights (`{result['weights']}`), score threshold {result['score_threshold']}, size range "
             f"{result['fh_size_mm'][0]}-{result['fh_size_mm'][1]} mm on the FH photos (0.39 mm/px); classical "
             "baseline with polarity auto. Hand: whole grains (not touching the border) of at least "
             f"{result['min_mm']:.1f} mm (200 px); sizes are equivalent diameters, median [quartiles]. "
             "Matched: each recognised grain to the hand grain it overlaps most; found: hand grains matched at "
             f"IoU >= 0.5. One core ({result['machine']}).", "",
             "| photo | method | count | hand count | median mm [quartiles] | hand median mm [quartiles] | "
             "median IoU | hand grains found | s |", "|---|---|---:|---:|---|---|---:|---:|---:|"]
    for r in result["rows"]:
        if "hand_median_mm" not in r:
            continue
        q = "-" if r["quartiles_mm"] is None else f"[{r['quartiles_mm'][0]:.1f}, {r['quartiles_mm'][1]:.1f}]"
        hq = f"[{r['hand_quartiles_mm'][0]:.1f}, {r['hand_quartiles_mm'][1]:.1f}]"
        lines.append(f"| {r['photo']} | {r['method']} | {r['count']} | {r['hand_count']} | {_f(r['median_mm'])} {q} | "
                     f"{r['hand_median_mm']:.1f} {hq} | {r['median_iou']:.2f} | {r['hand_found']:.2f} | "
                     f"{r['seconds']:.1f} |")
    lines += ["", "Detector + U-Net on the FH photos at other score thresholds: count / hand count, median mm.", "",
              "| photo | " + " | ".join(f"score >= {th}" for th in SWEEP) + " |", "|---|" + "---:|" * len(SWEEP)]
    for r in result["rows"]:
        if "sweep" in r:
            cells = [f"{r['sweep'][str(th)][0]} / {r['hand_count']}, {_f(r['sweep'][str(th)][1])}" for th in SWEEP]
            lines.append(f"| {r['photo']} | " + " | ".join(cells) + " |")
    lines += ["", f"Objects without a scale, read at a nominal 1 mm/px, size range {result['object_size_px'][0]:.0f}-"
              f"{result['object_size_px'][1]:.0f} px:", "", "| photo | method | count | true count | median px |",
              "|---|---|---:|---:|---:|"]
    for r in result["rows"]:
        if "median_px" in r:
            lines.append(f"| {r['photo']} | {r['method']} | {r['count']} | {r['hand_count']} | {_f(r['median_px'])} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", type=Path, default=Path("/work/shared/data/real"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--weights", type=Path, default=WEIGHTS_DIR, help="folder of {detector,unet}_cobble.pt")
    args = parser.parse_args()
    if not (args.real / "imagegrains_FH").is_dir():
        raise SystemExit(f"no FH photos in {args.real}/imagegrains_FH (see the README there)")
    result = run(args.real, args.weights)
    save(args.out, "real_photos", result, markdown(result))


if __name__ == "__main__":
    main()
