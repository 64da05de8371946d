"""The code passes the linters, so that `make test` and CI lint too: `ruff check` with the settings
of pyproject.toml (and of workflow/scripts/ruff.toml for the Snakemake scripts), snakefmt over
the Snakefile and workflow/, and `snakemake --lint` (every rule names workflow/envs/gsmtools.yaml)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ("gsmtools", "tests", "bench", "workflow/scripts")
BIN = Path(sys.executable).parent


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=180)


@pytest.mark.skipif(importlib.util.find_spec("ruff") is None,
                    reason="ruff is not installed (it is in the test extra: pip install -e '.[test]')")
def test_ruff_finds_nothing():
    out = _run(sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", *PATHS)
    assert out.returncode == 0, f"ruff check {' '.join(PATHS)} (rc {out.returncode}):\n{out.stdout}{out.stderr}"


@pytest.mark.skipif(not (BIN / "snakefmt").exists(),
                    reason="snakefmt is not installed (it is in the test extra: pip install -e '.[test]')")
def test_snakefmt_would_change_nothing():
    out = _run(str(BIN / "snakefmt"), "--check", "--diff", "Snakefile", "workflow")
    assert out.returncode == 0, (f"snakefmt --check (rc {out.returncode}); run `snakefmt Snakefile workflow`:\n"
                                 f"{out.stdout[-4000:]}{out.stderr[-2000:]}")


def test_snakemake_lint_is_clean():
    out = _run(str(BIN / "snakemake"), "--lint", "--cores", "1")
    text = out.stdout + out.stderr
    assert out.returncode == 0 and "Congratulations, your workflow is in a good condition" in text, text[-4000:]
