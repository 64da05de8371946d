"""Pair style for Table 2's linear contact law: gran/hooke/history against granular hooke.

    python bench/pair_style.py --start results/runs/SC20B/pack.h5 --out bench/results

Both model the same law (linear normal stiffness kn, tangential kt = kn / 1.25, Coulomb
friction 0.5, no dashpots: the default deck `pair_elastic.lmp`); timed side by side on one core from the
same packed sample. Writes ``pair_style.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

STEPS = 6000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--steps", type=int, default=STEPS)
    args = parser.parse_args()
    if not args.start.exists():
        sys.exit(f"{args.start} does not exist: run `snakemake --cores 2` first, or pass --start PACK.h5")
    from gsmtools.dem import lammps_env

    lammps_env.preload_mpi()
    from mpi4py import MPI
    from packed_start import FRICTION, shearing_start

    from gsmtools.dem.deck import number
    from gsmtools.dem.simulation import Simulation
    from gsmtools.dem.stages import SERVO_INTERVAL_STEPS

    state, params, physics = shearing_start(args.start)
    kn, ratio = params["kn_particle_N_m"], params["kn_ks_ratio"]
    granular = (f"pair_style granular\npair_coeff * * hooke {number(kn)} 0.0 tangential linear_history "
                f"{number(kn / ratio)} 0.0 {number(FRICTION)} damping mass_velocity")  # no dashpots, as the deck
    times = {}
    for style in ("gran/hooke/history", "granular"):
        with Simulation(MPI.COMM_SELF, state, physics, Path("/tmp/gsm-bench-pair")) as sim:
            if style == "granular":
                sim.commands(granular)
            sim.run(SERVO_INTERVAL_STEPS)
            t0 = time.perf_counter()
            sim.run(args.steps)
            times[style] = time.perf_counter() - t0
    rate = {k: state.n_atoms * args.steps / v for k, v in times.items()}
    result = {"start": str(args.start), "atoms": state.n_atoms, "steps": args.steps, "seconds": times,
              "atom_steps_per_s": rate, "granular_over_hooke_time": times["granular"] / times["gran/hooke/history"]}
    lines = ["# Pair style (one core)", "", f"{state.n_atoms} discs from `{args.start}`, {args.steps} steps.", "",
             "| pair style | s | atom-steps/s |", "|---|---:|---:|"]
    lines += [f"| {k} | {times[k]:.2f} | {rate[k]:.3g} |" for k in times]
    lines += ["", f"granular takes {result['granular_over_hooke_time']:.2f}x the time of gran/hooke/history; "
              "the elastic deck (no dashpots, the default) uses gran/hooke/history; "
              "the viscous option needs granular (one damping ratio per pair).", ""]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "pair_style.json").write_text(json.dumps(result, indent=2))
    (args.out / "pair_style.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
