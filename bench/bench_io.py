"""Shared by the benchmarks (run from the repository root, so this folder is on ``sys.path``)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from gsmtools.run_digest import canonical_sha256


def save(out: Path, name: str, result: dict, markdown: str) -> None:
    """Write ``{name}.json`` and ``{name}.md`` into ``out`` and print the Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(result, indent=2))
    (out / f"{name}.md").write_text(markdown)
    print(markdown)


def provenance(cfg: dict) -> dict:
    """Where a result came from: the repository's commit (with ``+dirty`` for uncommitted changes)
    and the SHA-256 of the config as canonical JSON, so a table can be traced to its inputs."""
    repo = Path(__file__).resolve().parent.parent
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, check=False).stdout.strip()
    commit = git("rev-parse", "HEAD") or "unknown"
    if git("status", "--porcelain", "--untracked-files=no"):
        commit += "+dirty"
    return {"commit": commit, "config_sha256": canonical_sha256(cfg)}
