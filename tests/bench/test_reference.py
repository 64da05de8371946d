"""bench/reference.py: the reference kept run by run with its provenance, a sample tabled once all its
replicates are in, and a ledger of another config refused."""

import json
import subprocess
import sys

import h5py
import pytest
from scipy import stats

from gsmtools.config import load_config, replicate_runs, run_sample
from gsmtools.report.measured import REFERENCE_QUANTITIES


def _finish(study, cfg, run, phi_p):
    """Leave run ``run`` in ``study`` as `make reference` does: its analysis file and jobs' benchmark files."""
    sample, replicate = run_sample(run)
    spec = cfg["samples"][sample]
    summary = {key: 0.01 * k for k, (_, key, _, _) in enumerate(REFERENCE_QUANTITIES)}
    summary.update(phi_p=phi_p, qs_quasi_static=1.0)
    (study / "results" / "analysis").mkdir(parents=True, exist_ok=True)
    with h5py.File(study / "results" / "analysis" / f"{run}.h5", "w") as f:
        f.attrs.update(sample=sample, replicate=replicate, coarse=spec["coarse"],
                       sand_content_percent=float(spec["sand_content_percent"]), summary=json.dumps(summary),
                       run="{}", settings="{}")
        f.create_group("frames")
        f.create_group("history")
    for stage, cpu in (("pack", "100.5"), ("shear", "899.5")):
        (study / "benchmarks" / stage).mkdir(parents=True, exist_ok=True)
        (study / "benchmarks" / stage / f"{run}.tsv").write_text(f"s\tcpu_time\n1.0\t{cpu}\n")


def _run(repo_root, study, out, config="config/reference.yaml"):
    return subprocess.run([sys.executable, "bench/reference.py", "--study", str(study), "--config", config,
                           "--out", str(out), "--commit", "feedbeef"],
                          cwd=repo_root, capture_output=True, text=True, timeout=120)


@pytest.fixture
def cfg(repo_root):
    return load_config(repo_root / "config" / "reference.yaml")


def test_runs_accumulate_and_a_sample_is_tabled_when_its_replicates_are_all_in(tmp_path, repo_root, cfg):
    first = next(iter(cfg["samples"]))
    runs = [r for r in replicate_runs(cfg) if run_sample(r)[0] == first]
    assert len(runs) == cfg["study"]["replicates"] == 3
    session1, session2, out = tmp_path / "s1", tmp_path / "s2", tmp_path / "out"
    for run, phi in zip(runs[:2], (40.0, 41.0)):
        _finish(session1, cfg, run, phi)
    done = _run(repo_root, session1, out)
    assert done.returncode == 0, done.stderr[-2000:]
    ledger = json.loads((out / "reference_runs.json").read_text())
    assert set(ledger["runs"]) == set(runs[:2]) and ledger["runs"][runs[0]]["commit"] == "feedbeef"
    result = json.loads((out / "reference.json").read_text())
    assert result["rows"] == [] and not result["complete"] and runs[2] in result["missing"]
    # the next session's folder holds only the third run: the ledger keeps the first two
    _finish(session2, cfg, runs[2], 42.5)
    done = _run(repo_root, session2, out)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads((out / "reference.json").read_text())
    [row] = result["rows"]
    assert row["sample"] == first and row["replicates"] == 3 and row["quasi_static"] == 3
    half = stats.t.ppf(0.975, 2) * 1.2583057392117916 / 3 ** 0.5  # sample sd of 40, 41, 42.5
    assert row["phi_p_deg"]["mean"] == pytest.approx(41.1666667) and row["phi_p_deg"]["ci95"] == pytest.approx(half)
    assert row["eps_v_end_pct"]["mean"] == pytest.approx(100.0 * 0.02)  # the summary's fraction, in %
    assert row["core_s"] == pytest.approx(3 * 1000.0)  # three replicates, packing and shearing
    assert len(result["provenance"]["config_sha256"]) == 64 and result["provenance"]["run_commits"] == ["feedbeef"]
    assert "+- " in (out / "reference.md").read_text()
    assert f"3 of {len(replicate_runs(cfg))} runs done" in (out / "reference_runs.md").read_text()


def test_a_run_is_kept_while_the_settings_it_used_stay_and_dropped_when_they_change(tmp_path, repo_root, cfg):
    """The sand's clump settings leave a sample without sand valid; a change of a DEM setting drops every run."""
    out = tmp_path / "out"
    empty = _run(repo_root, tmp_path / "nothing", out)
    assert empty.returncode != 0 and "make reference" in empty.stderr and not (out / "reference.json").exists()
    sand_free = next(r for r in replicate_runs(cfg) if cfg["samples"][run_sample(r)[0]]["sand_content_percent"] == 0)
    sandy = next(r for r in replicate_runs(cfg) if cfg["samples"][run_sample(r)[0]]["sand_content_percent"] > 0)
    for run in (sand_free, sandy):
        _finish(tmp_path / "s", cfg, run, 40.0)
    assert _run(repo_root, tmp_path / "s", out).returncode == 0
    text = (repo_root / "config" / "reference.yaml").read_text()
    sand = tmp_path / "sand.yaml"
    sand.write_text(text.replace("min_area_iou_sand: ", "min_area_iou_sand: 0.9  # was "))
    kept = _run(repo_root, tmp_path / "nothing", out, str(sand))
    assert kept.returncode == 0, kept.stderr[-2000:]
    assert set(json.loads((out / "reference_runs.json").read_text())["runs"]) == {sand_free}
    assert f"{sandy}: dropped" in kept.stderr
    dem = tmp_path / "dem.yaml"
    dem.write_text(text.replace("friction_shearing: 0.5", "friction_shearing: 0.4"))
    gone = _run(repo_root, tmp_path / "nothing", out, str(dem))
    assert gone.returncode != 0 and f"{sand_free}: dropped" in gone.stderr  # nothing left: run it again
