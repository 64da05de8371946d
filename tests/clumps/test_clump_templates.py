"""Clump templates: mass properties, placement, HDF5 round trip, atomic writes, the stage."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

import gsmtools.clumps.templates as templates_mod
from gsmtools.clumps.build import draw_templates, make_clumps
from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.clumps.templates import RECORD_FIELDS, ClumpTemplates, build_templates, read_templates, write_templates
from gsmtools.io.h5 import write_ragged
from gsmtools.report.clump_errors import LIBRARY_COLOURS, clump_error_figure
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

from png_checks import colour_mask, pixels


def _shapes() -> list[np.ndarray]:
    t = 2 * np.pi * np.arange(2000) / 2000
    circle = np.column_stack([np.cos(t), np.sin(t)]) * 4.0
    ellipse = np.column_stack([2 * np.cos(t), np.sin(t)]) * 3.0 + [10.0, 0.0]
    square = np.array([[0, 0], [5, 0], [5, 5], [0, 5]], dtype=float)
    return [circle, ellipse, square]


TOL = ShapeTolerance(max_ei_error=0.03, max_hausdorff=0.05, min_area_iou=0.9)


@pytest.fixture(scope="module")
def templates() -> ClumpTemplates:
    shapes = _shapes()
    ref = measure(shapes)
    return build_templates(shapes, [4, 7, 9], ref, TOL, 30, ShapeIndexSettings(), "sand", "L_F")


def test_build(templates):
    assert len(templates) == 3
    assert templates.n_discs[0] == 1 and templates.n_discs[1] > 1
    assert (templates.area_iou >= 0.9).all() and (templates.hausdorff <= 0.05).all()
    assert (np.abs(templates.EI - templates.EI_ref) <= 0.03 + 2e-3).all()  # fit's EI vs measure()'s: resampling
    assert templates.converged.tolist() == [1, 1, 1]
    np.testing.assert_allclose(templates.EI[0], 1.0, atol=1e-3)
    np.testing.assert_allclose(templates.EI_ref[1], 0.5, atol=1e-3)
    for o in templates.outlines:  # normalised frame: area pi/4, centroid 0
        x, y = o.T
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(np.pi / 4)
    with pytest.raises(ValueError):
        templates.discs[0][0, 0] = 1.0


def test_disc_template_mass_properties(templates):
    r, rho = 0.004, 2600.0
    mass, inertia = templates.mass_properties(0, 2 * r, rho)
    assert mass == pytest.approx(rho * np.pi * r**2, rel=1e-12)
    assert inertia == pytest.approx(rho * np.pi * r**4 / 2, rel=1e-3)


def test_square_mass_properties(templates):
    side = 0.01  # m
    mass, inertia = templates.mass_properties(2, side * np.sqrt(4 / np.pi), 2600.0)
    assert mass == pytest.approx(2600.0 * side**2)
    assert inertia == pytest.approx(2600.0 * side**4 / 6)


def test_scaled_rotates_about_the_centroid(templates):
    base = templates.scaled(1, 0.01, 0.0)
    np.testing.assert_allclose(base, templates.discs[1] * 0.01)
    turned = templates.scaled(1, 0.01, 1.1)
    np.testing.assert_allclose(np.hypot(*turned[:, :2].T), np.hypot(*base[:, :2].T))
    np.testing.assert_allclose(turned[:, 2], base[:, 2])
    c, s = np.cos(1.1), np.sin(1.1)
    np.testing.assert_allclose(turned[:, 0], c * base[:, 0] - s * base[:, 1])
    pair = np.diff(turned[:2, :2], axis=0)
    assert np.hypot(*pair[0]) == pytest.approx(np.hypot(*np.diff(base[:2, :2], axis=0)[0]))


def test_round_trip(tmp_path, templates):
    write_templates(tmp_path / "c.h5", templates, {"clumps": {"min_area_iou": 0.9}})
    back = read_templates(tmp_path / "c.h5")
    assert (back.material, back.library_name, back.tolerance, back.max_discs) == ("sand", "L_F", TOL, 30)
    assert back.discs_only is False
    for a, b in zip(templates.discs + templates.outlines, back.discs + back.outlines, strict=True):
        np.testing.assert_array_equal(a, b)
    for name in RECORD_FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(templates, name))
    with h5py.File(tmp_path / "c.h5") as f:
        assert f["records/polar_moment"].attrs["unit"] == "d_eq^4"
        assert f["records/hausdorff"].attrs["unit"] == "d_eq"
        assert f.attrs["max_hausdorff"] == 0.05
        assert f["discs/offsets"][-1] == len(f["discs/xyr"])


def test_failed_write_leaves_no_file(tmp_path, templates, monkeypatch):
    def half(group, items, unit="mm"):
        group.create_dataset("points", data=np.zeros((3, 2)))
        raise RuntimeError("boom")

    monkeypatch.setattr(templates_mod, "write_ragged", half)
    with pytest.raises(RuntimeError):
        write_templates(tmp_path / "c.h5", templates, {})
    assert list(tmp_path.iterdir()) == []


def test_validation(templates):
    with pytest.raises(ValueError):
        ClumpTemplates(**{**templates.__dict__, "n_discs": np.array([1, 1, 1])})
    with pytest.raises(ValueError):
        ClumpTemplates(**{**templates.__dict__, "number": np.array([1, 1, 2])})


def test_make_clumps_and_draw(tmp_path):
    shapes = _shapes()
    ref = measure(shapes)
    lib = tmp_path / "sand.h5"
    with h5py.File(lib, "w") as f:  # the minimum of a library file that read_library needs
        f.attrs["material"] = "sand"
        f.attrs["library_name"] = "L_F"
        write_ragged(f.create_group("contours"), shapes)
        rec = f.create_group("records")
        rec["number"] = np.arange(3)
        for key in ("size", "feret_min", "feret_max", "area", "perimeter", "EI", "AI", "Rg"):
            rec[key] = ref[key]
        rec.create_dataset("source", data=np.array(["a"] * 3, dtype=object), dtype=h5py.string_dtype())
        rec["bbox_px"] = np.zeros((3, 4), dtype=np.int64)
        rec["confidence"] = np.ones(3)
    out = make_clumps(lib, tmp_path / "clumps.h5", TOL, 20, {})
    assert out.library_name == "L_F"
    assert read_templates(tmp_path / "clumps.h5").n_discs.tolist() == out.n_discs.tolist()
    draw_templates(tmp_path / "c.png", out)
    image = pixels(tmp_path / "c.png")
    assert colour_mask(image, "0.9").sum() > 500  # the bodies' outlines, filled
    assert colour_mask(image, "tab:blue", tol=0.1).sum() >= 20  # their discs
    discs = make_clumps(lib, tmp_path / "discs.h5", TOL, 20, {}, discs_only=True)
    assert discs.n_discs.tolist() == [1, 1, 1] and read_templates(tmp_path / "discs.h5").discs_only
    assert discs.hausdorff[1] > 0.05  # the ellipse as a disc: its error is measured and stored
    clump_error_figure([out, discs], tmp_path / "errors.png")
    image = pixels(tmp_path / "errors.png")
    for colour in LIBRARY_COLOURS[:2]:  # both clump files' distributions are drawn
        assert colour_mask(image, colour, tol=0.1).sum() > 100, colour
