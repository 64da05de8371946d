"""Shared by the benchmarks (run from the repository root, so this folder is on ``sys.path``)."""

from __future__ import annotations

import json
from pathlib import Path


def save(out: Path, name: str, result: dict, markdown: str) -> None:
    """Write ``{name}.json`` and ``{name}.md`` into ``out`` and print the Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(result, indent=2))
    (out / f"{name}.md").write_text(markdown)
    print(markdown)

