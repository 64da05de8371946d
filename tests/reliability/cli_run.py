"""What the reliability tests look at after a refused run: every file a folder holds."""

from __future__ import annotations

from pathlib import Path


def files_in(folder: Path) -> set[str]:
    """Names of every file under ``folder``, hidden ones (a writer's temporary files) included."""
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
