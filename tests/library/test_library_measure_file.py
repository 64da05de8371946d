"""Measuring outlines given as CSV or DXF."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from gsmtools.library.dxf import write_dxf
from gsmtools.library.measure_file import measure_outlines, read_outlines
from gsmtools.shapes.indexes import ShapeIndexSettings, measure


def _write_csv(path, named_contours):
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["contour_id", "x", "y"])
        for name, pts in named_contours:
            w.writerows([name, repr(float(x)), repr(float(y))] for x, y in pts)


def test_csv_outlines_keep_order_and_values(tmp_path, blobs):
    named = list(zip(["z", "a", "m"], blobs(3)))
    _write_csv(tmp_path / "o.csv", named)
    back = read_outlines(tmp_path / "o.csv")
    assert [n for n, _ in back] == ["z", "a", "m"]
    for (_, c), (_, b) in zip(named, back):
        np.testing.assert_array_equal(b, c)


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_measure_csv(tmp_path, blobs, suffix):
    contours = blobs(4)
    _write_csv(tmp_path / "o.csv", zip("abcd", contours))
    records = measure_outlines(tmp_path / "o.csv", tmp_path / f"out{suffix}")
    expected = measure(contours, ShapeIndexSettings())
    if suffix == ".csv":
        with (tmp_path / "out.csv").open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    else:
        rows = json.loads((tmp_path / "out.json").read_text())["records"]
    assert [r["contour_id"] for r in rows] == list("abcd") == [r["contour_id"] for r in records]
    for field in ("size", "EI", "AI", "Rg", "feret_min", "feret_max", "area", "perimeter"):
        np.testing.assert_array_equal([float(r[field]) for r in rows], expected[field])


def test_measure_dxf(tmp_path, blobs):
    contours = blobs(3)
    write_dxf(tmp_path / "o.dxf", contours, [7, 8, 9])
    records = measure_outlines(tmp_path / "o.dxf", tmp_path / "out.json")
    expected = measure(contours, ShapeIndexSettings())
    assert [r["contour_id"] for r in records] == ["7", "8", "9"]
    np.testing.assert_allclose([r["EI"] for r in records], expected["EI"], rtol=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("contour_id,x\n1,0\n", r"line 1: missing column\(s\) \['y'\]"),
        ("contour_id,x,y\na,0,0\na,1,zero\na,1,1\n", r"line 3: y = 'zero' is not a number"),
        ("contour_id,x,y\na,0,0\na,1,0\na,1,1\nb,0,0\nb,1,0\n", r"line 5: contour 'b' has 2 point"),
        ("contour_id,x,y\na,0,0\na,1,0\nb,0,0\nb,1,1\nb,0,1\na,1,1\n", r"line 7: contour_id 'a' reappears"),
        ("contour_id,x,y\na,0,0\na,inf,0\na,1,1\n", r"line 3: x = 'inf' is not finite"),
        ("contour_id,x,y\na,0\n", r"line 2: 2 fields"),
        ("", "empty file"),
        ("contour_id,x,y\n", "no closed outlines"),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, text, message):
    path = tmp_path / "bad_outlines.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match="bad_outlines.csv") as err:
        read_outlines(path)
    assert err.match(message)


def test_suffixes_are_checked(tmp_path):
    (tmp_path / "o.txt").write_text("")
    with pytest.raises(ValueError, match=r"o\.txt: outlines must be a \.dxf or \.csv"):
        read_outlines(tmp_path / "o.txt")
    with pytest.raises(ValueError, match=r"out\.xlsx: output must end in \.csv or \.json"):
        measure_outlines(tmp_path / "o.csv", tmp_path / "out.xlsx")
