"""Fixtures of the analysis tests."""

from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "analysis"


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261215)


@pytest.fixture()
def tiny_run() -> Path:
    """Two frames of a real shearing run file: the packed start and the end (3 % strain).

    Cut from ``results/runs/T10C/shear.h5`` of the tiny study of tests/workflow/test_dag.py
    (cobble, SC 10 %, 0.04 m x 0.08 m box, 196 bodies) sheared to 3 % at 5 /s: frames 0000
    and 0006 of that file (renumbered 0000, 0001), with its history and root attributes.
    """
    return DATA / "T10C_shear.h5"
