"""Shared by the benchmarks (run from the repository root, so this folder is on ``sys.path``)."""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path


def save(out: Path, name: str, result: dict, markdown: str) -> None:
    """Write ``{name}.json`` and ``{name}.md`` into ``out`` and print the Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(result, indent=2))
    (out / f"{name}.md").write_text(markdown)
    print(markdown)


def canonical_sha256(obj) -> str:
    """SHA-256 (hex) of ``obj`` as canonical JSON: keys sorted, a value JSON lacks written as its str."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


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


def run_digest(cfg: dict, sample: str) -> str:
    """SHA-256 of what a run of ``sample`` depends on: the root seed, the sample, its materials, and
    the recognition, shape, clump, DEM and analysis settings, the sand's clump settings only for
    a sample with sand. A run stays valid when a setting it never used changes (the sand's clumps
    for SC0B), and is to be run again when one it used does."""
    spec = cfg["samples"][sample]
    sand = spec["sand_content_percent"] > 0
    used = {spec["coarse"]} | ({m for m, v in cfg["materials"].items() if v["class"] == "sand"} if sand else set())
    clumps = {k: v for k, v in cfg["clumps"].items() if sand or not (k.endswith("_sand") or k == "sand_as_discs")}
    relevant = {"seed": cfg["study"]["seed"], "sample": spec, "materials": {m: cfg["materials"][m] for m in used},
                "clumps": clumps, **{k: cfg[k] for k in ("contours", "recognition", "shapes", "library", "dem",
                                                        "analysis")}}
    return canonical_sha256(relevant)
