"""Shearing throughput at 1 and 2 ranks and growing sample sizes, and the paper-scale plan from it.

    python bench/cluster_scaling.py --start results/runs/SC20B/pack.h5 --config config/paper.yaml --out bench/results

Tiles a packed sample k x k (``packed_start.tiled``: k^2 times the discs at the same density)
for each ``--tiles`` k and times the shearing loop (the plugin's servo, the driver between
servo intervals: ``dem_throughput.measure``, the worker of bench/dem_throughput.py) on 1 and 2
MPI ranks, wall-clock, the faster of two repeats. The start should be a sample of the preset
planned: ``config/paper.yaml`` packed in the demo box (its clumps, sand clumps included, and
timestep; the demo box so that it packs here in minutes).

The model (``paper_plan``), per shearing step of N discs on P ranks:

    T(P) = k(N / P) N / P + a m(P) + b sqrt(N) h(P)

* ``k(n)``: seconds per disc-step of the computation (loop time less LAMMPS's Comm section) on one
  rank holding n discs, measured at each size and interpolated in log n: a rank's share of a
  bigger sample runs faster per disc when it fits the caches better, which is why two ranks
  here can beat twice one;
* the communication time per step on 2 ranks (LAMMPS's timer breakdown, Comm: halo exchange and
  the wait for the slower rank), fitted over the sizes as ``a + b sqrt(N)``: ``a`` whatever the
  size (message latency), ``b sqrt(N)`` growing with the halo, the interface between the two
  halves of the 1:2 box (two squares of side sqrt(A / 2): proportional to sqrt(N) at the same
  density);
* on P >= 8 ranks each interior rank holds a square of side sqrt(A / P) with halo on all four
  sides: ``h(P) = 4 sqrt(2 / P)`` times the 2-rank interface, an upper bound for ranks along the
  walls; and the messages per step grow from 2 neighbour swaps and 1 reduction stage at P = 2
  to 4 swaps and log2 P stages: ``m(P) = (4 + log2 P) / 3``.

Measured on this machine's two cores through shared memory: a cluster node's cores (16-64 a node)
talk the same way, so it stands for one node; across nodes ``a`` and ``b`` would be the network's.
The plan gives wall and core hours of one paper-scale sample (``--paper-atoms`` discs; by default
the start's disc density times the paper box's area) for shearing to ``dem.final_axial_strain``
at the preset's ``dem.axial_strain_rate_per_s`` with the start's shearing timestep, and packing,
estimated as the start's packing steps times the ratio of box widths (a packing front must cross
the wider box) at the same cost per step.

Writes ``cluster_scaling.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
from dem_throughput import measure
from packed_start import shearing_start

from gsmtools.config import load_config
from gsmtools.dem.timestep import inertial_number

STEPS = 2000
RANKS_PLANNED = (1, 8, 16, 32, 64)


def compute_cost(rows: list[dict]) -> Callable[[float], float]:
    """k(n): seconds per disc-step on one rank holding n discs, from the 1-rank rows, linear in log n
    between the sizes measured and constant beyond them (a smaller share of a sample runs faster
    per disc, as its neighbour lists fit the caches better)."""
    one = sorted((r["atoms"], r["servo_s"] * (1.0 - r["comm_share"]) / (r["steps"] * r["atoms"]))
                 for r in rows if r["ranks"] == 1)
    logs, ks = np.log([n for n, _ in one]), np.array([k for _, k in one])
    return lambda n: float(np.interp(math.log(n), logs, ks))


def overhead_fit(rows: list[dict]) -> tuple[float, float]:
    """(a, b) of the communication time per step on 2 ranks, c(N) = comm share x T_2 = a + b sqrt(N)
    (LAMMPS's Comm section: halo exchange and the wait for the slower rank), least squares over the
    sizes, neither negative (one size: b alone)."""
    two = sorted((r["atoms"], r["comm_share"] * r["servo_s"] / r["steps"]) for r in rows if r["ranks"] == 2)
    root = np.sqrt([n for n, _ in two])
    c = np.array([t for _, t in two])
    if len(two) >= 2:
        a, b = np.linalg.lstsq(np.column_stack([np.ones_like(root), root]), c, rcond=None)[0]
        if a >= 0 and b >= 0:
            return float(a), float(b)
        if a < 0:
            return 0.0, max(0.0, float(c @ root / (root @ root)))
        return max(0.0, float(c.mean())), 0.0
    return 0.0, max(0.0, float(c[0] / root[0]))


def step_time(k: Callable[[float], float], a: float, b: float, atoms: float, ranks: int) -> float:
    """Seconds per shearing step of ``atoms`` discs on ``ranks`` ranks (the module docstring's T(P))."""
    share = atoms / ranks
    if ranks == 1:
        return k(share) * share
    if ranks == 2:  # what a and b were fitted to
        halo, messages = 1.0, 1.0
    else:
        halo, messages = 4.0 * math.sqrt(2.0 / ranks), (4.0 + math.log2(ranks)) / 3.0
    return k(share) * share + a * messages + b * math.sqrt(atoms) * halo


def paper_plan(rows: list[dict], cfg: dict, timestep: float, paper_atoms: float, pack_steps: float,
               width_ratio: float) -> dict:
    """Hours of a paper-scale packing and shearing on each of ``RANKS_PLANNED`` ranks, from the model."""
    largest = max(r["atoms"] for r in rows)
    one = next(r for r in rows if r["atoms"] == largest and r["ranks"] == 1)
    two = next(r for r in rows if r["atoms"] == largest and r["ranks"] == 2)
    k = compute_cost(rows)
    a, b = overhead_fit(rows)
    dem = cfg["dem"]
    shear_steps = dem["final_axial_strain"] / (dem["axial_strain_rate_per_s"] * timestep)
    pack_steps_paper = pack_steps * width_ratio
    serial = step_time(k, a, b, paper_atoms, 1)
    plan = []
    for n in RANKS_PLANNED:
        t = step_time(k, a, b, paper_atoms, n)
        plan.append({"ranks": n, "atoms_per_rank": paper_atoms / n, "efficiency": serial / (n * t),
                     "comm_share": 1.0 - k(paper_atoms / n) * paper_atoms / n / t,
                     "shear_h": shear_steps * t / 3600, "pack_h": pack_steps_paper * t / 3600,
                     "core_h": n * (shear_steps + pack_steps_paper) * t / 3600})
    return {"k_s_per_atom_step": {str(r["atoms"]): k(r["atoms"]) for r in rows if r["ranks"] == 1},
            "overhead_a_s": a, "overhead_b_s": b, "largest_atoms": largest,
            "efficiency_2_ranks": one["servo_s"] / (2 * two["servo_s"]) * two["steps"] / one["steps"],
            "comm_share_2_ranks": two["comm_share"],
            "paper_atoms": paper_atoms, "timestep_s": timestep, "shear_steps": shear_steps,
            "pack_steps_start": pack_steps, "pack_steps_paper": pack_steps_paper,
            "inertial_number": inertial_number(dem["axial_strain_rate_per_s"], dem["coarse_size_m"],
                                               dem["density_kg_m3"], dem["confining_stress_Pa"]),
            "ranks": plan}


def markdown(result: dict) -> str:
    p = result["plan"]
    lines = ["# Shearing throughput and the paper-scale plan", "",
             f"Start: `{result['start']}` ({result['config']}, packed in the demo box) tiled k x k; {result['steps']} "
             f"shearing-loop steps per run, the faster of two; load average {result['load_average']:.2f} on "
             f"{result['cpus']} CPUs while measuring. Commit {result['provenance']['commit'][:10]}.", "",
             "| tiles | discs | ranks | atom-steps/s (shearing loop) | parallel efficiency |",
             "|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        base = next(o for o in result["rows"] if o["atoms"] == r["atoms"] and o["ranks"] == 1)
        lines.append(f"| {r['tiles']} | {r['atoms']} | {r['ranks']} | {r['servo_atom_steps_per_s']:.3g} | "
                     f"{base['servo_s'] / r['servo_s'] / r['ranks']:.2f} |")
    ks = ", ".join(f"{float(v):.3g} s at {n}" for n, v in p["k_s_per_atom_step"].items())
    lines += ["", "Model (bench/cluster_scaling.py): T(P) = k(N / P) N / P + a m(P) + b sqrt(N) h(P) seconds a step; "
              f"k(n), the computation per disc-step on one rank holding n discs: {ks} discs; the communication "
              f"time on 2 ranks (LAMMPS's Comm section, {100 * p['comm_share_2_ranks']:.1f} % of the loop at "
              f"{p['largest_atoms']} discs) fitted as a + b sqrt(N): a = {p['overhead_a_s']:.3g} s, "
              f"b = {p['overhead_b_s']:.3g} s; h(P) = 4 sqrt(2 / P) (halo on four sides of a square sub-domain), "
              f"m(P) = (4 + log2 P) / 3 (message stages). Measured 2-rank efficiency at the largest size: "
              f"{p['efficiency_2_ranks']:.2f} (above 1 where half a sample fits the caches better than the whole).",
              "",
              f"Paper scale: {p['paper_atoms']:.3g} discs (the start's density in the 0.6 m x 1.2 m box), timestep "
              f"{p['timestep_s']:.3g} s; shearing {p['shear_steps']:.3g} steps (to {result['final_axial_strain']:.0%} "
              f"at {result['rate']:g} /s, I = {p['inertial_number']:.2g}); packing ~{p['pack_steps_paper']:.3g} steps "
              f"(the start's {p['pack_steps_start']:.3g} times the box-width ratio, an estimate).", "",
              "| ranks | discs per rank | efficiency | communication | packing, h | shearing, h | core-hours |",
              "|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['ranks']} | {r['atoms_per_rank']:.3g} | {r['efficiency']:.2f} | {100 * r['comm_share']:.1f} % "
              f"| {r['pack_h']:.1f} | {r['shear_h']:.1f} | {r['core_h']:.0f} |" for r in p["ranks"]]
    return "\n".join(lines) + "\n"


def main() -> None:
    from bench_io import provenance

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--start", type=Path, default=Path("results/runs/SC20B/pack.h5"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--config", type=Path, default=Path("config/paper.yaml"))
    parser.add_argument("--tiles", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--paper-atoms", type=float, help="discs of a paper-scale sample (default: the start's "
                        "disc count times the paper box's area over the start's)")
    parser.add_argument("--pack-steps", type=float, help="steps the start's packing took (default: its own record)")
    args = parser.parse_args()
    if not args.start.exists():
        raise SystemExit(f"{args.start} does not exist: pack a sample of {args.config} first (see the docstring), "
                         "or pass --start PACK.h5")
    cfg = load_config(args.config)
    with h5py.File(args.start) as f:
        pack_steps = args.pack_steps or json.loads(f.attrs["summary"])["steps"]
    state, _, physics = shearing_start(args.start)
    paper = cfg["dem"]["boxes"]["paper"]
    xlo, xhi, ylo, yhi = state.walls  # the packed start's box
    paper_atoms = args.paper_atoms or state.n_atoms * paper["width_m"] * paper["height_m"] / ((xhi - xlo) * (yhi - ylo))
    rows = []
    for tiles in args.tiles:
        for ranks in (1, 2):
            row = measure(args.start, ranks, args.steps, tiles, loop_only=True)
            row["tiles"] = tiles
            rows.append(row)
            print(json.dumps(row), flush=True)
    result = {"start": str(args.start), "config": str(args.config), "steps": args.steps, "rows": rows,
              "cpus": os.cpu_count(), "load_average": os.getloadavg()[0], "provenance": provenance(cfg),
              "final_axial_strain": cfg["dem"]["final_axial_strain"], "rate": cfg["dem"]["axial_strain_rate_per_s"],
              "plan": paper_plan(rows, cfg, physics.timestep, paper_atoms, pack_steps, paper["width_m"] / (xhi - xlo))}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "cluster_scaling.json").write_text(json.dumps(result, indent=2))
    (args.out / "cluster_scaling.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
