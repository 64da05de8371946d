"""Range parsing, selection by ranges, and the query command."""

from __future__ import annotations

import math

import ezdxf
import numpy as np
import pytest

from gsmtools.library.query import parse_range, query_library, select
from gsmtools.library.store import write_library


@pytest.mark.parametrize(
    ("text", "expected"),
    [("0.7:0.9", (0.7, 0.9)), (":0.2", (-math.inf, 0.2)), ("5:", (5.0, math.inf)), (" 1e-3 : 2 ", (1e-3, 2.0)),
     ("0.5:0.5", (0.5, 0.5))],
)
def test_parse_range(text, expected):
    assert parse_range(text) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [("0.8", "LO:HI"), ("1:2:3", "LO:HI"), (":", "no bound"), ("a:1", "'a' is not a number"),
     ("0.9:0.7", "lower bound 0.9 is above upper bound 0.7"), ("nan:1", "NaN")],
)
def test_parse_range_rejects(text, message):
    with pytest.raises(ValueError, match=message):
        parse_range(text)


@pytest.fixture
def known(make_library):
    return make_library(
        EI=np.array([0.5, 0.7, 0.8, 0.9, 1.0]),
        AI=np.array([0.30, 0.20, 0.10, 0.05, 0.0]),
        size=np.array([2.0, 4.0, 6.0, 8.0, 10.0]),
    )


def test_select_inclusive_bounds(known):
    np.testing.assert_array_equal(select(known, {"EI": (0.7, 0.9)}), [1, 2, 3])


def test_select_open_ends(known):
    np.testing.assert_array_equal(select(known, {"AI": parse_range(":0.1")}), [2, 3, 4])
    np.testing.assert_array_equal(select(known, {"size": parse_range("8:")}), [3, 4])
    np.testing.assert_array_equal(select(known, {"size": (None, 4.0)}), [0, 1])
    np.testing.assert_array_equal(select(known, {}), np.arange(5))


def test_select_all_ranges_must_hold(known):
    np.testing.assert_array_equal(select(known, {"EI": (0.7, 1.0), "size": (0.0, 6.0)}), [1, 2])
    assert len(select(known, {"EI": (0.95, 1.0), "AI": (0.1, 1.0)})) == 0


def test_select_unknown_field_lists_allowed(known):
    with pytest.raises(ValueError, match=r"\['colour'\].*'size', 'feret_min'.*'Rg'"):
        select(known, {"colour": (0, 1)})


def test_query_library_exports_selection(tmp_path, known):
    write_library(tmp_path / "ballast.h5", known, {})
    sub = query_library(tmp_path / "ballast.h5", {"EI": "0.7:0.9"}, tmp_path / "sel.dxf", tmp_path / "sel.png")
    np.testing.assert_array_equal(sub.number, known.number[[1, 2, 3]])
    assert (tmp_path / "sel.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    polys = list(ezdxf.readfile(tmp_path / "sel.dxf").modelspace().query("LWPOLYLINE"))
    assert [p.get_xdata("GSMTOOLS")[0].value for p in polys] == [str(n) for n in sub.number]
    assert {p.dxf.layer for p in polys} == {"L_B"}


def test_query_library_empty_selection_names_ranges(tmp_path, known):
    write_library(tmp_path / "ballast.h5", known, {})
    with pytest.raises(ValueError, match=r"ballast\.h5: no record has EI=0\.95:, AI=0\.1:"):
        query_library(tmp_path / "ballast.h5", {"EI": "0.95:", "AI": "0.1:"}, tmp_path / "sel.dxf")
    assert not (tmp_path / "sel.dxf").exists()
