"""Clump fidelity: discs per body against shape error, old and new generator; demo disc totals.

    python bench/clump_fidelity.py --library results/library/ballast.h5 results/library/cobble.h5 \
        results/library/sand.h5 --config config/config.yaml --out bench/results

Every contour of every library is fitted on one core by

* the **old** generator, :func:`gsmtools.clumps.discs.fit_discs` (greedy inscribed discs to an
  area-IoU tolerance, the demo's generator before issue 12), at its own tolerances;
* the **new** one, :func:`gsmtools.clumps.fit.fit_clump`, at each tolerance triple
  (|dEI|, Hausdorff / d_eq, area IoU) of ``TOLERANCES``;
* the old *placement* at the **same triple**: the shortest prefix of the greedy inscribed
  discs (the equal-area centroid disc first, as the old generator) whose union meets it.

Each body's errors are measured the same way for all (:mod:`gsmtools.clumps.shape_error`),
and its AI twice: of the raw disc union (the cusps between discs count as corners) and of
the union closed by a disc of radius ``CLOSING`` d_eq (cusps filled), against the contour
closed the same way. The rank correlation of each with the contour's AI says which
follows the contour's angularity. Finally every demo sample of ``--config`` is generated
(the sample rule's code) from the old templates at the old demo tolerances and from the
new at the config's, and its bodies and discs are counted: DEM cost scales with discs.

Writes ``clump_fidelity.json`` and ``clump_fidelity.md``. What each tolerance costs in
LAMMPS is ``bench/clump_cost.py``'s measurement.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy loads

import json
import platform
import time
from pathlib import Path

import cv2
import h5py
import numpy as np
from scipy.stats import spearmanr

from gsmtools.clumps.discs import PolygonRaster, fit_discs, normalise, outer_outline, scanline_fill
from gsmtools.clumps.fit import fit_clump
from gsmtools.clumps.knobs import clump_knobs
from gsmtools.clumps.shape_error import ShapeTarget, ShapeTolerance
from gsmtools.config import derived_seed, load_config
from gsmtools.dem.params import dem_knobs
from gsmtools.dem.sample import BodyTemplates, generate_sample
from gsmtools.library.store import read_library
from gsmtools.pipeline import sample_spec
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

from bench_io import save

TOLERANCES = ((0.05, 0.08, 0.85), (0.03, 0.05, 0.90), (0.02, 0.035, 0.93))
OLD_IOU = (0.85, 0.90, 0.93)
OLD_DEMO_IOU = {"coarse": 0.90, "sand": 0.85}  # config/config.yaml before issue 12
CLOSING = 0.05  # d_eq
MAX_DISCS = 24


def closed_outline(polygon_or_discs: np.ndarray, radius: float, pixels: int = 400) -> np.ndarray:
    """Outer outline of a shape after a morphological closing by a disc of ``radius`` (d_eq).

    ``polygon_or_discs`` is a (n, 2) polygon or (k, 3) discs in the normalised frame; drawn
    on ``pixels`` across its extent (plus room for the closing), closed, traced by OpenCV.
    """
    pad = radius + 0.02
    if polygon_or_discs.shape[1] == 3:
        xyr = polygon_or_discs
        lo, hi = (xyr[:, :2] - xyr[:, 2:]).min(axis=0) - pad, (xyr[:, :2] + xyr[:, 2:]).max(axis=0) + pad
    else:
        lo, hi = polygon_or_discs.min(axis=0) - pad, polygon_or_discs.max(axis=0) + pad
    step = float((hi - lo).max()) / pixels
    ncol, nrow = (np.ceil((hi - lo) / step).astype(int) + 1).tolist()
    if polygon_or_discs.shape[1] == 3:
        yy, xx = np.mgrid[0:nrow, 0:ncol]
        x, y = lo[0] + xx * step, lo[1] + yy * step
        mask = np.zeros((nrow, ncol), dtype=bool)
        for cx, cy, r in xyr:
            mask |= (x - cx) ** 2 + (y - cy) ** 2 <= r * r
    else:
        mask = scanline_fill(polygon_or_discs, lo, step, (nrow, ncol))  # pixel centres inside
    k = int(round(radius / step))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * k + 1, 2 * k + 1))
    closed = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, kernel)
    contours, _ = cv2.findContours(closed, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pts = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64)  # (col, row)
    return lo + pts * step


def old_placement_at(target: ShapeTarget, contour: np.ndarray, tol: ShapeTolerance) -> np.ndarray:
    """The old generator's discs, as few as meet ``tol``: the centroid disc, else a greedy prefix."""
    one = np.array([[0.0, 0.0, 0.5]])
    if target.error(one)[0].within(tol):
        return one
    outline, _ = normalise(contour)
    raster = PolygonRaster(outline, 200)
    order, _ = raster.greedy(1.0, MAX_DISCS, 0.025)  # never met: every disc down to the radius floor
    best, best_excess = order[:1], np.inf
    gap = np.full(len(target.boundary), np.inf)
    for k in range(1, len(order) + 1):
        x, y, r = order[k - 1]
        gap = np.minimum(gap, np.hypot(target.boundary[:, 0] - x, target.boundary[:, 1] - y) - r)
        if gap.max() > tol.max_hausdorff and k < len(order):
            continue
        error, _ = target.error(order[:k])
        if error.excess(tol) < best_excess:
            best, best_excess = order[:k], error.excess(tol)
        if error.within(tol):
            break
    return best


