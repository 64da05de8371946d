"""Rows 12-14 of issue 15: `gsm shapes measure` on crossing outlines and on damaged or unusual DXF files."""

import json
import logging

import ezdxf
import numpy as np
import pytest

from gsmtools.shapes.polygon import Polygon, crossing_edges, signed_area

from cli_run import files_in

# A bow tie: edge 0 (A -> B) crosses edge 2 (C -> D) at (1, 0.75). Its lobes are triangles of 4.5
# (X, B, C) and 0.5 (D, A, X), turning opposite ways: the shoelace formula gives 4.5 - 0.5 = 4.0, not 5.0.
BOW_TIE = np.array([[0.0, 0.0], [4.0, 3.0], [4.0, 0.0], [0.0, 1.0]])
SQUARE = np.array([[10.0, 0.0], [14.0, 0.0], [14.0, 4.0], [10.0, 4.0]])


def measure(gsm, tmp_path, name):
    before = files_in(tmp_path)
    status, err = gsm("shapes", "measure", tmp_path / name, "--out", tmp_path / "out.json")
    if status != 0:
        assert files_in(tmp_path) == before  # neither the output nor a temporary file
        assert "Traceback" not in err and err.startswith("gsm shapes measure: error: ")
    return status, err


def test_row12_a_bow_tie_is_refused_naming_the_contour(gsm, tmp_path):
    assert abs(signed_area(BOW_TIE)) == pytest.approx(4.0)  # what was measured before: the lobes' difference
    assert crossing_edges(BOW_TIE) == (0, 2)
    with pytest.raises(ValueError, match="crosses itself"):
        Polygon(BOW_TIE)
    rows = [f"{cid},{x},{y}" for cid, xy in (("ok", SQUARE), ("bow", BOW_TIE)) for x, y in xy]
    (tmp_path / "outlines.csv").write_text("contour_id,x,y\n" + "\n".join(rows) + "\n")
    status, err = measure(gsm, tmp_path, "outlines.csv")
    assert status == 2
    assert ("outlines.csv: contour 'bow': outline crosses itself (edge 0 from vertex 0 at x=0, y=0 crosses edge 2)"
            in err)


def test_row12_a_bow_tie_in_a_dxf_names_its_handle(gsm, tmp_path):
    doc = ezdxf.new("R2010", units=4)  # mm
    handle = doc.modelspace().add_lwpolyline(BOW_TIE.tolist(), close=True).dxf.handle
    doc.saveas(tmp_path / "bow.dxf")
    status, err = measure(gsm, tmp_path, "bow.dxf")
    assert status == 2 and f"contour '#{handle}': outline crosses itself" in err


def _square_dxf(path):
    doc = ezdxf.new("R2010", units=4)  # mm
    doc.modelspace().add_lwpolyline(SQUARE.tolist(), close=True)
    doc.saveas(path)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "cut in a section"])
def test_row13_a_garbage_or_truncated_dxf_is_an_error_naming_the_file(gsm, tmp_path, damage):
    _square_dxf(tmp_path / "good.dxf")
    data = (tmp_path / "good.dxf").read_bytes()
    (tmp_path / "good.dxf").unlink()
    bad = {"garbage": bytes(range(256)) * 64, "truncated": data[: len(data) // 2], "empty": b"",
           "cut in a section": data[: int(0.9 * len(data))]}[damage]
    (tmp_path / "drawing.dxf").write_bytes(bad)
    status, err = measure(gsm, tmp_path, "drawing.dxf")
    assert status == 2 and "drawing.dxf is not a readable DXF file" in err and "export it again" in err


def test_row14_a_two_point_closed_polyline_is_an_error_naming_its_handle(gsm, tmp_path):
    doc = ezdxf.new("R2010", units=4)  # mm
    msp = doc.modelspace()
    msp.add_lwpolyline(SQUARE.tolist(), close=True)
    handle = msp.add_lwpolyline([(0, 0), (5, 5)], close=True).dxf.handle
    doc.saveas(tmp_path / "two.dxf")
    status, err = measure(gsm, tmp_path, "two.dxf")
    assert status == 2
    assert f"two.dxf: closed LWPOLYLINE #{handle} has 2 point(s); an outline needs at least 3" in err


def test_row14_open_polylines_circles_and_others_are_skipped_and_reported(gsm, tmp_path, caplog):
    doc = ezdxf.new("R2010", units=4)  # mm
    msp = doc.modelspace()
    square = msp.add_lwpolyline(SQUARE.tolist(), close=True).dxf.handle
    open_line = msp.add_lwpolyline(BOW_TIE.tolist(), close=False).dxf.handle  # open: not an outline, not refused
    circles = [msp.add_circle((20, 20), r).dxf.handle for r in (1, 2)]
    poly3d = msp.add_polyline3d([(0, 0, 0), (1, 0, 1), (1, 1, 2)], close=True).dxf.handle
    arc = msp.add_lwpolyline([(30, 0, 0), (34, 0, 1), (34, 4, 0), (30, 4, 0)], format="xyb", close=True).dxf.handle
    doc.saveas(tmp_path / "mixed.dxf")
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        status, err = measure(gsm, tmp_path, "mixed.dxf")
    assert status == 0, err
    records = json.loads((tmp_path / "out.json").read_text())["records"]
    assert [r["contour_id"] for r in records] == [f"#{square}", f"#{arc}"]
    assert records[0]["area"] == pytest.approx(16.0)
    skipped = next(r.getMessage() for r in caplog.records if "skipped" in r.getMessage())
    assert "skipped 4 entities that are not closed polylines" in skipped
    assert f"1 open LWPOLYLINE (#{open_line})" in skipped
    assert f"2 CIRCLE (#{circles[0]}, #{circles[1]})" in skipped and f"1 3D POLYLINE (#{poly3d})" in skipped
    assert any(f"arc segments (bulges) of #{arc} read as straight edges" in r.getMessage() for r in caplog.records)
