"""What the clump tolerance costs in degrees: phi_p, phi_c, eps_v and Z against shape tolerance.

    python bench/clump_mechanics.py --config config/config.yaml --libraries results/library \
        --samples SC0B SC0C SC20C --out bench/results

For each tolerance set of ``TOLERANCE_SETS`` (from "all discs", every body one disc of its
area, to tighter than the demo), the clump templates of every material are made from the
libraries (the clumps rule's code), and each sample of ``--samples`` is generated, packed,
sheared and analysed with the study's own code and knobs (``--config``: run it with the
quasi-static settings of the study, since a rate that is not quasi-static moves phi_p and
phi_c by more than the shapes do; ``bench/loading_rate.md``). One rank, one core, side by
side in this run. Per row: the sample's bodies and discs, phi_p and phi_c (deg, contact
stress), the volumetric strain at the end, Z at the critical state, and the core-seconds
of packing plus shearing. Writes ``clump_mechanics.json`` and ``.md``, each figure also as
its change against the demo's tolerance set.

``--replicates 2`` adds a second packing of the ``--replicate-sets`` (default: the demo's)
from the seed of the study's replicate 2: the scatter between packings that a tolerance's
effect must exceed to be one. ``--collect`` runs nothing and tables the rows already done.

Resumable (``bench/variant_runs.py``): each finished row is kept as ``row.json`` in its run
folder under ``--work`` (default ``/tmp/gsm-clump-mechanics``), and a stage killed midway
resumes from its checkpoint, so a rerun after an interruption computes only what is missing.
Each row also keeps the run's quasi-static verdict (:mod:`gsmtools.analysis.quasistatic`).

``--quick`` shrinks the box to 0.06 m x 0.12 m and shears to 3 % only: a check that the
script runs, not a measurement.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import json
import logging
import tempfile
from pathlib import Path

from gsmtools.config import load_config
from gsmtools.dem import lammps_env

from bench_io import provenance, save
from variant_runs import SAND_ONLY_SETS, TOLERANCE_SETS, clumps_config, run_variant, shrink_to_quick

SUMMARY = (("phi_p_deg", "phi_p"), ("phi_c_deg", "phi_c"), ("eps_v_end", "eps_v end"), ("Z_cs", "Z_cs"))


def plan(cfg: dict, samples: list[str], sets: list[str], replicates: int, replicate_sets: list[str]) -> list[tuple]:
    """(set, sample, replicate, run folder name) of every run: replicates > 1 for ``replicate_sets`` only."""
    out = []
    for name in sets:
        for sample in samples:
            if name in SAND_ONLY_SETS and cfg["samples"][sample]["sand_content_percent"] == 0:
                continue
            for k in range(1, (replicates if name in replicate_sets else 1) + 1):
                folder = name.replace(" + ", "_plus_").replace(" ", "_")
                out.append((name, sample, k, f"{folder}/{sample}" + (f"-r{k}" if k > 1 else "")))
    return out


def run(cfg: dict, libraries: Path, runs: list[tuple], work: Path, collect: bool) -> dict:
    """Every run of ``runs`` (:func:`plan`); with ``collect`` only those already done, the others listed as missing."""
    from mpi4py import MPI

    rows, missing = [], []
    for name, sample, k, folder in runs:
        if collect and not (work / folder / "row.json").exists():
            missing.append(f"{sample} {name}" + (f" replicate {k}" if k > 1 else ""))
            continue
        variant = {**cfg, "clumps": clumps_config(cfg, TOLERANCE_SETS[name])}
        row = {**run_variant(MPI.COMM_WORLD, variant, libraries, sample, work / folder, work, k), "tolerance": name,
               "replicate": k}
        rows.append(row)
        print(json.dumps(row), flush=True)
    for row in rows:
        base = next((r for r in rows if r["sample"] == row["sample"] and r["tolerance"] == "demo"
                     and r["replicate"] == 1), None)
        for key, _ in SUMMARY:
            row[f"d_{key}"] = row[key] - base[key] if base is not None else float("nan")
    dem = cfg["dem"]
    return {"box_m": dem["boxes"][dem["scale"]], "final_axial_strain": dem["final_axial_strain"],
            "axial_strain_rate_per_s": dem["axial_strain_rate_per_s"], "provenance": provenance(cfg), "rows": rows,
            "missing": missing}


def markdown(result: dict) -> str:
    box = result["box_m"]
    lines = ["# What the clump tolerance costs in degrees (one core, one rank)", "",
             f"Box {box['width_m']} m x {box['height_m']} m, sheared at {result['axial_strain_rate_per_s']:g} /s to "
             f"{result['final_axial_strain']:.0%}; friction angles from the contact stress (Eq. 13). Tolerance "
             "sets: all discs = one disc per body; demo = the config's (sand grains one disc each); demo + sand "
             "clumps = the same tolerances with the sand made clumps (sand-bearing samples only); loose 0.05 / "
             "0.08 / 0.85 and tight 0.02 / 0.035 / 0.93 (|dEI| / Hausdorff d_eq / area IoU, both classes, sand "
             "clumps too). d: change against demo (its first packing). rep: the packing (2: a second, independent "
             "one, from the seed of the study's replicate 2). QS: the run's quasi-static verdict.", "",
             "| sample | tolerance | rep | bodies | discs | phi_p deg | d | phi_c deg | d | eps_v end | d | Z_cs | d "
             "| QS | core-s |", "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"]
    order = list(TOLERANCE_SETS)
    for r in sorted(result["rows"], key=lambda r: (r["sample"], order.index(r["tolerance"]), r["replicate"])):
        lines.append(f"| {r['sample']} | {r['tolerance']} | {r['replicate']} | {r['bodies']} | {r['discs']} "
                     f"| {r['phi_p_deg']:.1f} "
                     f"| {r['d_phi_p_deg']:+.1f} | {r['phi_c_deg']:.1f} | {r['d_phi_c_deg']:+.1f} "
                     f"| {r['eps_v_end']:+.4f} | {r['d_eps_v_end']:+.4f} | {r['Z_cs']:.2f} | {r['d_Z_cs']:+.2f} "
                     f"| {'yes' if r.get('quasi_static') else 'no'} | {r['core_s']:.0f} |")
    if result.get("missing"):
        lines += ["", "Not run (yet): " + "; ".join(result["missing"]) + "."]
    prov = result["provenance"]
    return "\n".join(lines + ["", f"Commit {prov['commit']}, config SHA-256 {prov['config_sha256'][:16]}.", ""])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--libraries", type=Path, default=Path("results/library"))
    parser.add_argument("--samples", nargs="+", default=["SC0B", "SC0C", "SC20C"])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--sets", nargs="+", choices=list(TOLERANCE_SETS), default=list(TOLERANCE_SETS))
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "gsm-clump-mechanics",
                        help="run folders, kept for resuming")
    parser.add_argument("--replicates", type=int, default=1, help="packings per sample of each --replicate-sets")
    parser.add_argument("--replicate-sets", nargs="+", choices=list(TOLERANCE_SETS), default=["demo"])
    parser.add_argument("--collect", action="store_true", help="run nothing: table the rows already done")
    parser.add_argument("--quick", action="store_true", help="small box, 3 %% strain: does the script run")
    args = parser.parse_args()
    cfg = load_config(args.config)
    name = "clump_mechanics"
    if args.quick:
        shrink_to_quick(cfg)
        name = "clump_mechanics_quick"
    lammps_env.preload_mpi()
    logging.basicConfig(level=logging.WARNING)
    runs = plan(cfg, args.samples, args.sets, args.replicates, args.replicate_sets)
    result = run(cfg, args.libraries, runs, args.work / name, args.collect)
    save(args.out if not args.quick else Path(tempfile.gettempdir()), name, result, markdown(result))


if __name__ == "__main__":
    main()
