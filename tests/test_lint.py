"""The code passes the linter: `ruff check` with the settings of pyproject.toml (and of
workflow/scripts/ruff.toml for the Snakemake scripts), so that `make test` and CI lint too."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ("gsmtools", "tests", "bench", "workflow/scripts")


@pytest.mark.skipif(importlib.util.find_spec("ruff") is None,
                    reason="ruff is not installed (it is in the test extra: pip install -e '.[test]')")
def test_ruff_finds_nothing():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", *PATHS],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, f"ruff check {' '.join(PATHS)} (rc {out.returncode}):\n{out.stdout}{out.stderr}"
