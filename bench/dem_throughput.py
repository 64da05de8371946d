"""DEM throughput: atom-steps per second, the cost of the lateral servo, and MPI speed-up.

    python bench/dem_throughput.py --start results/runs/SC20B/pack.h5 --out bench/results

Starts from a packed sample (run ``snakemake --cores 2`` first), sets the shearing contact
law, and times, side by side in one run of this script, on 1 and 2 MPI ranks:

* ``plain``: N timesteps in one ``run`` command, walls at rest;
* ``lammps``: the same N steps in one ``run`` with the lateral walls' servo inside LAMMPS
  (``templates/lateral_servo.lmp``, every step);
* ``servo``: the same N steps as shearing runs them: the LAMMPS servo, and between servo
  intervals the driver reading the wall forces, setting the servo's gains and the wall
  velocities, and reading what it records.

Each mode twice: with the project's compiled plugin summing the wall forces and running the
servo (``compute gsm/wall/forces``, ``fix gsm/lateral/servo``: what shearing uses when the
plugin builds), and with the laws it replaced, swapped in on the same assembly (``compute
reduce`` for the wall forces, ``fix controller`` for the servo: the fallback without a
compiler, and what shearing ran before). The body damping is the plugin's in both. Times are
wall-clock and, per rank, CPU time of the process (on a machine shared with other jobs the CPU
time is the steadier); each mode and law is timed ``REPEATS`` times, alternating, and the
fastest by CPU time kept.

Writes ``dem_throughput.json`` and ``.md``: atom-steps/s, the servo overheads (time / plain
time - 1: the whole servo, and the part of it the Python driver adds), the fallback-to-plugin
time ratio of each mode, and the 2-rank speed-up.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

STEPS = 6000
REPEATS = 2  # each mode and law timed twice, alternating, the faster kept (CPU time)


def worker(start: Path, steps: int, tiles: int = 1, loop_only: bool = False) -> None:
    """Run under mpirun: time every mode and law on ``start`` (tiled ``tiles`` x ``tiles``; ``loop_only``:
    the shearing loop with the plugin's law alone, as bench/cluster_scaling.py needs), print one
    JSON line on rank 0."""
    import numpy as np

    from gsmtools.dem import lammps_env

    lammps_env.preload_mpi()
    from mpi4py import MPI
    from packed_start import shearing_start

    from gsmtools.dem.deck import fill
    from gsmtools.dem.servo import LATERAL_INTEGRAL, lateral_gains
    from gsmtools.dem.simulation import Simulation
    from gsmtools.dem.stages import StageParams, servo_interval_steps

    comm = MPI.COMM_WORLD
    state, _, physics = shearing_start(start, tiles)
    params = StageParams.from_json(start.with_name("shear.json").read_text())
    interval = servo_interval_steps(params)
    v_max = params.axial_strain_rate_per_s * (state.walls[3] - state.walls[2])  # as shearing: twice an axial wall's
    workdir = Path(f"/tmp/gsm-bench-{comm.Get_size()}-{tiles}")

    def timed(action) -> tuple[float, float]:  # wall-clock and CPU seconds of rank 0
        comm.Barrier()
        t0, c0 = time.perf_counter(), time.process_time()
        action()
        return time.perf_counter() - t0, time.process_time() - c0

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

    refs = {"plugin": "c_walls[1] c_walls[2] c_walls[3] c_walls[4]",
            "fallback": "c_fxlo[1] c_fxhi[1] c_fylo[1] c_fyhi[1]"}
    every = max(1, physics.servo_steps // 10)  # as Simulation defines wallmean

    def wall_sums(impl: str) -> None:  # wall forces' interval mean from the plugin's compute or the reductions
        sim.commands(f"unfix wallmean\nfix wallmean all ave/time {every} {physics.servo_steps // every} "
                     f"{physics.servo_steps} {refs[impl]}")
        sim.run(interval)  # set-up and one full mean outside the timing

    def servo_law(impl: str) -> None:  # swap the servo's law in place (its variables stay)
        if impl == "fallback":
            sim.commands("unfix servo\n" + fill("lateral_servo_law.lmp", {"integral_rate": rate}))
        else:
            sim.commands("\n".join(f"unfix {f}" for f in ("sum_xlo", "sum_xhi", "servo_xlo", "servo_xhi"))
                         + "\n" + fill("lateral_servo_law_plugin.lmp", {"integral_rate": rate}))

    def keep(times: dict, key: str, measured: tuple[float, float]) -> None:  # the fastest of the repeats
        times[key] = min(times.get(key, measured), measured, key=lambda t: t[1])

    rate = LATERAL_INTEGRAL / physics.timestep
    times = {}
    with Simulation(comm, state, physics, workdir) as sim:
        if not sim.uses_plugin:
            raise SystemExit("the gsmtools LAMMPS plugin did not build (see the log): nothing to compare")
        sim.commands(fill("wall_forces.lmp", {}))  # the reductions, beside the plugin's compute
        laws = ("plugin",) if loop_only else ("plugin", "fallback")
        for _ in range(0 if loop_only else REPEATS):
            for impl in laws:
                wall_sums(impl)
                keep(times, f"plain_{impl}", timed(lambda: sim.run(steps)))
        sim.servo_lateral_walls(rate)  # the plugin's law
        set_gains()
        law = "plugin"
        for _ in range(REPEATS):
            for impl in laws:
                if impl != law:
                    servo_law(impl)
                    law = impl
                wall_sums(impl)
                if not loop_only:
                    keep(times, f"lammps_{impl}", timed(lambda: sim.run(steps)))
                keep(times, f"servo_{impl}", timed(shearing_loop))
        if loop_only:  # one more run with LAMMPS's timer breakdown (the loop's runs skip it), for the Comm share
            sim.commands(f"log {workdir / 'timing.log'}")
            sim.lmp.command(f"run {steps} pre no post yes")
    if comm.Get_rank() == 0:
        row = {"ranks": comm.Get_size(), "atoms": state.n_atoms, "steps": steps, "servo_interval_steps": interval}
        if loop_only:
            row.update(timer_shares((workdir / "timing.log").read_text()))
        for key, (wall, cpu) in times.items():
            mode, impl = key.split("_")
            suffix = "" if impl == "plugin" else "_fallback"
            row[f"{mode}{suffix}_s"], row[f"{mode}{suffix}_cpu_s"] = wall, cpu
        print(json.dumps(row))


MODES = ("plain", "lammps", "servo")


def timer_shares(log: str) -> dict:
    """Shares of LAMMPS's loop time spent in communication and in the fixes, summed over every run of a
    LAMMPS log that printed its timer breakdown (``post yes``): ``comm_share`` = the Comm section's
    time averaged over the ranks / the loop time (halo exchange, and the wait for the slowest rank);
    ``modify_share`` the same of Modify."""
    loop = comm_t = modify_t = 0.0
    for line in log.splitlines():
        if line.startswith("Loop time of "):
            loop += float(line.split()[3])
        elif "|" in line and line.split("|")[0].strip() in ("Comm", "Modify"):
            avg = float(line.split("|")[2])
            if line.startswith("Comm"):
                comm_t += avg
            else:
                modify_t += avg
    if loop <= 0.0:
        raise ValueError("no run's timing breakdown in the LAMMPS log")
    return {"comm_share": comm_t / loop, "modify_share": modify_t / loop, "loop_s": loop}


def measure(start: Path, ranks: int, steps: int, tiles: int = 1, loop_only: bool = False) -> dict:
    """One worker run on ``ranks`` ranks through the environment's mpirun: its row, rates added
    (``loop_only``: the shearing loop's with the plugin, alone)."""
    from packed_start import worker_row

    row = worker_row(__file__, ranks, ["--start", str(start), "--steps", str(steps), "--tiles", str(tiles)]
                     + (["--loop-only"] if loop_only else []))
    if loop_only:
        row["servo_atom_steps_per_s"] = row["atoms"] * row["steps"] / row["servo_s"]
        return row
    for mode in MODES:
        for suffix in ("", "_fallback"):
            row[f"{mode}{suffix}_atom_steps_per_s"] = row["atoms"] * row["steps"] / row[f"{mode}{suffix}_s"]
        row[f"{mode}_fallback_over_plugin_cpu"] = row[f"{mode}_fallback_cpu_s"] / row[f"{mode}_cpu_s"]
    for suffix in ("", "_fallback"):
        row[f"servo_overhead{suffix}"] = row[f"servo{suffix}_cpu_s"] / row[f"plain{suffix}_cpu_s"] - 1.0
        row[f"python_overhead{suffix}"] = row[f"servo{suffix}_cpu_s"] / row[f"lammps{suffix}_cpu_s"] - 1.0
    return row


def markdown(result: dict) -> str:
    rows = result["rows"]
    lines = ["# DEM throughput", "", f"Start: `{result['start']}` ({rows[0]['atoms']} discs), "
             f"{rows[0]['steps']} steps per mode.", "",
             "plugin: wall forces by `compute gsm/wall/forces`, servo by `fix gsm/lateral/servo` (the compiled "
             "plugin; what shearing runs); fallback: `compute reduce` and `fix controller` (without a compiler, and "
             "before). Rates from wall-clock time; overheads and ratios from CPU time (rank 0).", "",
             "| ranks | law | plain atom-steps/s | LAMMPS servo atom-steps/s | shearing loop atom-steps/s "
             "| servo overhead | of it, the Python driver's |", "|---:|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        for law, suffix in (("plugin", ""), ("fallback", "_fallback")):
            rates = " | ".join(f"{r[f'{mode}{suffix}_atom_steps_per_s']:.3g}" for mode in MODES)
            lines.append(f"| {r['ranks']} | {law} | {rates} | {100 * r[f'servo_overhead{suffix}']:.1f} % "
                         f"| {100 * r[f'python_overhead{suffix}']:.1f} % |")
    lines += ["", "CPU time of the fallback over the plugin, per mode (the same assembly, side by side):", "",
              "| ranks | plain | LAMMPS servo | shearing loop |", "|---:|---:|---:|---:|"]
    lines += ["| {} | {} |".format(r["ranks"], " | ".join(f"{r[f'{mode}_fallback_over_plugin_cpu']:.2f}"
                                                        for mode in MODES)) for r in rows]
    lines += ["", f"Servo interval {rows[0]['servo_interval_steps']} steps. Targets: servo overhead < 10 %"]
    if "speedup_2_ranks_servo" in result:
        lines[-1] += (f", 2-rank speed-up >= 1.7: {result['speedup_2_ranks_plain']:.2f} (plain), "
                      f"{result['speedup_2_ranks_servo']:.2f} (shearing loop), wall-clock")
    lines[-1] += "."
    if result.get("note"):
        lines += ["", result["note"]]
    return "\n".join(lines + [""])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--note", default="", help="a line for the Markdown (e.g. what else ran on the machine)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--tiles", type=int, default=1, help=argparse.SUPPRESS)  # bench/cluster_scaling.py
    parser.add_argument("--loop-only", action="store_true", help=argparse.SUPPRESS)  # bench/cluster_scaling.py
    args = parser.parse_args()
    if args.worker:
        worker(args.start, args.steps, args.tiles, args.loop_only)
        return
    if not args.start.exists():
        sys.exit(f"{args.start} does not exist: run `snakemake --cores 2` first, or pass --start PACK.h5")
    rows = [measure(args.start, ranks, args.steps) for ranks in args.ranks]
    result = {"start": str(args.start), "note": args.note, "rows": rows}
    if [r["ranks"] for r in rows[:2]] == [1, 2]:
        result["speedup_2_ranks_plain"] = rows[0]["plain_s"] / rows[1]["plain_s"]
        result["speedup_2_ranks_servo"] = rows[0]["servo_s"] / rows[1]["servo_s"]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "dem_throughput.json").write_text(json.dumps(result, indent=2))
    text = markdown(result)
    (args.out / "dem_throughput.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
