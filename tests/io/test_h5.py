"""Atomic writes leave nothing behind on failure; ragged arrays round-trip exactly."""

import h5py
import numpy as np
import pytest

from gsmtools import __version__
from gsmtools.io.atomic import atomic_path
from gsmtools.io.h5 import atomic_h5, read_provenance, read_ragged, write_ragged


def test_ragged_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    items = [rng.normal(size=(n, 2)) for n in (3, 17, 256)]
    path = tmp_path / "r.h5"
    with atomic_h5(path, {"shapes": {"n": 3}}) as f:
        write_ragged(f.create_group("contours"), items)
    with h5py.File(path) as f:
        back = read_ragged(f["contours"])
        assert read_provenance(f) == {"shapes": {"n": 3}}
        assert f.attrs["gsmtools_version"] == __version__
    assert len(back) == 3 and all(np.array_equal(a, b) for a, b in zip(items, back))


def test_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "out.h5"
    with pytest.raises(RuntimeError):
        with atomic_h5(path) as f:
            f["x"] = np.arange(3)
            raise RuntimeError("writer crashed")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_previous_file(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with pytest.raises(KeyError):
        with atomic_path(path) as tmp:
            tmp.write_text("half")
            raise KeyError("boom")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