def body_errors(contours, fits, settings: ShapeIndexSettings, ref) -> dict[str, np.ndarray]:
    """Errors of each disc union (k_i, 3) against its contour; raw and closed AI."""
    targets = [ShapeTarget(c, settings) for c in contours]
    errors = [t.error(xyr)[0] for t, xyr in zip(targets, fits)]
    union = measure([outer_outline(xyr)[0] for xyr in fits], settings)
    closed_union = measure([closed_outline(xyr, CLOSING) for xyr in fits], settings)
    closed_contour = measure([closed_outline(t.outline, CLOSING) for t in targets], settings)
    return {
        "n": np.array([len(x) for x in fits]),
        "dEI": np.array([e.ei_error for e in errors]), "hausdorff": np.array([e.hausdorff for e in errors]),
        "iou": np.array([e.area_iou for e in errors]),
        "dAI_raw": np.abs(union["AI"] - ref["AI"]), "dAI_closed": np.abs(closed_union["AI"] - closed_contour["AI"]),
        "rho_raw": spearmanr(union["AI"], ref["AI"]).statistic,
        "rho_closed": spearmanr(closed_union["AI"], closed_contour["AI"]).statistic,
        "AI_closed_contour": closed_contour["AI"],
    }


def row(lib, generator: str, tolerance: str, e: dict, seconds: float | None, tol: ShapeTolerance | None) -> dict:
    met = np.ones(len(e["n"]), dtype=bool) if tol is None else (
        (e["dEI"] <= tol.max_ei_error) & (e["hausdorff"] <= tol.max_hausdorff) & (e["iou"] >= tol.min_area_iou))
    return {
        "library": lib.library_name, "material": lib.material, "generator": generator, "tolerance": tolerance,
        "templates": len(e["n"]), "mean_discs": float(e["n"].mean()), "max_discs": int(e["n"].max()),
        "one_disc_fraction": float(np.mean(e["n"] == 1)), "met_fraction": float(met.mean()),
        **{f"median_{k}": float(np.median(e[k])) for k in ("dEI", "hausdorff", "iou", "dAI_raw", "dAI_closed")},
        **{f"p90_{k}": float(np.percentile(e[k], 90)) for k in ("dEI", "hausdorff", "dAI_raw", "dAI_closed")},
        "spearman_AI_raw": float(e["rho_raw"]), "spearman_AI_closed": float(e["rho_closed"]),
        "templates_per_s": None if seconds is None else len(e["n"]) / seconds,
    }


