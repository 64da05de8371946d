"""Fixture of the reliability tests: run a `gsm` verb in-process, with its exit status and stderr."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from gsmtools.cli import main


@pytest.fixture
def gsm(capsys) -> Callable[..., tuple[int, str]]:
    """``gsm(*args) -> (exit status, stderr)``, stdout kept in ``gsm.out``; argparse's refusals (SystemExit)
    give their status too."""

    def run(*args) -> tuple[int, str]:
        capsys.readouterr()
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:
            status = exc.code
        captured = capsys.readouterr()
        run.out = captured.out
        return status, captured.err

    return run



@pytest.fixture(scope="session")
def tiny_stage(tmp_path_factory, repo_root):
    """The tiny DEM sample of :mod:`dem_stage`, packed (about 20 s)."""
    from dem_stage import make_tiny_stage

    return make_tiny_stage(tmp_path_factory.mktemp("dem"), repo_root)


@pytest.fixture(scope="session")
def sheared(tiny_stage):
    """History of the tiny sample's shearing on one rank, uninterrupted (checkpoints written on the way)."""
    from dem_stage import driver, history

    out = tiny_stage.folder / "shear.h5"
    run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, tiny_stage.folder / "ck-shear")
    assert run.returncode == 0, run.stderr[-3000:]
    return history(out)
