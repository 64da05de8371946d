"""Fixture of the reliability tests: run a `gsm` verb in-process, with its exit status and stderr."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from gsmtools.cli import main


@pytest.fixture
def gsm(capsys) -> Callable[..., tuple[int, str]]:
    """``gsm(*args) -> (exit status, stderr)``; argparse's refusals (SystemExit) give their status too."""

    def run(*args) -> tuple[int, str]:
        capsys.readouterr()
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:
            status = exc.code
        return status, capsys.readouterr().err

    return run

