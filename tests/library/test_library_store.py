"""The shape library: validation, subsets, HDF5 round trip, building from a contours file."""

from __future__ import annotations

import dataclasses
import json

import h5py
import numpy as np
import pytest

from gsmtools.io.h5 import read_provenance
from gsmtools.library.store import (
    INDEX_FIELDS,
    RECORD_FIELDS,
    build_library,
    read_library,
    write_library,
)
from gsmtools.shapes.indexes import MEASURE_KEYS, ShapeIndexSettings, measure


def test_round_trip_is_exact(tmp_path, make_library):
    lib = make_library("cobble", n=7)
    path = tmp_path / "library" / "cobble.h5"
    write_library(path, lib, {"seed": 3})
    back = read_library(path)
    assert back.material == "cobble" and back.library_name == "L_C"
    assert len(back.contours) == 7
    for a, b in zip(lib.contours, back.contours):
        np.testing.assert_array_equal(a, b)
    for name in RECORD_FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(lib, name))
        assert getattr(back, name).dtype == getattr(lib, name).dtype
    with h5py.File(path) as f:
        assert f.attrs["library_name"] == "L_C"
        assert read_provenance(f) == {"seed": 3}
        for name in RECORD_FIELDS:
            assert "unit" in f["records"][name].attrs and f["records"][name].attrs["description"]
        assert f["records/size"].attrs["unit"] == "mm"


def test_the_library_is_named_as_its_builder_says(tmp_path, write_contours_file, blobs):
    """The name is the config's materials.<material>.library, nothing derived from the material's name."""
    src = tmp_path / "gravel.h5"
    write_contours_file(src, blobs(2), material="gravel")
    build_library(src, tmp_path / "L.h5", ShapeIndexSettings(), "L_G", {})
    assert read_library(tmp_path / "L.h5").library_name == "L_G"


def test_arrays_are_read_only_copies(make_library):
    lib = make_library(n=3)
    with pytest.raises(ValueError):
        lib.EI[0] = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        lib.material = "sand"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"EI": np.ones(4)}, "EI has shape"),
        ({"Rg": np.array([0.1, np.nan, 0.0])}, "non-finite"),
        ({"number": np.array([1, 1, 2])}, "not unique"),
        ({"bbox_px": np.zeros((3, 3))}, "bbox_px has shape"),
        ({"contours": [np.zeros((2, 2))] * 3}, "contour 0"),
    ],
)
def test_validation(make_library, change, message):
    lib = make_library(n=3)
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(lib, **change)


def test_subset_keeps_records_in_given_order(make_library):
    lib = make_library(n=6)
    sub = lib.subset([4, 1])
    np.testing.assert_array_equal(sub.number, lib.number[[4, 1]])
    np.testing.assert_array_equal(sub.contours[0], lib.contours[4])
    np.testing.assert_array_equal(sub.bbox_px, lib.bbox_px[[4, 1]])
    assert len(lib.subset([])) == 0


def test_build_library_measures_every_contour(tmp_path, write_contours_file, blobs):
    contours = blobs(5)
    src = tmp_path / "contours" / "sand.h5"
    write_contours_file(src, contours, material="sand")
    settings = ShapeIndexSettings()
    lib = build_library(src, tmp_path / "library" / "sand.h5", settings, "L_F", {"k": 1})
    expected = measure(contours, settings)
    back = read_library(tmp_path / "library" / "sand.h5")
    assert back.library_name == "L_F"
    np.testing.assert_array_equal(back.number, np.arange(5))
    for name in ("size", "EI", "AI", "Rg", "feret_min", "feret_max", "area", "perimeter"):
        np.testing.assert_array_equal(getattr(back, name), expected[name])
        np.testing.assert_array_equal(getattr(lib, name), expected[name])
    np.testing.assert_array_equal(back.confidence, np.linspace(0.5, 1.0, 5))
    assert back.source[3] == "scenes.h5#scene=1"
    with h5py.File(tmp_path / "library" / "sand.h5") as f:
        assert json.loads(f.attrs["shape_index_settings"]) == dataclasses.asdict(settings)
        assert f.attrs["contours_file"] == str(src)


def test_build_library_keeps_chosen_classes(tmp_path, write_contours_file, blobs):
    src = tmp_path / "ballast.h5"
    write_contours_file(src, blobs(4), classes=["coarse", "sand", "coarse", "sand"])
    lib = build_library(src, tmp_path / "L.h5", ShapeIndexSettings(), "L_C", {}, classes={"coarse"})
    np.testing.assert_array_equal(lib.number, [0, 2])


def test_empty_library_names_the_input(tmp_path, write_contours_file, blobs):
    src = tmp_path / "cobble.h5"
    write_contours_file(src, [], material="cobble")
    with pytest.raises(ValueError, match="cobble.h5"):
        build_library(src, tmp_path / "L.h5", ShapeIndexSettings(), "L_C", {})
    write_contours_file(src, blobs(2), material="cobble", classes=["sand", "sand"])
    with pytest.raises(ValueError, match=r"cobble\.h5.*class \['coarse'\]"):
        build_library(src, tmp_path / "L.h5", ShapeIndexSettings(), "L_C", {}, classes={"coarse"})
    assert not (tmp_path / "L.h5").exists()


def test_record_fields_cover_every_measured_index():
    assert set(INDEX_FIELDS) == set(MEASURE_KEYS)
