"""The tiny study through SLURM (`snakemake --profile profiles/slurm`) equals the same study run locally.

Starts a one-node test cluster (tests/cluster/slurm-cluster.sh: installs slurm-wlm and munge
with apt-get when missing, needs root), runs a tiny study (that of tests/workflow, one material,
one sample) once with `--cores 2` and once through the profile, and stops the daemons
afterwards, also when a test fails. "Equal" means: every dataset of every HDF5 file (scenes,
contours, libraries, clumps, samples, packing and shearing run files, analysis) is identical,
value for value. The DEM runs of both
are on two ranks with the same domain decomposition, so LAMMPS repeats them bit for bit;
the rank-count tolerance of tests/dem is not needed here.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from tiny_study import tiny_config  # the same tiny study as tests/workflow

pytestmark = [pytest.mark.cluster, pytest.mark.slow]

CLUSTER = Path(__file__).with_name("slurm-cluster.sh")
APT_FAILED = 3  # exit status of slurm-cluster.sh when apt-get could not install slurm-wlm/munge
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
SAMPLE = "T0C"
# On the test cluster: no accounting database (squeue tracks jobs), no account to charge, a
# short first status check, and every job's sbatch log kept for the checks below.
TEST_CLUSTER_OPTIONS = ["--slurm-status-command", "squeue", "--slurm-no-account",
                        "--slurm-init-seconds-before-status-checks", "2", "--slurm-keep-successful-logs",
                        "--latency-wait", "5"]


def cluster_config(root: Path) -> dict:
    """The tiny study of tests/workflow cut to what the cluster path needs, to keep CI short: one
    material (cobble) and one sample without sand (a 5x larger timestep), sheared on 2 ranks."""
    cfg = tiny_config(root)
    cfg["materials"] = {"cobble": cfg["materials"]["cobble"]}
    cfg["samples"] = {SAMPLE: {"coarse": "cobble", "sand_content_percent": 0}}
    cfg["dem"]["mpi_tasks"] = 2
    return cfg


def run_study(workdir: Path, root: Path, *args: str) -> subprocess.CompletedProcess:
    workdir.mkdir(parents=True)
    (workdir / "config.yaml").write_text(yaml.safe_dump(cluster_config(root)))
    cmd = [SNAKEMAKE, "--snakefile", str(root / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(workdir / "config.yaml"), *args]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=root)
    assert out.returncode == 0, (out.stdout + out.stderr)[-6000:]
    return out


def cluster(command: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(CLUSTER), command], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def slurm_cluster(request):
    """A running one-node cluster; stopped at the end unless it was already up before."""
    if os.geteuid() != 0:
        pytest.skip("the SLURM test cluster needs root: it installs slurm-wlm and munge and starts their daemons")
    if cluster("status").returncode == 0:
        return  # someone's cluster (slurm-cluster.sh start by hand): use it, leave it running
    request.addfinalizer(lambda: cluster("stop"))  # also after a start that failed half-way
    out = cluster("start")
    if out.returncode == APT_FAILED:
        pytest.skip(f"slurm-wlm and munge could not be installed with apt-get: {out.stderr.strip()[-500:]}")
    assert out.returncode == 0, out.stderr


@pytest.fixture(scope="module")
def local_study(tmp_path_factory, repo_root) -> tuple[Path, str]:
    workdir = tmp_path_factory.mktemp("local") / "study"
    out = run_study(workdir, repo_root, "--cores", "2")
    return workdir, out.stdout + out.stderr


@pytest.fixture(scope="module")
def slurm_study(slurm_cluster, local_study, tmp_path_factory, repo_root) -> tuple[Path, str]:
    """The same study through the profile, after the local one (both need the same two cores)."""
    workdir = tmp_path_factory.mktemp("slurm") / "study"
    out = run_study(workdir, repo_root, "--profile", str(repo_root / "profiles" / "slurm"), *TEST_CLUSTER_OPTIONS)
    return workdir, out.stdout + out.stderr


def datasets(path: Path) -> dict[str, np.ndarray]:
    found = {}
    with h5py.File(path) as f:
        f.visititems(lambda name, obj: found.__setitem__(name, obj[...]) if isinstance(obj, h5py.Dataset) else None)
    return found


def finished_rules(log: str) -> list[str]:
    """Rule of every job a local Snakemake log reports finished (`Finished jobid: N (Rule: NAME)`)."""
    return re.findall(r"Finished jobid: \d+ \(Rule: (\w+)\)", log)


def rules_run_in(slurm_log: str) -> list[str]:
    """Rule of every job that ran inside one SLURM job: the innermost Snakemake of the job's
    step (`srun ... snakemake`) reports each as `localrule NAME:` where it executes it."""
    return re.findall(r"^localrule (\w+):$", slurm_log, flags=re.MULTILINE)


def test_every_job_ran_in_a_slurm_job(slurm_study, local_study):
    workdir, log = slurm_study
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+) \(log: (\S+?)\)", log)
    assert submitted, log[-3000:]
    ids = [int(job_id) for job_id, _ in submitted]
    assert len(set(ids)) == len(ids)
    in_slurm = []
    for job_id, slurm_log in submitted:
        assert Path(slurm_log).name == f"{job_id}.log"
        in_slurm += rules_run_in(Path(slurm_log).read_text())
    # every job of the local run, `all` (the target, run by Snakemake itself) aside, ran inside one of them
    local = sorted(rule for rule in finished_rules(local_study[1]) if rule != "all")
    assert sorted(in_slurm) == local
    # short jobs went in groups: preparation, packing, shearing, post-processing
    assert len(ids) == 4 < len(in_slurm)


def test_shearing_ran_on_two_ranks_through_srun(slurm_study):
    workdir, log = slurm_study
    assert re.search(r"gsmtools\.dem\.launch --mpi 'srun --mpi=pmi2 --kill-on-bad-exit=1' --tasks 2 shear", log)
    with h5py.File(workdir / "results" / "runs" / SAMPLE / "shear.h5") as f:
        assert json.loads(f.attrs["summary"])["ranks"] == 2


def test_results_equal_the_local_run(slurm_study, local_study):
    workdir, _ = slurm_study
    local_study, _ = local_study
    files = sorted(p.relative_to(local_study) for p in (local_study / "results").rglob("*.h5"))
    assert len(files) == 5 + 4  # scenes, detections, contours, library, clumps of cobble; sample, pack, shear, analysis
    assert files == sorted(p.relative_to(workdir) for p in (workdir / "results").rglob("*.h5"))
    for rel in files:
        here, there = datasets(local_study / rel), datasets(workdir / rel)
        assert here.keys() == there.keys(), rel
        for name in here:
            np.testing.assert_array_equal(there[name], here[name], err_msg=f"{rel}:{name}")
