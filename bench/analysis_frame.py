"""Time to analyse one frame of 1e5 disc contacts on one core (target: under 1 s).

Run: ``python bench/analysis_frame.py --out bench/results``. Builds a synthetic frame
(40,000 bodies, a quarter of them sand; 100,000 disc-disc contacts, a third of the body
pairs touching at two or three disc pairs as clumps do; 2,000 disc-wall contacts) and times
:func:`gsmtools.analysis.run.analyse_frame` on it: the body-level merge, Eq. 13 stress, the
coordination numbers with and without rattlers, forces by type, sliding, and the five
anisotropy fits overall and per type. Writes ``analysis_frame.json`` and ``.md``.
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

from gsmtools.analysis.frames import Frame
from gsmtools.analysis.run import analyse_frame

TARGET_S = 1.0


def synthetic_frame(n_contacts: int, n_bodies: int, seed: int) -> Frame:
    """A frame with the run file's tables: random bodies in a 1 m x 2 m box, contacts between near ids."""
    rng = np.random.default_rng(seed)
    ids = np.arange(1, n_bodies + 1)
    bodies = {"id": ids, "class": np.where(rng.random(n_bodies) < 0.25, "sand", "coarse"),
              "x": rng.uniform(0, 1, n_bodies), "y": rng.uniform(0, 2, n_bodies),
              "angle": rng.uniform(0, 6.3, n_bodies), "mass": np.full(n_bodies, 0.1)}
    n_pairs = n_contacts  # more than needed: the repeated pairs are cut to n_contacts
    first = rng.integers(1, n_bodies + 1, n_pairs)
    second = (first + rng.integers(1, 200, n_pairs) - 1) % n_bodies + 1
    repeat = rng.choice([1, 2, 3], n_pairs, p=[0.66, 0.23, 0.11])
    body1, body2 = np.repeat(first, repeat)[:n_contacts], np.repeat(second, repeat)[:n_contacts]
    swap = rng.random(n_contacts) < 0.5  # LAMMPS lists a pair either way round
    body1, body2 = np.where(swap, body2, body1), np.where(swap, body1, body2)
    angle = rng.uniform(0, 2 * np.pi, n_contacts)
    normal = np.column_stack([np.cos(angle), np.sin(angle)])
    fn = rng.exponential(2000.0, n_contacts)
    ft = (rng.uniform(-0.5, 0.5, n_contacts) * fn)[:, None] * np.column_stack([-normal[:, 1], normal[:, 0]])
    contacts = {"atom1": np.arange(n_contacts), "atom2": np.arange(n_contacts), "body1": body1, "body2": body2,
                "point": rng.uniform(0, 1, (n_contacts, 2)), "normal": normal, "fn": fn, "ft": ft,
                "overlap": np.full(n_contacts, 1e-6), "sliding": np.zeros(n_contacts, dtype=bool)}
    n_wall = 2000
    wall = rng.integers(0, 4, n_wall)
    inward = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])[wall]
    wall_contacts = {"wall": wall, "atom": np.arange(n_wall), "body": rng.integers(1, n_bodies + 1, n_wall),
                     "point": rng.uniform(0, 1, (n_wall, 2)),
                     "force": inward * rng.exponential(2000.0, n_wall)[:, None]}
    return Frame(index=0, axial_strain=0.1, time=1.0, walls=np.array([0.0, 1.0, 0.0, 2.0]), bodies=bodies,
                 contacts=contacts, wall_contacts=wall_contacts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--contacts", type=int, default=100_000)
    parser.add_argument("--bodies", type=int, default=40_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    frame = synthetic_frame(args.contacts, args.bodies, seed=0)
    out = analyse_frame(frame, mu=0.5, sliding_threshold=0.9999)  # warm-up
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        analyse_frame(frame, mu=0.5, sliding_threshold=0.9999)
        times.append(time.perf_counter() - start)
    best, median = min(times), float(np.median(times))
    result = {
        "benchmark": "gsmtools.analysis.run.analyse_frame",
        "disc_contacts": args.contacts, "body_contacts": int(out["n_contacts"]), "bodies": args.bodies,
        "wall_contacts": len(frame.wall_contacts["wall"]), "threads": 1, "repeats": args.repeats,
        "best_seconds": best, "median_seconds": median, "target_seconds": TARGET_S, "target_met": median < TARGET_S,
        "python": platform.python_version(), "numpy": np.__version__,
        "machine": platform.processor() or platform.machine(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "analysis_frame.json").write_text(json.dumps(result, indent=2) + "\n")
    (args.out / "analysis_frame.md").write_text(
        "# Analysis of one frame\n\n"
        f"`analyse_frame` on a synthetic frame of {args.contacts} disc contacts ({result['body_contacts']} body "
        f"contacts after the merge), {args.bodies} bodies, one thread, {args.repeats} repeats.\n\n"
        "| median s | best s | target s | met |\n"
        "|---:|---:|---:|:---:|\n"
        f"| {median:.3f} | {best:.3f} | {TARGET_S:.1f} | {'yes' if median < TARGET_S else 'no'} |\n"
    )
    print(f"{median:.3f} s per frame (target {TARGET_S} s): {'met' if median < TARGET_S else 'NOT met'}")


if __name__ == "__main__":
    main()
