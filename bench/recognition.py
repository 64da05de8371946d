"""Recognition accuracy and speed on held-out synthetic scenes: detector + U-Net vs classical baseline.

    python bench/recognition.py --out bench/results [--config config/config.yaml] [--weights DIR]
    python bench/recognition.py --trade --out bench/results [--weights DIR]

For each material, the ``test`` split of the recognition seed (scenes never used in
training or validation, :mod:`gsmtools.recognition.training`) is recognised by

- the detector + U-Net with the weights of ``--weights`` (default: the shipped ones), and
- the classical baseline (threshold + distance transform + watershed),

and scored against the fully visible particles: detector AP@0.5 (= mAP@0.5, one class per
material) and precision/recall at the configured score threshold; the median mask IoU of
the matched particles (a prediction matches the ground-truth particle whose box it
overlaps with IoU >= 0.5); the errors of EI, AI and Rg of the recognised contour against
the ground-truth contour (the contour the ``ground_truth`` source makes from the true
mask), median and 90th percentile; and throughput, particles per second on one core
(recognition only, contours excluded). The calibration board and a 3 x 3 mosaic are
measured on a test scene too. Writes ``recognition.json`` and ``recognition.md``.

``--trade`` instead trains U-Nets of other sizes and input resolutions on a short recipe
(cobble, :data:`TRADE_EPOCHS` epochs) and scores them behind the same detector on the same
test scenes; writes ``recognition_unet_trade.json`` and ``.md``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy and torch load

import argparse
import json
import platform
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

from gsmtools.config import derived_seed, load_config
from gsmtools.io.atomic import atomic_path
from gsmtools.pipeline import scene_settings
from gsmtools.recognition import WEIGHTS_DIR
from gsmtools.recognition.calibration import find_board
from gsmtools.recognition.checkpoint import save_weights
from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
from gsmtools.recognition.contours import ContourSettings, mask_to_contour
from gsmtools.recognition.detector import average_precision, box_iou
from gsmtools.recognition.mosaic import stitch, tile_grid
from gsmtools.recognition.recognise import NeuralRecogniser, contours_of
from gsmtools.recognition.training import Recipe, split_scenes, train_unet, visible_boxes
from gsmtools.recognition.unet import UNetArch, segment_boxes
from gsmtools.scenes.board import draw_board
from gsmtools.shapes.indexes import measure

INDEXES = ("EI", "AI", "Rg")
TRADE_EPOCHS = 6


def score(recognise, scenes, contour_settings: ContourSettings, threshold: float, ranked=None) -> dict:
    """Accuracy and throughput of one recogniser on a list of scenes (module docstring).

    ``ranked(image) -> (boxes, scores)``, when given, supplies the ranked boxes that AP is
    computed from (the detector at a score threshold of 0.001, as YOLOv5 validates);
    otherwise AP comes from the recogniser's own particles and scores.
    """
    preds, truths, ious, errors = [], [], [], {k: [] for k in INDEXES}
    seconds, found = 0.0, 0
    pairs = []  # (recognised contour, ground-truth contour)
    for sc in scenes:
        t0 = time.perf_counter()
        parts = recognise(sc.image)
        seconds += time.perf_counter() - t0
        found += len(parts)
        boxes, labels = visible_boxes(sc)
        pb = np.array([p.bbox for p in parts], dtype=np.float64).reshape(-1, 4)
        preds.append(ranked(sc.image) if ranked else (pb, np.array([p.score for p in parts])))
        truths.append(boxes)
        if not len(parts) or not len(boxes):
            continue
        iou = box_iou(pb, boxes)
        h = sc.labels.shape[0]
        for j, label in enumerate(labels):
            i = int(np.argmax(iou[:, j]))
            if iou[i, j] < 0.5:
                continue
            truth = sc.labels == label
            mask = parts[i].full_mask(truth.shape)
            ious.append(float(np.sum(mask & truth) / np.sum(mask | truth)))
            contour, _ = contours_of([[parts[i]]], [sc.mm_per_px], [h], contour_settings, ["bench"])
            if contour:
                pairs.append((contour[0], mask_to_contour(truth, sc.mm_per_px, image_height=h,
                                                          smooth_px=contour_settings.smooth_px)))
    ap, _, _ = average_precision(preds, truths)
    confident = [(b[s >= threshold], s[s >= threshold]) for b, s in preds]
    _, precision, recall = average_precision(confident, truths)
    if pairs:
        got, want = measure([p[0] for p in pairs]), measure([p[1] for p in pairs])
        for k in INDEXES:
            errors[k] = np.abs(got[k] - want[k])
    return {
        "map50": ap, "precision": precision, "recall": recall,
        "visible_particles": int(sum(len(t) for t in truths)), "matched": len(ious),
        "median_mask_iou": float(np.median(ious)) if ious else 0.0,
        **{f"{k}_err_median": float(np.median(errors[k])) if len(errors[k]) else None for k in INDEXES},
        **{f"{k}_err_p90": float(np.percentile(errors[k], 90)) if len(errors[k]) else None for k in INDEXES},
        "particles_per_s": found / seconds if seconds else 0.0, "seconds": seconds,
    }


def neural(weights: Path, material: str, cfg: dict, mm_per_px: float, unet: Path | None = None) -> NeuralRecogniser:
    det = cfg["recognition"]["detector"]
    return NeuralRecogniser(weights / f"detector_{material}.pt", unet or weights / f"unet_{material}.pt",
                            det["score_threshold"], det["nms_iou"], mm_per_px, flip_tta=det["flip_tta"])


def scale_checks(scene) -> dict:
    """Board on a test scene (a larger picture of it) and a 3 x 3 mosaic of it, with and without noise."""
    image = np.kron(scene.image, np.ones((2, 2, 1), dtype=np.uint8))  # 2x upsampled: room for the 150 mm board
    mm_per_px = scene.mm_per_px / 2
    draw_board(image, (image.shape[0] / 2, image.shape[1] / 2), 0.3, mm_per_px)
    cal = find_board(image)
    tiles, offsets = tile_grid(scene.image)
    exact = stitch(tiles)
    rng = np.random.default_rng(0)
    noisy = [np.clip(t + rng.normal(0, 2.5, t.shape), 0, 255).astype(np.uint8) for t in tiles]
    with_noise = stitch(noisy)
    return {"board_mm_per_px_true": mm_per_px, "board_mm_per_px_found": cal.mm_per_px,
            "board_scale_rel_error": abs(cal.mm_per_px / mm_per_px - 1),
            "board_control_error_mm": cal.control_error_mm, "mosaic_seam_error": exact.seam_error,
            "mosaic_positions_exact": bool(np.array_equal(exact.offsets_rc, offsets)),
            "mosaic_seam_error_noisy_tiles": with_noise.seam_error,
            "mosaic_positions_exact_noisy_tiles": bool(np.array_equal(with_noise.offsets_rc, offsets))}


def trade(cfg: dict, test, contour_settings: ContourSettings, weights: Path, workdir: Path) -> list[dict]:
    """U-Nets of other sizes and input resolutions, trained on a short recipe, scored on cobble's test scenes."""
    material = "cobble"
    mcfg = cfg["materials"][material]
    settings = scene_settings(mcfg)
    seed = derived_seed(cfg, "recognition", material)
    recipe = Recipe(**cfg["recognition"]["recipes"][cfg["recognition"]["recipe"]])
    train = split_scenes(material, settings, seed, recipe, "train")
    val = split_scenes(material, settings, seed, recipe, "val")
    rows, models = [], []
    for input_px, base in ((32, 8), (64, 4), (64, 8), (96, 8)):
        arch = UNetArch(input_px=input_px, base=base, depth=3, margin=cfg["recognition"]["unet"]["margin"])
        t0 = time.perf_counter()
        model, history = train_unet(train, val, arch, recipe, TRADE_EPOCHS, seed)
        path = workdir / f"unet_{input_px}_{base}.pt"
        save_weights(path, "unet", arch, model.state_dict(), history, {"mm_per_px": settings.mm_per_px,
                                                                        "image_px": settings.image_size_px})
        rec = neural(weights, material, cfg, settings.mm_per_px, unet=path)
        detections = iter([rec.detect(sc.image) for sc in test])  # timed below: the U-Net alone

        def segment_next(image: np.ndarray, rec: NeuralRecogniser = rec, detections: Iterator = detections) -> list:
            return rec.segment(image, *next(detections))

        result = score(segment_next, test, contour_settings, cfg["recognition"]["detector"]["score_threshold"])
        models.append(model)
        rows.append({"input_px": input_px, "base": base, "parameters": sum(p.numel() for p in model.parameters()),
                     "train_s": time.perf_counter() - t0, "median_mask_iou": result["median_mask_iou"],
                     "EI_err_median": result["EI_err_median"], "Rg_err_median": result["Rg_err_median"]})
        print(f"trade {input_px} px, base {base}: IoU {result['median_mask_iou']:.4f}", flush=True)
    for row, speed in zip(rows, unet_speeds(models, test[0].image, visible_boxes(test[0])[0])):
        row["unet_particles_per_s"] = speed
    return rows