def fidelity(paths: list[Path]) -> tuple[list[dict], dict]:
    rows, templates = [], {}
    for path in paths:
        lib = read_library(path)
        with h5py.File(path, "r") as f:
            settings = ShapeIndexSettings(**json.loads(f.attrs.get("shape_index_settings", "{}")))
        ref = {"AI": lib.AI}
        for iou in OLD_IOU:
            t0 = time.process_time()
            fits = [fit_discs(c, iou, MAX_DISCS).xyr for c in lib.contours]
            seconds = time.process_time() - t0
            rows.append(row(lib, "old", f"IoU {iou:.2f}", body_errors(lib.contours, fits, settings, ref), seconds,
                            None))
            templates[(lib.material, "old", iou)] = fits
            print(rows[-1]["library"], "old", iou, f"{rows[-1]['mean_discs']:.2f} discs", flush=True)
        for triple in TOLERANCES:
            tol = ShapeTolerance(*triple)
            name = f"{triple[0]:g} / {triple[1]:g} / {triple[2]:.2f}"
            t0 = time.process_time()
            fits = [fit_clump(c, tol, MAX_DISCS, settings).xyr for c in lib.contours]
            seconds = time.process_time() - t0
            rows.append(row(lib, "new", name, body_errors(lib.contours, fits, settings, ref), seconds, tol))
            templates[(lib.material, "new", triple)] = fits
            print(rows[-1]["library"], "new", name, f"{rows[-1]['mean_discs']:.2f} discs, "
                  f"{rows[-1]['templates_per_s']:.1f} templates/s", flush=True)
            old = [old_placement_at(ShapeTarget(c, settings), c, tol) for c in lib.contours]
            rows.append(row(lib, "old placement", name, body_errors(lib.contours, old, settings, ref), None, tol))
            print(rows[-1]["library"], "old placement", name, f"{rows[-1]['mean_discs']:.2f} discs", flush=True)
    return rows, templates


def demo_discs(config: Path, paths: list[Path]) -> list[dict]:
    """Bodies and discs of every demo sample, old templates (old demo IoU) against new (config)."""
    cfg = load_config(config)
    by_material = {read_library(p).material: p for p in paths}
    sets = {}
    for material, path in by_material.items():
        lib = read_library(path)
        with h5py.File(path, "r") as f:
            settings = ShapeIndexSettings(**json.loads(f.attrs.get("shape_index_settings", "{}")))
        body_class = cfg["materials"][material]["class"]
        knobs = clump_knobs(cfg["clumps"], body_class)
        tol = ShapeTolerance(knobs["max_ei_error"], knobs["max_hausdorff"], knobs["min_area_iou"])
        old = [fit_discs(c, OLD_DEMO_IOU[body_class], MAX_DISCS) for c in lib.contours]
        new = [fit_clump(c, tol, 1 if knobs["discs_only"] else knobs["max_discs"], settings) for c in lib.contours]
        for name, fits in (("old", old), ("new", new)):
            sets[(material, name)] = BodyTemplates(xyr=[f.xyr for f in fits],
                                                   polar_moment=np.array([f.polar_moment for f in fits]),
                                                   number=np.asarray(lib.number))
    rows = []
    for sample, s in cfg["samples"].items():
        spec = sample_spec(s, dem_knobs(cfg["dem"], "sample"), derived_seed(cfg, "sample", sample))
        entry = {"sample": sample}
        for name in ("old", "new"):
            smp = generate_sample(spec, sets[(s["coarse"], name)], sets.get(("sand", name)))
            entry[name] = {"bodies": smp.n_bodies, "coarse": smp.n_coarse, "sand": smp.n_sand, "discs": smp.n_atoms,
                           "rigid_bodies": int(np.sum(smp.n_discs > 1)),
                           "coarse_discs": int(smp.n_discs[smp.body_class == "coarse"].sum()),
                           "sand_discs": int(smp.n_discs[smp.body_class == "sand"].sum())}
        rows.append(entry)
        print(sample, entry["old"]["discs"], "->", entry["new"]["discs"], "discs", flush=True)
    return rows


