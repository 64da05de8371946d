"""Run time of the demo library stage: scenes -> contours -> library, per material, one core.

    python bench/library_stage.py --out bench/results [--config config/config.yaml]

Writes ``library_stage.json`` and ``library_stage.md``: seconds per step and material,
contours per second of the library step, and the total, measured side by side in one run.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy loads

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import h5py

from gsmtools.config import derived_seed, load_config
from gsmtools.pipeline import make_contours, make_library, make_scenes


def run(cfg: dict, workdir: Path) -> dict:
    """Time each step of the library stage for every material of ``cfg``."""
    rows = []
    for material, mcfg in cfg["materials"].items():
        scenes, preview = workdir / f"{material}_scenes.h5", workdir / f"{material}_preview.png"
        contours, library = workdir / f"{material}_contours.h5", workdir / f"{material}_library.h5"
        t0 = time.perf_counter()
        make_scenes(material, mcfg, derived_seed(cfg, "scenes", material), scenes, preview)
        t1 = time.perf_counter()
        make_contours(scenes, cfg["contours"], contours, cfg["recognition"], body_class=mcfg["class"])
        t2 = time.perf_counter()
        make_library(contours, cfg["shapes"], mcfg["library"], library)
        t3 = time.perf_counter()
        with h5py.File(library) as f:
            n = len(f["records/number"])
        rows.append({"material": material, "records": n, "scenes_s": t1 - t0, "contours_s": t2 - t1,
                     "library_s": t3 - t2, "library_contours_per_s": n / (t3 - t2)})
    return {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
            "rows": rows, "total_s": sum(r["scenes_s"] + r["contours_s"] + r["library_s"] for r in rows)}


def markdown(result: dict) -> str:
    lines = ["# Demo library stage (one core)", "",
             "| material | records | scenes s | contours s | library s | library contours/s |",
             "|---|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        lines.append(f"| {r['material']} | {r['records']} | {r['scenes_s']:.2f} | {r['contours_s']:.2f} | "
                     f"{r['library_s']:.2f} | {r['library_contours_per_s']:.0f} |")
    lines += ["", f"Total: {result['total_s']:.1f} s on {result['machine']}, Python {result['python']}.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    args = parser.parse_args()
    cfg = load_config(args.config)
    with tempfile.TemporaryDirectory() as tmp:
        result = run(cfg, Path(tmp))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "library_stage.json").write_text(json.dumps(result, indent=2))
    (args.out / "library_stage.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
