"""The Snakemake DAG connects, runs a tiny study, and reruns only what a changed knob feeds."""

import json
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import h5py
import pytest
import yaml

from tiny_study import tiny_config

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


def snakemake(workdir: Path, root: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [SNAKEMAKE, "--snakefile", str(root / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(workdir / "config.yaml"), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900)


def planned_jobs(out: subprocess.CompletedProcess) -> dict[str, int]:
    """Rule name -> job count from the 'Job stats' table of a dry run."""
    table = out.stdout + out.stderr
    counts = dict(re.findall(r"^(\w+)\s+(\d+)\s*$", table, flags=re.MULTILINE))
    return {rule: int(n) for rule, n in counts.items() if rule != "total"}


@pytest.fixture(scope="module")
def study(tmp_path_factory, repo_root) -> Path:
    """A tiny study run to completion once for the module."""
    workdir = tmp_path_factory.mktemp("study")
    (workdir / "config.yaml").write_text(yaml.safe_dump(tiny_config(repo_root)))
    out = snakemake(workdir, repo_root)
    assert out.returncode == 0, out.stderr[-4000:]
    return workdir


def test_study_builds_every_library_and_figure(study):
    for mat in ("ballast", "cobble", "sand"):
        assert (study / "results" / "library" / f"{mat}.h5").stat().st_size > 0
        assert (study / "results" / "figures" / f"library_{mat}.png").stat().st_size > 0
        assert (study / "results" / "clumps" / f"{mat}.h5").stat().st_size > 0
    assert (study / "results" / "figures" / "fig11_shape_indexes.png").stat().st_size > 0
    assert (study / "logs" / "library" / "ballast.log").exists()
    assert (study / "results" / "runs" / "T10C" / "shear.h5").stat().st_size > 0
    assert (study / "results" / "figures" / "run_T10C.png").stat().st_size > 0
    assert "shear finished" in (study / "logs" / "shear" / "T10C.log").read_text()
    assert (study / "results" / "analysis" / "T10C.h5").stat().st_size > 0
    assert "T10C" in (study / "results" / "analysis" / "table.csv").read_text()
    assert (study / "results" / "figures" / "force_chains_T10C.png").stat().st_size > 0
    assert "Eq. 28" in (study / "results" / "report" / "index.html").read_text()


def test_recognition_ran_with_the_shipped_weights(study):
    """contours.source unet: detections and U-Net contours, inference only (no training rule ran)."""
    for mat in ("ballast", "cobble", "sand"):
        assert (study / "results" / "detections" / f"{mat}.h5").stat().st_size > 0
        with h5py.File(study / "results" / "contours" / f"{mat}.h5") as f:
            assert f.attrs["source"] == "unet" and len(f["contours/offsets"]) > 1
    assert not (study / "results" / "weights").exists()


def test_nothing_to_do_after_a_complete_run(study, repo_root):
    out = snakemake(study, repo_root, "-n")
    assert out.returncode == 0
    assert planned_jobs(out) == {}


STAGES = {"Recognition", "Shape libraries", "Clumps", "DEM runs", "Analysis", "Study"}


def report_data(html: str, script: str):
    """The JSON a Snakemake report page keeps in `<script id=SCRIPT>var ... = JSON;</script>`."""
    return json.loads(re.search(rf'<script id="{script}">\s*var \w+ = (.*?);\s*</script>', html, flags=re.DOTALL)[1])


def test_snakemake_report_holds_every_stage_with_captions_from_the_config(study, repo_root):
    """`snakemake --report report.zip` of the finished study: each stage's figures in its category, the
    captions and the workflow description filled in from the config, the project's page inside."""
    out = snakemake(study, repo_root, "--report", str(study / "report.zip"))
    assert out.returncode == 0, out.stderr[-3000:]
    with zipfile.ZipFile(study / "report.zip") as z:
        stored = {Path(n).name for n in z.namelist()}
        html = z.read("report/report.html").decode()
    shown = report_data(html, "categories")  # category -> subcategory -> paths
    assert set(shown) == STAGES
    assert set(shown["Recognition"]["Synthetic scenes"]) == {f"results/scenes/{m}_preview.png"
                                                             for m in ("ballast", "cobble", "sand")}
    assert set(shown["Shape libraries"]["Shape indexes (Fig. 11)"]) == {"results/figures/fig11_shape_indexes.png",
                                                                      "results/library/stats.json"}
    assert "results/figures/clumps_sand.png" in shown["Clumps"]["Templates"]
    assert shown["DEM runs"]["Wall stresses and volumetric strain"] == ["results/figures/run_T10C.png"]
    assert set(shown["Analysis"]["Study table"]) == {"results/analysis/table.csv", "results/analysis/table.md"}
    assert len(shown["Study"]["Figures 13-22"]) == 10
    assert shown["Study"]["Study page"] == ["results/report/index.html"]
    assert {Path(f).name for sub in shown.values() for files in sub.values() for f in files} <= stored
    results = report_data(html, "results")
    assert results["results/figures/fig13_friction_angle.png"]["labels"] == {"figure": "Fig. 13"}
    assert results["results/figures/run_T10C.png"]["labels"] == {"sample": "T10C"}

    def caption(path: str) -> str:
        return " ".join(results[path]["caption"].split())

    run = caption("results/figures/run_T10C.png")
    assert "200 kPa" in run and "to 2 % axial strain" in run  # dem.confining_stress_Pa, the tiny final_axial_strain
    assert "cobble with 10 % sand" in caption("results/runs/T10C/sample.png")
    description = " ".join(report_data(html, "workflow-desc").split())
    assert "T10C: cobble, 10 % sand" in description and "index.html" in description


def plan_after_change(study: Path, repo_root: Path, name: str, change) -> dict[str, int]:
    """Copy the finished study, change its config, and return the dry run's job counts."""
    cfg = yaml.safe_load((study / "config.yaml").read_text())
    change(cfg)
    changed = study / name
    changed.mkdir()
    for item in ("results", "logs", ".snakemake"):
        shutil.copytree(study / item, changed / item, symlinks=True)
    (changed / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = snakemake(changed, repo_root, "-n")
    assert out.returncode == 0, out.stderr[-3000:]
    return planned_jobs(out)


def test_shape_knob_reruns_the_library_and_nothing_upstream(study, repo_root):
    jobs = plan_after_change(study, repo_root, "shape_knob", lambda c: c["shapes"].__setitem__("ai_harmonics", 14))
    assert jobs.get("library") == 3 and jobs.get("library_stats") == 1
    assert "scenes" not in jobs and "contours" not in jobs


def test_shearing_knob_reruns_only_shearing(study, repo_root):
    jobs = plan_after_change(study, repo_root, "shear_knob", lambda c: c["dem"].__setitem__("friction_shearing", 0.4))
    assert set(jobs) == {"shear_params", "shear", "run_figure", "all", *ANALYSIS_RULES, "sample_figures"}


ANALYSIS_RULES = {"analysis", "analysis_table", "study_figures", "report"}


def test_a_samples_own_shearing_knob_reruns_only_its_shearing(study, repo_root):
    """samples.<name>.dem holds stage knobs only: the sample itself and its packing are kept (a sample
    sheared at a rate of its own)."""
    jobs = plan_after_change(study, repo_root, "own_rate",
                             lambda c: c["samples"]["T10C"].__setitem__("dem", {"axial_strain_rate_per_s": 0.1}))
    assert set(jobs) == {"shear_params", "shear", "run_figure", "all", *ANALYSIS_RULES, "sample_figures"}


def test_sand_clump_knob_refits_only_the_sand_clumps(study, repo_root):
    jobs = plan_after_change(study, repo_root, "sand_clumps",
                             lambda c: c["clumps"].__setitem__("max_hausdorff_sand", 0.06))
    assert jobs.get("clumps") == 1 and jobs.get("clump_errors") == 1
    assert "library" not in jobs and jobs.get("sample") == 1  # the tiny study's one sample has sand


def test_residual_window_reruns_only_the_analysis_and_report(study, repo_root):
    jobs = plan_after_change(study, repo_root, "residual_window",
                             lambda c: c["analysis"].__setitem__("residual_window", 0.5))
    assert set(jobs) == {*ANALYSIS_RULES, "all"}


def test_more_replicates_run_only_the_new_replicates_and_their_summaries(study, repo_root):
    jobs = plan_after_change(study, repo_root, "replicates", lambda c: c["study"].__setitem__("replicates", 3))
    new_runs = 2  # the tiny study's one sample, replicates 2 and 3
    for rule in ("sample", "pack_params", "pack", "shear_params", "shear", "analysis", "run_figure"):
        assert jobs.get(rule) == new_runs, (rule, jobs)
    assert {"scenes", "contours", "library", "clumps"}.isdisjoint(jobs)
    assert jobs.get("analysis_table") == 1 and jobs.get("report") == 1


PER_SAMPLE = ("sample", "pack_params", "pack", "shear_params", "shear", "analysis", "run_figure")


def test_a_sweep_of_three_sand_contents_runs_only_its_new_samples(study, repo_root):
    """Issue 13 part 5: the sweep's three samples are new; the tiny study's T10C, the scenes, libraries and
    clumps are reused, and only the study's summaries rerun."""
    def grow(cfg):
        cfg["sweeps"] = {"sand": {"coarse": ["cobble"], "sand_content_percent": {"from": 0, "to": 30, "step": 15}}}

    jobs = plan_after_change(study, repo_root, "sweep", grow)
    for rule in PER_SAMPLE:
        assert jobs.get(rule) == 3, (rule, jobs)  # SC0C, SC15C, SC30C
    assert {"scenes", "contours", "library", "clumps"}.isdisjoint(jobs)
    assert jobs.get("analysis_table") == 1 and jobs.get("report") == 1


def test_a_swept_shearing_knob_shears_its_samples_only(study, repo_root):
    """A sweep over a dem knob: each point is a sample whose stages see the swept value."""
    def grow(cfg):
        cfg["sweeps"] = {"mu": {"coarse": ["cobble"], "sand_content_percent": [10],
                                "dem": {"friction_shearing": [0.3, 0.7]}}}

    jobs = plan_after_change(study, repo_root, "sweep_mu", grow)
    assert all(jobs.get(rule) == 2 for rule in PER_SAMPLE), jobs
    target = "results/runs/SC10C-friction_shearing-0p3/shear.json"  # relative to the study's folder
    out = snakemake(study / "sweep_mu", repo_root, "--allowed-rules", "shear_params", "sample", "--", target)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((study / "sweep_mu" / target).read_text())["friction"] == 0.3


@pytest.mark.parametrize(("section", "key", "value"),
                         [("dem", "kn_particle_N_m", -1.0), ("clumps", "max_hausdorff_coarse", 0.0)])
def test_bad_config_stops_before_any_work(tmp_path, repo_root, section, key, value):
    cfg = tiny_config(repo_root)
    cfg[section][key] = value
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = snakemake(tmp_path, repo_root)
    assert out.returncode != 0
    assert f"{section}.{key}" in out.stdout + out.stderr
    assert not (tmp_path / "results").exists()


def test_grain_segmenter_knob_reruns_nothing_while_contours_come_from_the_unet(study, repo_root):
    """Only the report, which prints the whole config, reruns."""
    jobs = plan_after_change(study, repo_root, "grains_knob",
                             lambda c: c["recognition"]["grains"].__setitem__("interior_threshold", 0.6))
    assert set(jobs) == {"report", "all"}


def test_contours_from_the_grain_segmenter_rerun_contours_and_downstream(study, repo_root):
    """contours.source grains: the shipped segmenter (no training) makes the contours, and what they feed reruns."""
    jobs = plan_after_change(study, repo_root, "grains_source", lambda c: c["contours"].__setitem__("source", "grains"))
    assert jobs.get("contours") == 3 and jobs.get("library") == 3
    assert "train_grains" not in jobs and "detections" not in jobs and "scenes" not in jobs


def test_weights_target_trains_the_grain_segmenter_too(tmp_path, repo_root):
    cfg = tiny_config(repo_root)
    cfg["recognition"]["retrain"] = True
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = snakemake(tmp_path, repo_root, "-n", "weights")
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = planned_jobs(out)
    assert jobs.get("train_grains") == 1 and jobs.get("train_detector") == 3 and jobs.get("train_unet") == 3
