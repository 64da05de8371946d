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


def library_parser(description: str, tolerances: tuple[float, ...], max_discs: int):
    """Arguments of the benchmarks that sweep clump tolerances over shape libraries."""
    import argparse

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--library", type=Path, nargs="+", required=True)
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--tolerances", type=float, nargs="+", default=list(tolerances))
    parser.add_argument("--max-discs", type=int, default=max_discs)
    return parser
