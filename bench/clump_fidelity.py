"""Clump fidelity against tolerance: disc count, area IoU, shape-index error, fit time.

    python bench/clump_fidelity.py --library results/library/ballast.h5 [...] --out bench/results

For each library and each area-IoU tolerance, every contour is fitted with
:func:`gsmtools.clumps.discs.fit_discs` (one core) and the union outline is measured with
the library's shape-index settings. Writes ``clump_fidelity.json`` and
``clump_fidelity.md``. What each tolerance costs in LAMMPS (atom-steps per second, against
plain discs) is ``bench/clump_cost.py``'s measurement.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy loads

import json
import platform
import time
from pathlib import Path

import h5py
import numpy as np
from bench_io import library_parser, save

from gsmtools.clumps.discs import fit_discs, union_outline
from gsmtools.library.store import read_library
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

TOLERANCES = (0.80, 0.85, 0.90, 0.93, 0.95, 0.97)


def run(libraries: list[Path], tolerances: tuple[float, ...], max_discs: int) -> dict:
    """Fit every contour of every library at every tolerance; one row per (library, tolerance)."""
    rows = []
    for path in libraries:
        lib = read_library(path)
        with h5py.File(path, "r") as f:
            settings = ShapeIndexSettings(**json.loads(f.attrs.get("shape_index_settings", "{}")))
        for tol in tolerances:
            t0 = time.perf_counter()
            fits = [fit_discs(c, tol, max_discs) for c in lib.contours]
            fit_s = time.perf_counter() - t0
            union = measure([union_outline(f.xyr) for f in fits], settings)
            n = np.array([f.n_discs for f in fits])
            unmet = [f for f in fits if not f.converged]
            rows.append({
                "library": lib.library_name, "material": lib.material, "tolerance": tol,
                "templates": len(fits), "mean_discs": float(n.mean()), "max_discs": int(n.max()),
                "one_disc_fraction": float(np.mean(n == 1)),
                "mean_area_iou": float(np.mean([f.area_iou for f in fits])),
                "unmet_at_limit": sum(f.n_discs == max_discs for f in unmet),
                "unmet_at_floor": sum(f.n_discs < max_discs for f in unmet),
                "median_abs_dEI": float(np.median(np.abs(union["EI"] - lib.EI))),
                "median_abs_dAI": float(np.median(np.abs(union["AI"] - lib.AI))),
                "median_abs_dRg": float(np.median(np.abs(union["Rg"] - lib.Rg))),
                "fit_s": fit_s, "templates_per_s": len(fits) / fit_s,
            })
    return {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
            "max_discs": max_discs, "libraries": [os.fspath(p) for p in libraries], "rows": rows}


def markdown(result: dict) -> str:
    lines = [f"# Clump fidelity against area-IoU tolerance (max_discs = {result['max_discs']}, one core)", "",
             "| library | tol | N | mean discs | max discs | 1-disc % | mean IoU | unmet (limit/floor) "
             "| med abs dEI | med abs dAI | med abs dRg | fit s | templates/s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        lines.append(
            f"| {r['library']} ({r['material']}) | {r['tolerance']:.2f} | {r['templates']} | {r['mean_discs']:.2f} "
            f"| {r['max_discs']} | {100 * r['one_disc_fraction']:.0f} | {r['mean_area_iou']:.4f} "
            f"| {r['unmet_at_limit']}/{r['unmet_at_floor']} | {r['median_abs_dEI']:.4f} | {r['median_abs_dAI']:.3f} "
            f"| {r['median_abs_dRg']:.4f} | {r['fit_s']:.2f} | {r['templates_per_s']:.0f} |")
    lines += ["", "dEI, dAI, dRg: disc-union outline minus original contour. unmet: templates below the tolerance, "
              "stopped by max_discs (limit) or by the smallest allowed disc radius 0.025 d_eq (floor). "
              "LAMMPS cost of each tolerance: clump_cost.md.",
              f"Machine {result['machine']}, Python {result['python']}.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = library_parser(__doc__.splitlines()[0], TOLERANCES, 64)
    args = parser.parse_args()
    result = run(args.library, tuple(args.tolerances), args.max_discs)
    save(args.out, "clump_fidelity", result, markdown(result))


if __name__ == "__main__":
    main()
