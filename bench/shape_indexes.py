"""Throughput of :func:`gsmtools.shapes.indexes.measure` on one core.

Run: ``python bench/shape_indexes.py --out bench/results``. Measures contours per second
for random star-shaped contours of 256 points and writes ``shape_indexes.json`` and
``shape_indexes.md`` under ``--out``.
"""

import os

# One core: pin every BLAS / OpenMP pool before numpy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from gsmtools.shapes.indexes import ShapeIndexSettings, measure

TARGET = 2000.0  # contours per second


def random_contours(count: int, points: int, seed: int) -> list[np.ndarray]:
    """Random star-shaped outlines, ``count`` arrays of shape (points, 2), mm.

    Radius 1-10 mm with 2-8 random low harmonics and a little high-frequency noise, so
    each contour has non-trivial EI, AI and Rg; random orientation and starting point.
    """
    rng = np.random.default_rng(seed)
    phi = 2 * np.pi * np.arange(points) / points
    n = np.arange(2, 9)
    amp = rng.uniform(0, 0.08, (count, n.size))
    phase = rng.uniform(0, 2 * np.pi, (count, n.size))
    r = 1 + np.sum(amp[:, :, None] * np.cos(n[None, :, None] * phi + phase[:, :, None]), axis=1)
    r += rng.normal(0, 0.005, r.shape)
    r *= rng.uniform(1, 10, (count, 1))
    rot = rng.uniform(0, 2 * np.pi, (count, 1))
    xy = np.stack([r * np.cos(phi + rot), r * np.sin(phi + rot)], axis=-1)
    xy += rng.uniform(-50, 50, (count, 1, 2))
    flip = rng.random(count) < 0.5
    xy[flip] = xy[flip, ::-1]
    return list(xy)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--count", type=int, default=10_000)
    parser.add_argument("--points", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    contours = random_contours(args.count, args.points, seed=0)
    settings = ShapeIndexSettings()
    measure(contours[:100], settings)  # warm-up
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        measure(contours, settings)
        times.append(time.perf_counter() - start)
    best = min(times)
    rate = args.count / best
    result = {
        "benchmark": "gsmtools.shapes.indexes.measure",
        "contours": args.count,
        "points_per_contour": args.points,
        "settings": settings.__dict__,
        "threads": 1,
        "repeats": args.repeats,
        "best_seconds": best,
        "median_seconds": float(np.median(times)),
        "contours_per_second": rate,
        "target_contours_per_second": TARGET,
        "target_met": rate >= TARGET,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.processor() or platform.machine(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "shape_indexes.json").write_text(json.dumps(result, indent=2) + "\n")
    (args.out / "shape_indexes.md").write_text(
        "# Shape-index throughput\n\n"
        f"`measure` on {args.count} random contours of {args.points} points, one thread, "
        f"best of {args.repeats}.\n\n"
        "| contours/s | target | met | best s | median s |\n"
        "|---:|---:|:---:|---:|---:|\n"
        f"| {rate:.0f} | {TARGET:.0f} | {'yes' if rate >= TARGET else 'no'} "
        f"| {best:.3f} | {result['median_seconds']:.3f} |\n"
    )
    print(f"{rate:.0f} contours/s (target {TARGET:.0f}): {'met' if rate >= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