def markdown(result: dict) -> str:
    lines = ["# Clump fidelity: discs per body against shape error (one core)", "",
             f"max_discs {MAX_DISCS}. Errors of the disc union against the contour: |dEI|, Hausdorff distance of "
             "the outlines (d_eq), area IoU (holes filled); |dAI| raw (the union's outline) and closed (union and "
             f"contour closed by a disc of {CLOSING} d_eq, which fills the cusps between discs); rho: Spearman "
             "rank correlation of the union's AI with the contour's. Generators: old = greedy inscribed discs to "
             "an area IoU; new = `fit_clump` to the triple |dEI| / Hausdorff / IoU; old placement = the old "
             "greedy discs, as few as meet the same triple. met: share of bodies within the triple.", "",
             "| library | generator | tolerance | mean discs | max | 1-disc % | met % | med abs dEI | med H | p90 H "
             "| med IoU | med abs dAI raw / closed | rho AI raw / closed | templates/s |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        speed = "-" if r["templates_per_s"] is None else f"{r['templates_per_s']:.0f}"
        lines.append(
            f"| {r['library']} ({r['material']}) | {r['generator']} | {r['tolerance']} | {r['mean_discs']:.2f} "
            f"| {r['max_discs']} | {100 * r['one_disc_fraction']:.0f} | {100 * r['met_fraction']:.0f} "
            f"| {r['median_dEI']:.4f} | {r['median_hausdorff']:.3f} | {r['p90_hausdorff']:.3f} "
            f"| {r['median_iou']:.3f} | {r['median_dAI_raw']:.3f} / {r['median_dAI_closed']:.3f} "
            f"| {r['spearman_AI_raw']:.2f} / {r['spearman_AI_closed']:.2f} | {speed} |")
    lines += ["", "## Demo samples: bodies and discs (the sample rule's code, config "
              f"`{result['config']}`)", "",
              f"old: old generator at the old demo tolerances (IoU {OLD_DEMO_IOU['coarse']} coarse, "
              f"{OLD_DEMO_IOU['sand']} sand); new: `fit_clump` at the config's.", "",
              "| sample | bodies (sand) | discs old | discs new | new / old | rigid bodies old / new "
              "| coarse discs old / new | sand discs old / new | discs new, sand as discs |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["demo"]:
        o, n = r["old"], r["new"]
        lines.append(f"| {r['sample']} | {n['bodies']} ({n['sand']}) | {o['discs']} | {n['discs']} "
                     f"| {n['discs'] / o['discs']:.2f} | {o['rigid_bodies']} / {n['rigid_bodies']} "
                     f"| {o['coarse_discs']} / {n['coarse_discs']} | {o['sand_discs']} / {n['sand_discs']} "
                     f"| {n['coarse_discs'] + n['sand']} |")
    total_o = sum(r["old"]["discs"] for r in result["demo"])
    total_n = sum(r["new"]["discs"] for r in result["demo"])
    total_d = sum(r["new"]["coarse_discs"] + r["new"]["sand"] for r in result["demo"])
    lines += [f"| all | | {total_o} | {total_n} | {total_n / total_o:.2f} | | | | {total_d} |", "",
              "discs new, sand as discs: the new coarse clumps with every sand grain one disc "
              "(`clumps.sand_as_discs: true`).", "",
              "templates/s: CPU time of the fit alone, one core (the machine was shared; wall time is longer). "
              f"Machine {result['machine']}, Python {result['python']}.", ""]
    return "\n".join(lines)


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", type=Path, nargs="+", required=True)
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    args = parser.parse_args()
    rows, _ = fidelity(args.library)
    result = {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
              "max_discs": MAX_DISCS, "closing_d_eq": CLOSING, "tolerances": TOLERANCES, "old_iou": OLD_IOU,
              "libraries": [os.fspath(p) for p in args.library], "config": os.fspath(args.config),
              "rows": rows, "demo": demo_discs(args.config, args.library)}
    save(args.out, "clump_fidelity", result, markdown(result))


if __name__ == "__main__":
    main()
