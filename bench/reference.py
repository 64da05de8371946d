"""The converged reference, kept run by run with its provenance: what the trade curves measure against.

    make reference                     # the runs: config/reference.yaml in reference/ (hours, resumable)
    python bench/reference.py --study reference --config config/reference.yaml --out bench/results

A reference takes more machine time than one session has, and its run folders need not
outlive the session; so every finished run is kept as it finishes. Each run's analysis file
(``{study}/results/analysis/{run}.h5``) gives the quantities the trade curves compare (phi_p,
phi_c, eps_v at the end, Z_cs, a_c, a_n, a_t at the critical state; the report's
:data:`gsmtools.report.measured.REFERENCE_QUANTITIES`), its quasi-static verdict, and the CPU
time of its packing and shearing jobs (``{study}/benchmarks/{pack,shear}/{run}.tsv``,
Snakemake's benchmark files). They are added to the ledger ``reference_runs.json`` (and
``.md``) with the commit that collected them (``--commit``: the commit that ran them, when
another checkout did) and the SHA-256 of the settings the run depends on (``run_digest``): a
run already there is kept as it is while those settings stay the same, and is to be run again
when they change (a change of the sand's clumps leaves the runs of samples without sand valid).

``reference.json`` (and ``.md``) then hold, per sample whose replicates are all in the ledger,
the mean and 95 % CI half width (Student t, :func:`gsmtools.analysis.replicates.t_interval`)
of each quantity, the replicates that were quasi-static, and the core-seconds; ``missing``
lists the runs still to do. A sample with fewer replicates is left out, since its CI would not
be the reference's.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from datetime import date
from pathlib import Path

from gsmtools.analysis.replicates import t_interval
from gsmtools.analysis.series import read_series
from gsmtools.config import load_config, replicate_runs, run_sample
from gsmtools.report.measured import REFERENCE_QUANTITIES
from gsmtools.run_digest import run_digest

from bench_io import provenance, save

#: Markdown format of each quantity of :data:`REFERENCE_QUANTITIES`, by column.
FORMATS = {"phi_p_deg": ".2f", "phi_c_deg": ".2f", "eps_v_end_pct": ".2f", "Z_cs": ".3f", "a_c_cs": ".3f",
           "a_n_cs": ".3f", "a_t_cs": ".3f"}


#: The reviewer's checks of a run, kept in the ledger (%): ledger column -> analysis summary key.
CHECKS = {"stress_gap_max_pct": "max_stress_difference", "walls_diff_pct": "qs_walls_worst_1pct",
          "unbalanced_median_pct": "qs_unbalanced_median"}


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


def run_row(study: Path, run: str, commit: str, digest: str) -> dict:
    """The ledger's row of one finished run: its quantities, quasi-static verdict, checks, core-seconds,
    the commit that ran it and the digest of the settings it used (:func:`run_digest`)."""
    series = read_series(study / "results" / "analysis" / f"{run}.h5")
    row = {"sample": series.sample, "replicate": series.replicate, "coarse": series.coarse,
           "sand_content_percent": series.sand_content_percent,
           "quasi_static": series.summary.get("qs_quasi_static", 0.0) == 1.0,
           "core_s": core_seconds(study, run), "commit": commit, "config_sha256": digest,
           "collected": date.today().isoformat()}
    for column, key, factor, _ in REFERENCE_QUANTITIES:
        row[column] = factor * float(series.summary.get(key, math.nan))
    for column, key in CHECKS.items():
        row[column] = 100.0 * float(series.summary.get(key, math.nan))
    return row


def update_ledger(ledger: dict | None, study: Path, cfg: dict, commit: str) -> dict:
    """``ledger`` (None: a new one) holding the runs of ``cfg``: each finished run of ``study`` that the
    ledger lacks, or holds made with other settings (:func:`run_digest`), added; a run of other
    settings with no new one in ``study`` dropped, with a message (it is to be run again)."""
    runs = {} if ledger is None else dict(ledger["runs"])
    for run in replicate_runs(cfg):
        digest = run_digest(cfg, run_sample(run)[0])
        kept = runs.get(run)
        if kept is not None and kept["config_sha256"] == digest:
            continue
        if (study / "results" / "analysis" / f"{run}.h5").exists():
            runs[run] = run_row(study, run, commit, digest)
            print(f"{run}: added to the ledger", file=sys.stderr)
        elif kept is not None:
            del runs[run]
            print(f"{run}: dropped from the ledger, made with other settings than {cfg['study']['name']}'s: "
                  "`make reference` runs it again", file=sys.stderr)
    return {"runs": {run: runs[run] for run in replicate_runs(cfg) if run in runs}}


def reference_table(ledger: dict, cfg: dict, commit: str) -> dict:
    """Mean +- CI per sample whose replicates are all in ``ledger`` (see the module docstring)."""
    replicates = cfg["study"]["replicates"]
    runs = ledger["runs"]
    missing = [run for run in replicate_runs(cfg) if run not in runs]
    rows = []
    for sample in cfg["samples"]:
        mine = [runs[r] for r in replicate_runs(cfg) if run_sample(r)[0] == sample and r in runs]
        if len(mine) < replicates:
            continue
        row = {"sample": sample, "coarse": mine[0]["coarse"], "sand_content_percent": mine[0]["sand_content_percent"],
               "replicates": len(mine), "quasi_static": sum(r["quasi_static"] for r in mine),
               "core_s": sum(r["core_s"] for r in mine)}
        for column, _, _, _ in REFERENCE_QUANTITIES:
            mean, half = t_interval([r[column] for r in mine])
            row[column] = {"mean": mean, "ci95": half}
        rows.append(row)
    run_commits = sorted({r["commit"] for r in runs.values()})
    return {"replicates": replicates, "complete": not missing, "missing": missing, "rows": rows,
            "provenance": {"commit": commit, "config_sha256": provenance(cfg)["config_sha256"],
                           "run_commits": run_commits}}


def _fmt(value: float, fmt: str) -> str:
    return f"{value:{fmt}}" if math.isfinite(value) else "-"


def ledger_markdown(ledger: dict, cfg: dict) -> str:
    """The runs done so far, one row each, and those still to do."""
    columns = [(c, label) for c, _, _, label in REFERENCE_QUANTITIES]
    lines = ["# The converged reference, run by run (config/reference.yaml)", "",
             f"{len(ledger['runs'])} of {len(replicate_runs(cfg))} runs done. QS: quasi-static by every criterion; "
             "gap: largest |contact / wall stress - 1| over the frames; "
             "walls: largest difference of opposite walls' stress over 1 % of strain; unbalanced: median unbalanced-"
             "force ratio (all in %); core-s: CPU time of packing and shearing; commit: the code that ran it; "
             "settings: SHA-256 of the settings the run used (gsmtools/run_digest.py).", "",
             "| run | " + " | ".join(label for _, label in columns) + " | gap | walls | unbalanced | QS | core-s "
             "| commit | settings | collected |",
             "|---|" + "---:|" * (len(columns) + 5) + "---|---|---|"]
    for run, r in ledger["runs"].items():
        cells = [_fmt(r[c], FORMATS[c]) for c, _ in columns] + [_fmt(r.get(c, math.nan), ".2f") for c in CHECKS]
        lines.append(f"| {run} | " + " | ".join(cells) + f" | {'yes' if r['quasi_static'] else 'no'} "
                     f"| {_fmt(r['core_s'], '.0f')} | {r['commit'][:10]} | {r['config_sha256'][:10]} "
                     f"| {r['collected']} |")
    todo = [run for run in replicate_runs(cfg) if run not in ledger["runs"]]
    lines += ["", f"Still to run: {', '.join(todo)}." if todo else "Every run is done.", ""]
    return "\n".join(lines)


def markdown(result: dict) -> str:
    prov = result["provenance"]
    lines = ["# The converged reference (config/reference.yaml)", "",
             f"Mean +- 95 % CI half width (Student t) over {result['replicates']} replicates from independent "
             "packings, per sample whose replicates are all done (bench/results/reference_runs.md has every run); "
             "QS: replicates quasi-static by every criterion; core-hours: CPU time of packing and shearing, all "
             "replicates.", "",
             "| sample | " + " | ".join(label for _, _, _, label in REFERENCE_QUANTITIES) + " | QS | core-h |",
             "|---|" + "---:|" * (len(REFERENCE_QUANTITIES) + 2)]
    for r in result["rows"]:
        cells = [f"{_fmt(r[c]['mean'], FORMATS[c])} +- {_fmt(r[c]['ci95'], FORMATS[c])}"
                 for c, _, _, _ in REFERENCE_QUANTITIES]
        lines.append(f"| {r['sample']} | " + " | ".join(cells) + f" | {r['quasi_static']}/{r['replicates']} "
                     f"| {_fmt(r['core_s'] / 3600, '.1f')} |")
    if result["missing"]:
        lines += ["", f"Not yet in the reference (runs still to do): {', '.join(result['missing'])}."]
    lines += ["", f"Tabled by commit {prov['commit']}, config SHA-256 {prov['config_sha256'][:16]}; runs made by "
              f"{', '.join(c[:10] for c in prov['run_commits']) or '-'}.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=Path("reference"), help="the folder `make reference` ran in")
    parser.add_argument("--config", type=Path, default=Path("config/reference.yaml"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--commit", help="the commit of the code that ran the new runs (default: this checkout's)")
    args = parser.parse_args()
    cfg = load_config(args.config)
    commit = provenance(cfg)["commit"]
    ledger_path = args.out / "reference_runs.json"
    ledger = json.loads(ledger_path.read_text()) if ledger_path.exists() else None
    ledger = update_ledger(ledger, args.study, cfg, args.commit or commit)
    if not ledger["runs"]:
        raise SystemExit(f"{args.study}/results/analysis holds no finished run of {args.config}: run `make reference` "
                         "first (it resumes where it stopped)")
    save(args.out, "reference_runs", ledger, ledger_markdown(ledger, cfg))
    result = reference_table(ledger, cfg, commit)
    save(args.out, "reference", result, markdown(result))
    if result["missing"]:
        print(f"{len(result['missing'])} runs still to do: `make reference` runs them", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