def unet_speeds(models: list, image: np.ndarray, boxes: np.ndarray, repeats: int = 7) -> list[float]:
    """Windows per second of each U-Net on the boxes of one image: the best of ``repeats`` rounds
    that time every model in turn, so that a shared machine's load falls on all of them alike."""
    best = np.full(len(models), np.inf)
    for _ in range(repeats):
        for k, model in enumerate(models):
            t0 = time.perf_counter()
            segment_boxes(model, image, boxes)
            best[k] = min(best[k], time.perf_counter() - t0)
    return list(len(boxes) / best)


def run(cfg: dict, weights: Path) -> dict:
    torch.set_num_threads(1)
    contour_cfg = {k: v for k, v in cfg["contours"].items() if k != "source"}
    contour_settings = ContourSettings(**contour_cfg)
    threshold = cfg["recognition"]["detector"]["score_threshold"]
    rows, tests = [], {}
    for material, mcfg in cfg["materials"].items():
        settings = scene_settings(mcfg)
        seed = derived_seed(cfg, "recognition", material)
        recipe = Recipe(**cfg["recognition"]["recipes"][cfg["recognition"]["recipe"]])
        test = split_scenes(material, settings, seed, recipe, "test")
        tests[material] = test
        cls = mcfg["class"]
        low = neural(weights, material, cfg, settings.mm_per_px)
        low.score_threshold = 0.001

        def ranked(image: np.ndarray, low: NeuralRecogniser = low) -> tuple[np.ndarray, np.ndarray]:
            return low.detect(image)[:2]

        methods = {"unet": (neural(weights, material, cfg, settings.mm_per_px).recognise, ranked),
                   "classical": (ClassicalRecogniser(ClassicalSettings(**cfg["recognition"]["classical"],
                                                                       cls=cls)).recognise, None)}
        for method, (recognise, rank) in methods.items():
            result = score(recognise, test, contour_settings, threshold, rank)
            rows.append({"material": material, "method": method, "test_scenes": len(test), **result})
            print(f"{material} {method}: mAP@0.5 {result['map50']:.3f}, IoU {result['median_mask_iou']:.4f}, "
                  f"{result['particles_per_s']:.1f} particles/s", flush=True)
    return {**_machine(weights), "rows": rows,
            "scale": scale_checks(tests["ballast"][0] if "ballast" in tests else next(iter(tests.values()))[0])}


