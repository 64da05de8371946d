"""Cost of the body-level local damping per timestep, against the same run without it.

    python bench/damping_cost.py --start results/runs/SC20B/pack.h5 --out bench/results

Starts from a packed sample (its ``shear.json`` beside it gives the timestep) with the
shearing contact law, walls at rest, and times N timesteps in one ``run`` in each mode, side
by side in one run of this script, on 1 and 2 MPI ranks:

* ``none``: no damping at all (no damping fixes in the deck);
* ``local``: the paper's local damping 0.7 of every body (``templates/damping.lmp``: fix
  damping/cundall on the lone discs, the clumps' ``fix external`` callback of
  :class:`gsmtools.dem.damping.RigidBodyDamping`);
* ``viscous``: dashpots of damping ratio 0.3 on every contact instead (``pair granular`` with
  ``damping coeff_restitution``), for comparison.

Each mode is timed three times and the fastest kept (the machine is shared). Writes
``damping_cost.json`` and ``.md``: atom-steps/s per mode and the cost of each against ``none``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

STEPS = 3000
REPEATS = 3
MODES = {"none": (0.0, 0.0), "local": (0.7, 0.0), "viscous": (0.0, 0.3)}  # (local damping, contact damping ratio)


def worker(start: Path, steps: int) -> None:
    """Run under mpirun: time every mode on ``start``, print one JSON line on rank 0."""
    from gsmtools.dem import lammps_env

    lammps_env.preload_mpi()
    from mpi4py import MPI
    from packed_start import shearing_start

    from gsmtools.dem.simulation import Simulation

    comm = MPI.COMM_WORLD
    row = {"ranks": comm.Get_size(), "steps": steps}
    for mode, (local, ratio) in MODES.items():
        state, _, physics = shearing_start(start, local_damping=local, contact_damping_ratio=ratio)
        with Simulation(comm, state, physics, Path(f"/tmp/gsm-damping-bench-{comm.Get_size()}-{mode}")) as sim:
            sim.run(100)  # set-up outside the timing
            best = float("inf")
            for _ in range(REPEATS):
                comm.Barrier()
                t0 = time.perf_counter()
                sim.run(steps)
                best = min(best, time.perf_counter() - t0)
        row[f"{mode}_s"] = best
        row["atoms"] = state.n_atoms
        row["clump_discs"] = int((state.atoms["atom_type"] == 1).sum())
    if comm.Get_rank() == 0:
        print(json.dumps(row))


def measure(start: Path, ranks: int, steps: int) -> dict:
    """One worker run on ``ranks`` ranks through the environment's mpirun: its row, rates added."""
    from gsmtools.dem.lammps_env import mpirun, subprocess_env

    cmd = [str(mpirun()), "-np", str(ranks), sys.executable, __file__, "--worker", "--start", str(start),
           "--steps", str(steps)]
    out = subprocess.run(cmd, env=subprocess_env(), capture_output=True, text=True, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    for mode in MODES:
        row[f"{mode}_atom_steps_per_s"] = row["atoms"] * row["steps"] / row[f"{mode}_s"]
        row[f"{mode}_cost"] = row[f"{mode}_s"] / row["none_s"] - 1.0
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.start, args.steps)
        return
    if not args.start.exists():
        sys.exit(f"{args.start} does not exist: run `snakemake --cores 2` first, or pass --start PACK.h5")
    rows = [measure(args.start, ranks, args.steps) for ranks in (1, 2)]
    lines = ["# Cost of the body-level local damping", "",
             f"Start: `{args.start}` ({rows[0]['atoms']} discs, {rows[0]['clump_discs']} of them in clumps), "
             f"{args.steps} steps, fastest of {REPEATS}, walls at rest, shearing friction. Cost = time / time "
             "without damping - 1.", "",
             "| ranks | none atom-steps/s | local 0.7 atom-steps/s | its cost | viscous 0.3 atom-steps/s | its cost |",
             "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['ranks']} | {r['none_atom_steps_per_s']:.3g} | {r['local_atom_steps_per_s']:.3g} | "
              f"{100 * r['local_cost']:+.1f} % | {r['viscous_atom_steps_per_s']:.3g} | {100 * r['viscous_cost']:+.1f} % |"
              for r in rows]
    lines.append("")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "damping_cost.json").write_text(json.dumps({"start": str(args.start), "rows": rows}, indent=2))
    (args.out / "damping_cost.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
