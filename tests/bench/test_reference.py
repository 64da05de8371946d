"""bench/reference.py: the reference study's table kept with its provenance, and refused while incomplete."""

import csv
import json
import subprocess
import sys

import pytest

from gsmtools.analysis.table import COLUMNS
from gsmtools.config import load_config, replicate_runs, run_sample


def _study(tmp_path, cfg, replicates_done):
    """A reference folder as `make reference` leaves it: the study table and the jobs' benchmark files."""
    study = tmp_path / "reference"
    (study / "results" / "analysis").mkdir(parents=True)
    with (study / "results" / "analysis" / "table.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sample", "coarse", "SC_pct", "replicates", "quasi_static",
                    *(n for c in COLUMNS for n in (c[0], f"{c[0]}_ci95"))])
        for i, (name, s) in enumerate(cfg["samples"].items()):
            cells = [v for k, c in enumerate(COLUMNS) for v in (10.0 * i + k, 0.1 * (k + 1))]
            w.writerow([name, s["coarse"], s["sand_content_percent"], replicates_done, replicates_done, *cells])
    for stage, cpu in (("pack", "100.5"), ("shear", "899.5")):
        (study / "benchmarks" / stage).mkdir(parents=True)
        for run in replicate_runs(cfg):
            (study / "benchmarks" / stage / f"{run}.tsv").write_text(f"s\tcpu_time\n1.0\t{cpu}\n")
    return study


def _run(repo_root, study, out):
    return subprocess.run([sys.executable, "bench/reference.py", "--study", str(study), "--config",
                           "config/reference.yaml", "--out", str(out)],
                          cwd=repo_root, capture_output=True, text=True, timeout=120)


def test_the_table_is_kept_with_commit_config_digest_and_core_hours(tmp_path, repo_root):
    cfg = load_config(repo_root / "config" / "reference.yaml")
    done = _run(repo_root, _study(tmp_path, cfg, 3), tmp_path / "out")
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads((tmp_path / "out" / "reference.json").read_text())
    assert len(result["provenance"]["config_sha256"]) == 64 and result["provenance"]["commit"]
    rows = {r["sample"]: r for r in result["rows"]}
    assert set(rows) == set(cfg["samples"])
    first = rows[next(iter(cfg["samples"]))]
    assert first["phi_p_deg"] == {"mean": 0.0, "ci95": 0.1}  # column 0 of the first sample
    assert first["core_s"] == pytest.approx(3 * 1000.0)  # three replicates, packing and shearing
    assert {run_sample(r)[0] for r in replicate_runs(cfg)} == set(rows)
    assert "+- 0.10" in (tmp_path / "out" / "reference.md").read_text()


def test_a_reference_whose_replicates_have_not_all_run_is_refused(tmp_path, repo_root):
    cfg = load_config(repo_root / "config" / "reference.yaml")
    done = _run(repo_root, _study(tmp_path, cfg, 2), tmp_path / "out")
    assert done.returncode != 0 and "make reference" in done.stderr
    assert not (tmp_path / "out" / "reference.json").exists()