def _machine(weights: Path) -> dict:
    return {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
            "torch_threads": torch.get_num_threads(), "weights": os.fspath(weights)}


def run_trade(cfg: dict, weights: Path, workdir: Path) -> dict:
    """The U-Net trade on cobble's test split."""
    torch.set_num_threads(1)
    contour_settings = ContourSettings(**{k: v for k, v in cfg["contours"].items() if k != "source"})
    settings = scene_settings(cfg["materials"]["cobble"])
    recipe = Recipe(**cfg["recognition"]["recipes"][cfg["recognition"]["recipe"]])
    test = split_scenes("cobble", settings, derived_seed(cfg, "recognition", "cobble"), recipe, "test")
    return {**_machine(weights), "unet_trade": trade(cfg, test, contour_settings, weights, workdir)}


def _fmt(v, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def markdown(result: dict) -> str:
    lines = ["# Recognition on held-out synthetic scenes", "",
             "Test split of the recognition seed (never trained or validated on); one core "
             f"({result['machine']}, Python {result['python']}); weights `{result['weights']}`. Targets: "
             "mAP@0.5 >= 0.88 (paper), median mask IoU >= 0.9. Index errors: |recognised - ground truth| "
             "over the matched fully visible particles, median / 90th percentile.", "",
             "| material | method | scenes | visible | matched | mAP@0.5 | precision | recall | median IoU | "
             "EI err | AI err | Rg err | particles/s |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        errs = [f"{_fmt(r[f'{k}_err_median'], '.4f')} / {_fmt(r[f'{k}_err_p90'], '.4f')}" for k in INDEXES]
        lines.append(f"| {r['material']} | {r['method']} | {r['test_scenes']} | {r['visible_particles']} | "
                     f"{r['matched']} | {r['map50']:.3f} | {r['precision']:.3f} | {r['recall']:.3f} | "
                     f"{r['median_mask_iou']:.4f} | {' | '.join(errs)} | {r['particles_per_s']:.1f} |")
    s = result["scale"]
    lines += ["", "## Scale", "",
              f"Calibration board on a test scene at {s['board_mm_per_px_true']:.4f} mm/px: found "
              f"{s['board_mm_per_px_found']:.5f} mm/px (relative error {s['board_scale_rel_error']:.1e}), "
              f"control-point error {s['board_control_error_mm']:.3f} mm.",
              f"3 x 3 mosaic with 2/3 overlap: seam error {s['mosaic_seam_error']:.2f} grey levels, positions "
              f"{'exact' if s['mosaic_positions_exact'] else 'off'}; with independent sensor noise (sd 2.5) on "
              f"each tile: seam error {s['mosaic_seam_error_noisy_tiles']:.2f}, positions "
              f"{'exact' if s['mosaic_positions_exact_noisy_tiles'] else 'off'}."]
    return "\n".join(lines) + "\n"


def trade_markdown(result: dict) -> str:
    lines = [f"# U-Net size and input resolution (cobble, {TRADE_EPOCHS} epochs of the demo recipe)", "",
             "Each U-Net segments the boxes of the same detector on the held-out test scenes; IoU and index errors "
             "over the matched fully visible particles; U-Net throughput on one core, best of 7 interleaved passes "
             f"over the boxes of one scene ({result['machine']}).", ""]
    lines += ["| input px | base channels | parameters | median IoU | EI err median | Rg err median | "
              "U-Net particles/s | train s |", "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["unet_trade"]:
        lines.append(f"| {r['input_px']} | {r['base']} | {r['parameters']} | {r['median_mask_iou']:.4f} | "
                     f"{_fmt(r['EI_err_median'], '.4f')} | {_fmt(r['Rg_err_median'], '.4f')} | "
                     f"{r['unet_particles_per_s']:.0f} | {r['train_s']:.0f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--weights", type=Path, default=WEIGHTS_DIR, help="folder of {detector,unet}_{material}.pt")
    parser.add_argument("--trade", action="store_true", help="train and score U-Nets of other sizes instead")
    args = parser.parse_args()
    cfg = load_config(args.config)
    if args.trade:
        with tempfile.TemporaryDirectory() as tmp:
            result, name, text = run_trade(cfg, args.weights, Path(tmp)), "recognition_unet_trade", trade_markdown
    else:
        result, name, text = run(cfg, args.weights), "recognition", markdown
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out / f"{name}.json") as tmp:
        tmp.write_text(json.dumps(result, indent=2))
    with atomic_path(args.out / f"{name}.md") as tmp:
        tmp.write_text(text(result))
    print(text(result))


if __name__ == "__main__":
    main()
