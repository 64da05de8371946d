"""The paper-scale study plans on the SLURM profile: the jobs, groups and MPI resources expected.

`snakemake --profile profiles/slurm -n --configfile config/paper.yaml` (a dry run: no cluster
needed, only the executor plugin).
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = [pytest.mark.workflow]

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


@pytest.fixture(scope="module")
def plan(tmp_path_factory, repo_root) -> str:
    workdir = tmp_path_factory.mktemp("paper")
    cmd = [SNAKEMAKE, "--snakefile", str(repo_root / "Snakefile"), "--directory", str(workdir),
           "--profile", str(repo_root / "profiles" / "slurm"), "--configfile", str(repo_root / "config" / "paper.yaml"),
           "-n"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=repo_root)
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    return out.stdout + out.stderr


def job_resources(plan: str, rule: str) -> list[dict[str, str]]:
    """The `resources:` line of every planned job of ``rule``, as name -> value."""
    blocks = re.findall(rf"^\s*rule {rule}:\n(.*?)^\s*resources: (.*?)$", plan, flags=re.MULTILINE | re.DOTALL)
    return [dict(item.split("=", 1) for item in line.split(", ")) for _, line in blocks]


def test_paper_config_is_paper_scale(repo_root):
    cfg = yaml.safe_load((repo_root / "config" / "paper.yaml").read_text())
    assert cfg["dem"]["scale"] == "paper"
    assert cfg["dem"]["boxes"]["paper"] == {"width_m": 0.60, "height_m": 1.20}
    assert len(cfg["samples"]) == 8


def test_plan_has_every_job(plan):
    table = plan[plan.index("Job stats:"):]
    counts = {rule: int(n) for rule, n in re.findall(r"^(\w+)\s+(\d+)\s*$", table, flags=re.MULTILINE)}
    per_material = {rule: 3 for rule in ("scenes", "detections", "contours", "library", "library_sheet", "clumps")}
    per_sample = {rule: 8 for rule in ("sample", "pack_params", "shear_params", "pack", "shear", "run_figure",
                                       "analysis", "sample_figures")}
    once = {rule: 1 for rule in ("library_stats", "clump_errors", "analysis_table", "study_figures", "report", "all")}
    assert counts == {**per_material, **per_sample, **once, "total": 3 * 6 + 8 * 8 + 6}


def test_dem_stages_are_16_rank_srun_jobs(plan):
    for rule in ("pack", "shear"):
        jobs = job_resources(plan, rule)
        assert len(jobs) == 8
        for res in jobs:
            assert res["tasks"] == "16" and res["cpus_per_task"] == "1"
            assert res["mpi"] == "srun --mpi=pmi2 --kill-on-bad-exit=1"
            assert int(res["runtime"]) >= 60
    assert "gsmtools.dem.launch --mpi 'srun --mpi=pmi2 --kill-on-bad-exit=1' --tasks 16 shear" in plan


def test_short_jobs_are_grouped(plan):
    for group in ("prepare", "post"):
        assert f"Group job {group} " in plan
    assert all(res["cpus_per_task"] == "1" for res in job_resources(plan, "scenes"))
