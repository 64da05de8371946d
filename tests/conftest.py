"""Shared fixtures: the repository root and the demo config."""

from pathlib import Path

import pytest

from gsmtools.config import load_config

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture()
def demo_config() -> dict:
    """A fresh, validated copy of the demo study config."""
    return load_config(ROOT / "config" / "config.yaml")
