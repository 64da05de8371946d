"""A writer that fails part way leaves no output file (and no temporary file) behind."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

import gsmtools.library.measure_file as measure_file
import gsmtools.library.store as store
from gsmtools.library.draw import draw_selection
from gsmtools.library.dxf import write_dxf
from gsmtools.library.measure_file import measure_outlines
from gsmtools.library.stats import library_stats, plot_fig11


class Boom(RuntimeError):
    pass


def _fail(*args, **kwargs):
    raise Boom


def _only(tmp_path, name):
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_library_write(tmp_path, make_library, monkeypatch):
    lib = make_library(n=3)

    def half(group, items, unit="mm"):  # writes part of the file, then dies
        group.create_dataset("points", data=np.zeros((3, 2)))
        raise Boom

    monkeypatch.setattr(store, "write_ragged", half)
    with pytest.raises(Boom):
        store.write_library(tmp_path / "L.h5", lib, {})
    assert list(tmp_path.iterdir()) == []


def test_library_write_keeps_previous_file(tmp_path, make_library, monkeypatch):
    store.write_library(tmp_path / "L.h5", make_library(n=2), {})
    before = (tmp_path / "L.h5").read_bytes()
    monkeypatch.setattr(store, "write_ragged", _fail)
    with pytest.raises(Boom):
        store.write_library(tmp_path / "L.h5", make_library(n=3), {})
    assert (tmp_path / "L.h5").read_bytes() == before
    _only(tmp_path, "L.h5")


def test_dxf_write(tmp_path, blobs, monkeypatch):
    import ezdxf.document

    def half(self, filename, *args, **kwargs):
        Path(filename).write_text("0\nSECTION\n")
        raise Boom

    monkeypatch.setattr(ezdxf.document.Drawing, "saveas", half)
    with pytest.raises(Boom):
        write_dxf(tmp_path / "p.dxf", blobs(2), [1, 2])
    assert list(tmp_path.iterdir()) == []


def test_png_writes(tmp_path, make_library, monkeypatch):
    lib = make_library(n=4)
    stats = library_stats([lib])

    def half(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG")
        raise Boom

    monkeypatch.setattr(Figure, "savefig", half)
    with pytest.raises(Boom):
        draw_selection(tmp_path / "sel.png", lib, [0, 1])
    with pytest.raises(Boom):
        plot_fig11(tmp_path / "fig.png", stats)
    assert list(tmp_path.iterdir()) == []


def test_measure_output(tmp_path, monkeypatch):
    (tmp_path / "o.csv").write_text("contour_id,x,y\na,0,0\na,1,0\na,1,1\na,0,1\n")
    monkeypatch.setattr(measure_file.json, "dumps", _fail)
    with pytest.raises(Boom):
        measure_outlines(tmp_path / "o.csv", tmp_path / "out.json")
    _only(tmp_path, "o.csv")
