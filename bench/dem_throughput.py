"""DEM throughput: atom-steps per second, the cost of the Python servo loop, and MPI speed-up.

    python bench/dem_throughput.py --start results/runs/SC20B/pack.h5 --out bench/results

Starts from a packed sample (run ``snakemake --cores 2`` first), sets the shearing contact
law, and times, side by side in one run of this script, on 1 and 2 MPI ranks:

* ``plain``: N timesteps in one ``run`` command;
* ``servo``: the same N steps as the stages run them, in servo intervals with the wall
  forces read and the wall velocities set between intervals.

Writes ``dem_throughput.json`` and ``.md``: atom-steps/s, the servo overhead
(servo time / plain time - 1) and the 2-rank speed-up of each mode.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

STEPS = 6000


def worker(start: Path, steps: int, tiles: int = 1) -> None:
    """Run under mpirun: time both modes on ``start`` (tiled ``tiles`` x ``tiles``), print one JSON line on rank 0."""
    import numpy as np

    from gsmtools.dem import lammps_env

    lammps_env.preload_mpi()
    from mpi4py import MPI
    from packed_start import shearing_start

    from gsmtools.dem.simulation import Simulation
    from gsmtools.dem.stages import StageParams, servo_interval_steps

    comm = MPI.COMM_WORLD
    state, _, physics = shearing_start(start, tiles)
    interval = servo_interval_steps(StageParams.from_json(start.with_name("shear.json").read_text()))
    workdir = Path(f"/tmp/gsm-bench-{comm.Get_size()}-{tiles}")
    with Simulation(comm, state, physics, workdir) as sim:
        sim.run(interval)  # set-up outside the timing
        comm.Barrier()
        t0 = time.perf_counter()
        sim.run(steps)
        plain = time.perf_counter() - t0
        comm.Barrier()
        t0 = time.perf_counter()
        for _ in range(steps // interval):  # what shearing does between two runs: read, move, run, record
            forces, contacts = sim.wall_forces()
            sim.set_wall_velocities(np.zeros(4))
            sim.run(interval)
            sim.walls(), sim.wall_forces(), sim.max_speed()
        servo = time.perf_counter() - t0
    if comm.Get_rank() == 0:
        print(json.dumps({"ranks": comm.Get_size(), "atoms": state.n_atoms, "steps": steps,
                          "servo_interval_steps": interval, "plain_s": plain, "servo_s": servo}))


def measure(start: Path, ranks: int, steps: int, tiles: int = 1) -> dict:
    """One worker run on ``ranks`` ranks through the environment's mpirun: its row, rates added."""
    from gsmtools.dem.lammps_env import mpirun, subprocess_env

    cmd = [str(mpirun()), "-np", str(ranks), sys.executable, __file__, "--worker", "--start", str(start),
           "--steps", str(steps), "--tiles", str(tiles)]
    out = subprocess.run(cmd, env=subprocess_env(), capture_output=True, text=True, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row["plain_atom_steps_per_s"] = row["atoms"] * row["steps"] / row["plain_s"]
    row["servo_atom_steps_per_s"] = row["atoms"] * row["steps"] / row["servo_s"]
    row["servo_overhead"] = row["servo_s"] / row["plain_s"] - 1.0
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--tiles", type=int, default=1, help=argparse.SUPPRESS)  # bench/cluster_scaling.py
    args = parser.parse_args()
    if args.worker:
        worker(args.start, args.steps, args.tiles)
        return
    if not args.start.exists():
        sys.exit(f"{args.start} does not exist: run `snakemake --cores 2` first, or pass --start PACK.h5")
    rows = [measure(args.start, ranks, args.steps) for ranks in (1, 2)]
    result = {"start": str(args.start), "rows": rows,
              "speedup_2_ranks_plain": rows[0]["plain_s"] / rows[1]["plain_s"],
              "speedup_2_ranks_servo": rows[0]["servo_s"] / rows[1]["servo_s"]}
    lines = ["# DEM throughput", "", f"Start: `{args.start}` ({rows[0]['atoms']} discs), {args.steps} steps.", "",
             "| ranks | plain atom-steps/s | servo atom-steps/s | servo overhead |", "|---:|---:|---:|---:|"]
    lines += [f"| {r['ranks']} | {r['plain_atom_steps_per_s']:.3g} | {r['servo_atom_steps_per_s']:.3g} | "
              f"{100 * r['servo_overhead']:.1f} % |" for r in rows]
    lines += ["", f"2-rank speed-up: {result['speedup_2_ranks_plain']:.2f} (plain), "
              f"{result['speedup_2_ranks_servo']:.2f} (servo loop); targets: overhead < 10 %, speed-up >= 1.7.", ""]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "dem_throughput.json").write_text(json.dumps(result, indent=2))
    (args.out / "dem_throughput.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
