"""The converged reference's result table, with its provenance: what the trade curves measure against.

    make reference                     # the runs: config/reference.yaml in reference/ (hours, resumable)
    python bench/reference.py --study reference --config config/reference.yaml --out bench/results

Reads the reference study's table (``{study}/results/analysis/table.csv``: per sample the mean
and 95 % CI half width over its replicates, :mod:`gsmtools.analysis.table`) and the CPU time
of its packing and shearing jobs (``{study}/benchmarks/{pack,shear}/*.tsv``, Snakemake's
benchmark files), and writes ``reference.json`` and ``.md``: per sample the quantities the
trade curves compare (phi_p, phi_c, eps_v at the end, Z_cs, a_c, a_n, a_t at the critical
state) as mean +- CI, the replicates that finished and were quasi-static, and the core-hours;
with the commit of this checkout and the SHA-256 of the validated config. Refuses a study
whose replicates have not all finished, since its CIs would not be the reference's.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

from gsmtools.config import load_config, replicate_runs, run_sample

from bench_io import provenance, save

#: Columns of the study table the trade curves compare: column, label, Markdown format.
QUANTITIES = (("phi_p_deg", "phi_p (deg)", ".2f"), ("phi_c_deg", "phi_c (deg)", ".2f"),
              ("eps_v_end_pct", "eps_v end (%)", ".2f"), ("Z_cs", "Z_cs", ".3f"), ("a_c_cs", "a_c", ".3f"),
              ("a_n_cs", "a_n", ".3f"), ("a_t_cs", "a_t", ".3f"))


def core_seconds(study: Path, run: str) -> float:
    """CPU seconds of the packing and shearing jobs of run ``run`` (Snakemake benchmark files), NaN if missing."""
    total = 0.0
    for stage in ("pack", "shear"):
        path = study / "benchmarks" / stage / f"{run}.tsv"
        if not path.exists():
            return float("nan")
        with path.open() as f:
            total += sum(float(row["cpu_time"]) for row in csv.DictReader(f, delimiter="\t"))
    return total


def read_reference(study: Path, cfg: dict) -> dict:
    """The reference rows of ``study`` (see the module docstring); SystemExit naming what is missing."""
    table = study / "results" / "analysis" / "table.csv"
    if not table.exists():
        raise SystemExit(f"{table} does not exist: run `make reference` first (it resumes where it stopped)")
    replicates = cfg["study"]["replicates"]
    with table.open() as f:
        rows = list(csv.DictReader(f))
    short = [r["sample"] for r in rows if int(r["replicates"]) < replicates]
    if short or {r["sample"] for r in rows} != set(cfg["samples"]):
        raise SystemExit(f"{table}: not every sample has its {replicates} replicates ({', '.join(short) or 'samples'}"
                         f" missing): run `make reference` again")
    out = []
    for r in rows:
        runs = [run for run in replicate_runs(cfg) if run_sample(run)[0] == r["sample"]]
        row = {"sample": r["sample"], "coarse": r["coarse"], "sand_content_percent": float(r["SC_pct"]),
               "replicates": int(r["replicates"]), "quasi_static": int(r["quasi_static"]),
               "core_s": sum(core_seconds(study, run) for run in runs)}
        for column, _, _ in QUANTITIES:
            row[column] = {"mean": float(r[column]), "ci95": float(r[f"{column}_ci95"])}
        out.append(row)
    return {"study": str(study), "replicates": replicates, "provenance": provenance(cfg), "rows": out}


def markdown(result: dict) -> str:
    prov = result["provenance"]
    lines = ["# The converged reference (config/reference.yaml)", "",
             f"Mean +- 95 % CI half width (Student t) over {result['replicates']} replicates from independent "
             "packings; QS: replicates quasi-static by every criterion; core-hours: CPU time of packing and "
             "shearing, all replicates.", "",
             "| sample | " + " | ".join(label for _, label, _ in QUANTITIES) + " | QS | core-h |",
             "|---|" + "---:|" * (len(QUANTITIES) + 2)]
    for r in result["rows"]:
        cells = [f"{r[c]['mean']:{fmt}} +- {r[c]['ci95']:{fmt}}" for c, _, fmt in QUANTITIES]
        hours = r["core_s"] / 3600 if math.isfinite(r["core_s"]) else float("nan")
        lines.append(f"| {r['sample']} | " + " | ".join(cells) + f" | {r['quasi_static']}/{r['replicates']} "
                     f"| {hours:.1f} |")
    lines += ["", f"Commit {prov['commit']}, config SHA-256 {prov['config_sha256'][:16]}.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=Path("reference"), help="the folder `make reference` ran in")
    parser.add_argument("--config", type=Path, default=Path("config/reference.yaml"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    args = parser.parse_args()
    cfg = load_config(args.config)
    result = read_reference(args.study, cfg)
    save(args.out, "reference", result, markdown(result))


if __name__ == "__main__":
    sys.exit(main())
