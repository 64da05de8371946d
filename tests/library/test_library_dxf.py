"""DXF export and import of contours."""

from __future__ import annotations

import ezdxf
import numpy as np
import pytest

from gsmtools.library.dxf import APPID, read_dxf, write_dxf


def test_round_trip_within_a_micrometre(tmp_path, blobs):
    contours = [c * 1e3 for c in blobs(6)]  # up to metres, to test the precision of large coordinates
    write_dxf(tmp_path / "p.dxf", contours, [10, 11, 12, 13, 14, 15], layer="L_C")
    back = read_dxf(tmp_path / "p.dxf")
    assert [name for name, _ in back] == ["10", "11", "12", "13", "14", "15"]
    for c, (_, pts) in zip(contours, back):
        assert pts.shape == c.shape
        assert np.abs(pts - c).max() <= 1e-6


def test_file_read_by_ezdxf_directly(tmp_path, blobs):
    contours = blobs(3)
    write_dxf(tmp_path / "p.dxf", contours, ["a", "b", "c"], layer="L_B")
    doc = ezdxf.readfile(tmp_path / "p.dxf")
    assert doc.header["$INSUNITS"] == 4
    polys = list(doc.modelspace().query("LWPOLYLINE"))
    assert len(polys) == 3
    for poly, c, name in zip(polys, contours, "abc"):
        assert poly.closed
        assert poly.dxf.layer == "L_B"
        assert poly.get_xdata(APPID)[0].value == name
        assert np.abs(np.array(poly.get_points("xy")) - c).max() <= 1e-6


def test_reads_polylines_from_other_software(tmp_path):
    doc = ezdxf.new("R2000", units=5)  # centimetres
    msp = doc.modelspace()
    msp.add_polyline2d([(0, 0), (1, 0), (1, 1), (0, 0)], close=True)
    msp.add_lwpolyline([(0, 0), (2, 0), (2, 2)], close=False)  # open: not an outline
    msp.add_line((0, 0), (5, 5))
    doc.saveas(tmp_path / "cad.dxf")
    (name, pts), = read_dxf(tmp_path / "cad.dxf")
    assert name.startswith("#")
    np.testing.assert_allclose(pts, [[0, 0], [10, 0], [10, 10]])


def test_write_rejects_bad_input(tmp_path):
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    with pytest.raises(ValueError, match="2 names for 1 contours"):
        write_dxf(tmp_path / "p.dxf", [square], ["a", "b"])
    with pytest.raises(ValueError, match="contour b"):
        write_dxf(tmp_path / "p.dxf", [square, square[:2]], ["a", "b"])
    assert not (tmp_path / "p.dxf").exists()
