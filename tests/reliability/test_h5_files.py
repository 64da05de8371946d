"""Row 15 of issue 15: empty, cut-short or partial HDF5 contours and library files name the file and what is missing."""

import h5py
import numpy as np
import pytest

from gsmtools.io.h5 import atomic_h5, write_ragged
from gsmtools.library.store import RECORD_FIELDS

from cli_run import files_in

SQUARE = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])


def refused(gsm, tmp_path, *args):
    before = files_in(tmp_path)
    status, err = gsm(*args)
    assert status == 2 and files_in(tmp_path) == before
    assert "Traceback" not in err and ": error: " in err
    return err


@pytest.fixture
def config(repo_root):
    return repo_root / "config" / "config.yaml"


def test_row15_an_empty_or_cut_short_contours_file(gsm, tmp_path, config):
    (tmp_path / "contours.h5").write_bytes(b"")
    err = refused(gsm, tmp_path, "library", "build", tmp_path / "contours.h5", "--out", tmp_path / "lib.h5",
                  "--config", config)
    assert "contours.h5 is not a readable HDF5 contours or library file" in err and "cut short" in err
    with atomic_h5(tmp_path / "whole.h5") as f:
        f.attrs["material"] = "ballast"
        write_ragged(f.create_group("contours"), [SQUARE] * 50)
    data = (tmp_path / "whole.h5").read_bytes()
    (tmp_path / "whole.h5").unlink()
    (tmp_path / "contours.h5").write_bytes(data[: len(data) // 2])
    err = refused(gsm, tmp_path, "library", "build", tmp_path / "contours.h5", "--out", tmp_path / "lib.h5",
                  "--config", config)
    assert "contours.h5 is not a readable HDF5" in err


def test_row15_a_partial_contours_file_names_the_missing_groups(gsm, tmp_path, config):
    """Contours but no records (a writer stopped midway, or another program's file)."""
    with h5py.File(tmp_path / "contours.h5", "w") as f:
        f.attrs["material"] = "ballast"
        write_ragged(f.create_group("contours"), [SQUARE])
    err = refused(gsm, tmp_path, "library", "build", tmp_path / "contours.h5", "--out", tmp_path / "lib.h5",
                  "--config", config)
    assert "contours.h5: this contours file has no group or dataset 'records/class'" in err
    assert "'records/confidence'" in err and "'contours/points'" not in err


def test_row15_a_partial_library_names_the_missing_groups(gsm, tmp_path):
    with h5py.File(tmp_path / "lib.h5", "w") as f:
        f.attrs["material"] = "ballast"
        write_ragged(f.create_group("contours"), [SQUARE])
        f.create_dataset("records/number", data=[0])
    for args in (("library", "query", tmp_path / "lib.h5", "--ei", "0:1"),
                 ("library", "stats", tmp_path / "lib.h5", "--png", tmp_path / "f.png", "--json", tmp_path / "s.json")):
        err = refused(gsm, tmp_path, *args)
        assert "lib.h5: this shape library has no group or dataset 'records/size'" in err
        assert all(f"'records/{name}'" in err for name in RECORD_FIELDS if name != "number")
    with h5py.File(tmp_path / "empty.h5", "w"):
        pass
    err = refused(gsm, tmp_path, "library", "query", tmp_path / "empty.h5")
    assert "'contours/points'" in err and "attribute 'material'" in err
