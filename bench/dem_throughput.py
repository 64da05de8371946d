"""DEM throughput: atom-steps per second, the cost of the lateral servo, and MPI speed-up.

    python bench/dem_throughput.py --start results/runs/SC20B/pack.h5 --out bench/results

Starts from a packed sample (run ``snakemake --cores 2`` first), sets the shearing contact
law, and times, side by side in one run of this script, on 1 and 2 MPI ranks:

* ``plain``: N timesteps in one ``run`` command, walls at rest;
* ``lammps``: the same N steps in one ``run`` with the lateral walls' servo inside LAMMPS
  (``templates/lateral_servo.lmp``: fix controller and its variables, every step);
* ``servo``: the same N steps as shearing runs them: the LAMMPS servo, and between servo
  intervals the driver reading the wall forces, setting the servo's gains and the wall
  velocities, and reading what it records.

Writes ``dem_throughput.json`` and ``.md``: atom-steps/s, the servo overheads (time / plain
time - 1: the whole servo, and the part of it the Python driver adds) and the 2-rank speed-up
of each mode.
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

    from gsmtools.dem.servo import LATERAL_INTEGRAL, lateral_gains
    from gsmtools.dem.simulation import Simulation
    from gsmtools.dem.stages import StageParams, servo_interval_steps

    comm = MPI.COMM_WORLD
    state, _, physics = shearing_start(start, tiles)
    params = StageParams.from_json(start.with_name("shear.json").read_text())
    interval = servo_interval_steps(params)
    v_max = params.axial_strain_rate_per_s * (state.walls[3] - state.walls[2])  # as shearing: twice an axial wall's
    workdir = Path(f"/tmp/gsm-bench-{comm.Get_size()}-{tiles}")

    def timed(action) -> float:
        comm.Barrier()
        t0 = time.perf_counter()
        action()
        return time.perf_counter() - t0

    def set_gains() -> None:
        _, contacts = sim.wall_forces()
        sim.set_lateral_servo(lateral_gains(contacts, sim.lateral_dashpots(), sim.walls(), physics.kn_wall,
                                            physics.timestep, v_max, params.confining_stress_Pa),
                              params.confining_stress_Pa)

    def shearing_loop() -> None:  # what shearing does between two runs: read, set gains, move, run, record
        for _ in range(steps // interval):
            set_gains()
            sim.set_wall_velocities(np.zeros(4))
            sim.run(interval)
            sim.walls(), sim.wall_forces(), sim.max_speed()

    with Simulation(comm, state, physics, workdir) as sim:
        sim.run(interval)  # set-up outside the timing
        plain = timed(lambda: sim.run(steps))
        sim.servo_lateral_walls(LATERAL_INTEGRAL / physics.timestep)
        set_gains()
        sim.run(interval)  # set-up of the servo's fixes outside the timing
        in_lammps = timed(lambda: sim.run(steps))
        servo = timed(shearing_loop)
    if comm.Get_rank() == 0:
        print(json.dumps({"ranks": comm.Get_size(), "atoms": state.n_atoms, "steps": steps,
                          "servo_interval_steps": interval, "plain_s": plain, "lammps_s": in_lammps,
                          "servo_s": servo}))


def measure(start: Path, ranks: int, steps: int, tiles: int = 1) -> dict:
    """One worker run on ``ranks`` ranks through the environment's mpirun: its row, rates added."""
    from gsmtools.dem.lammps_env import mpirun, subprocess_env

    cmd = [str(mpirun()), "-np", str(ranks), sys.executable, __file__, "--worker", "--start", str(start),
           "--steps", str(steps), "--tiles", str(tiles)]
    out = subprocess.run(cmd, env=subprocess_env(), capture_output=True, text=True, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    for mode in ("plain", "lammps", "servo"):
        row[f"{mode}_atom_steps_per_s"] = row["atoms"] * row["steps"] / row[f"{mode}_s"]
    row["servo_overhead"] = row["servo_s"] / row["plain_s"] - 1.0
    row["python_overhead"] = row["servo_s"] / row["lammps_s"] - 1.0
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
             "| ranks | plain atom-steps/s | LAMMPS servo atom-steps/s | shearing loop atom-steps/s "
             "| servo overhead | of it, the Python driver's |", "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['ranks']} | {r['plain_atom_steps_per_s']:.3g} | {r['lammps_atom_steps_per_s']:.3g} | "
              f"{r['servo_atom_steps_per_s']:.3g} | {100 * r['servo_overhead']:.1f} % | "
              f"{100 * r['python_overhead']:.1f} % |" for r in rows]
    lines += ["", f"Servo interval {rows[0]['servo_interval_steps']} steps. 2-rank speed-up: "
              f"{result['speedup_2_ranks_plain']:.2f} (plain), {result['speedup_2_ranks_servo']:.2f} (shearing loop); "
              "targets: overhead < 10 %, speed-up >= 1.7.", ""]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "dem_throughput.json").write_text(json.dumps(result, indent=2))
    (args.out / "dem_throughput.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
