"""Shearing throughput at 1 and 2 ranks and growing sample sizes, and the paper-scale plan from it.

    python bench/cluster_scaling.py --start results/runs/SC20B/pack.h5 --out bench/results

Tiles a packed sample k x k (``packed_start.tiled``: k^2 times the discs at the same density)
for each ``--tiles`` k and times shearing steps with the servo loop of the stages on 1 and 2
MPI ranks (``dem_throughput.measure``: the same worker as bench/dem_throughput.py). From the
largest size measured it estimates the wall time of one paper-scale sample (``--paper-atoms``
discs; by default the start's disc count times the paper box's area over the start's) on N
ranks:

    time(N) = steps * atoms / (rate_1 * N * efficiency(N)),

with rate_1 the 1-rank servo throughput at the largest size and the parallel efficiency
bracketed by ``EFFICIENCIES`` (the 2-rank efficiency measured on this shared 2-core machine is
reported, not extrapolated).
Steps: shearing to ``dem.final_axial_strain`` at ``dem.axial_strain_rate_per_s`` with the
shearing timestep of the start; packing, the steps the start's packing took (``--pack-steps``)
times the ratio of box widths (a packing front must cross the wider box), stated as an estimate.

Writes ``cluster_scaling.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import h5py
import yaml
from dem_throughput import measure
from packed_start import shearing_start

STEPS = 3000
RANKS_PLANNED = (8, 16, 32, 64)
EFFICIENCIES = (0.5, 0.9)  # parallel efficiencies assumed for N ranks (2 cores here cannot measure beyond 2)


def paper_plan(rows: list[dict], cfg: dict, timestep: float, paper_atoms: float, pack_steps: float,
               width_ratio: float) -> dict:
    """Estimated hours of a paper-scale packing and shearing on each of ``RANKS_PLANNED`` ranks,
    at each parallel efficiency of ``EFFICIENCIES``."""
    largest = max(r["atoms"] for r in rows)
    one = next(r for r in rows if r["atoms"] == largest and r["ranks"] == 1)
    two = next(r for r in rows if r["atoms"] == largest and r["ranks"] == 2)
    rate_1 = one["servo_atom_steps_per_s"]
    dem = cfg["dem"]
    shear_steps = dem["final_axial_strain"] / (dem["axial_strain_rate_per_s"] * timestep)
    pack_steps_paper = pack_steps * width_ratio
    plan = [{"ranks": n, "atoms_per_rank": paper_atoms / n, "efficiency": e,
             "shear_h": shear_steps * paper_atoms / (rate_1 * n * e) / 3600,
             "pack_h": pack_steps_paper * paper_atoms / (rate_1 * n * e) / 3600}
            for n in RANKS_PLANNED for e in EFFICIENCIES]
    return {"rate_1_rank": rate_1, "efficiency_2_ranks": two["servo_atom_steps_per_s"] / (2 * rate_1),
            "largest_atoms": largest, "paper_atoms": paper_atoms, "timestep_s": timestep, "shear_steps": shear_steps,
            "pack_steps_demo": pack_steps, "pack_steps_paper": pack_steps_paper, "ranks": plan}


def markdown(result: dict) -> str:
    p = result["plan"]
    lines = ["# Shearing throughput and the paper-scale plan", "",
             f"Start: `{result['start']}` tiled k x k; {result['steps']} servo-loop steps per run; "
             f"load average {result['load_average']:.2f} on {result['cpus']} CPUs while measuring.", "",
             "| tiles | discs | ranks | atom-steps/s (servo loop) | parallel efficiency |",
             "|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        base = next(o for o in result["rows"] if o["atoms"] == r["atoms"] and o["ranks"] == 1)
        lines.append(f"| {r['tiles']} | {r['atoms']} | {r['ranks']} | {r['servo_atom_steps_per_s']:.3g} | "
                     f"{base['servo_s'] / r['servo_s'] / r['ranks']:.2f} |")
    lines += ["", f"Paper scale: {p['paper_atoms']:.3g} discs, timestep {p['timestep_s']:.3g} s; shearing "
              f"{p['shear_steps']:.3g} steps (to {result['final_axial_strain']:.0%} at {result['rate']:g} /s); packing "
              f"~{p['pack_steps_paper']:.3g} steps (the start's {p['pack_steps_demo']:.3g} times the box-width ratio, "
              "an estimate).", "",
              f"Cost from the 1-rank rate at the largest size ({p['largest_atoms']} discs, "
              f"{p['rate_1_rank']:.3g} atom-steps/s) at parallel efficiencies "
              f"{' and '.join(f'{e:g}' for e in EFFICIENCIES)} (assumed: the 2-rank efficiency measured here, "
              f"{p['efficiency_2_ranks']:.2f}, is that of two ranks on two shared, busy cores).", "",
              "| ranks | discs per rank | efficiency | packing, h | shearing, h |", "|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['ranks']} | {r['atoms_per_rank']:.3g} | {r['efficiency']:g} | {r['pack_h']:.1f} | "
              f"{r['shear_h']:.1f} |" for r in p["ranks"]]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--config", type=Path, default=Path("config/paper.yaml"))
    parser.add_argument("--tiles", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--paper-atoms", type=float, help="discs of a paper-scale sample (default: the start's "
                        "disc count times the paper box's area over the start's)")
    parser.add_argument("--pack-steps", type=float, help="steps the demo packing took (default: the start's)")
    args = parser.parse_args()
    if not args.start.exists():
        raise SystemExit(f"{args.start} does not exist: run `snakemake --cores 2` first, or pass --start PACK.h5")
    cfg = yaml.safe_load(args.config.read_text())
    with h5py.File(args.start) as f:
        pack_steps = args.pack_steps or json.loads(f.attrs["summary"])["steps"]
    state, _, physics = shearing_start(args.start)
    paper = cfg["dem"]["boxes"]["paper"]
    xlo, xhi, ylo, yhi = state.walls  # the packed start's box
    paper_atoms = args.paper_atoms or state.n_atoms * paper["width_m"] * paper["height_m"] / ((xhi - xlo) * (yhi - ylo))
    rows = []
    for tiles in args.tiles:
        for ranks in (1, 2):
            row = measure(args.start, ranks, args.steps, tiles)
            row["tiles"] = tiles
            rows.append(row)
            print(json.dumps(row), flush=True)
    result = {"start": str(args.start), "steps": args.steps, "rows": rows, "cpus": os.cpu_count(),
              "load_average": os.getloadavg()[0], "final_axial_strain": cfg["dem"]["final_axial_strain"],
              "rate": cfg["dem"]["axial_strain_rate_per_s"],
              "plan": paper_plan(rows, cfg, physics.timestep, paper_atoms, pack_steps, paper["width_m"] / (xhi - xlo))}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "cluster_scaling.json").write_text(json.dumps(result, indent=2))
    (args.out / "cluster_scaling.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
