"""Clumps driven by shape error: analytic shapes keep EI, corners and area within the tolerances."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from gsmtools.clumps.discs import normalise, outer_outline
from gsmtools.clumps.fit import fit_clump
from gsmtools.clumps.shape_error import ShapeTarget, ShapeTolerance
from gsmtools.clumps.templates import build_templates
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

TOL = ShapeTolerance(max_ei_error=0.03, max_hausdorff=0.05, min_area_iou=0.9)
SETTINGS = ShapeIndexSettings()


def _ellipse(a: float, b: float, n: int = 720) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


SQUARE = np.array([[0, 0], [6, 0], [6, 6], [0, 6]], dtype=float) + [20.0, -3.0]  # mm, off the origin
L_SHAPE = np.array([[0, 0], [6, 0], [6, 2], [2, 2], [2, 6], [0, 6]], dtype=float)  # legs 2 wide, notch 4 x 4


def _d_eq(polygon: np.ndarray) -> float:
    x, y = polygon.T
    return float(np.sqrt(4 * abs(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) / np.pi))


def _within(fit, tol: ShapeTolerance = TOL) -> None:
    e = fit.error
    assert fit.converged
    assert e.ei_error <= tol.max_ei_error and e.hausdorff <= tol.max_hausdorff and e.area_iou >= tol.min_area_iou


def test_circle_is_one_disc_at_the_centroid():
    fit = fit_clump(_ellipse(3.0, 3.0) + [7.0, -2.0], TOL, 24)
    assert fit.n_discs == 1
    np.testing.assert_allclose(fit.xyr, [[0.0, 0.0, 0.5]])
    assert fit.error.hausdorff < 0.005 and fit.error.ei_error < 1e-3
    assert fit.polar_moment == pytest.approx(np.pi / 32, rel=1e-4)


def test_slightly_out_of_round_grain_is_one_disc_only_within_the_tolerance():
    # EI 0.96: one disc misses |dEI| <= 0.03 (a disc has EI 1) and 0.05 would allow it
    grain = _ellipse(1.0, 0.96)
    assert fit_clump(grain, TOL, 24).n_discs > 1
    loose = ShapeTolerance(max_ei_error=0.05, max_hausdorff=0.05, min_area_iou=0.9)
    assert fit_clump(grain, loose, 24).n_discs == 1


@pytest.mark.parametrize("ratio", [0.5, 0.7])
def test_ellipse_keeps_its_elongation(ratio):
    contour = _ellipse(4.0, 4.0 * ratio)
    fit = fit_clump(contour, TOL, 24)
    _within(fit)
    assert fit.n_discs >= 2
    union = outer_outline(fit.xyr)[0]
    assert measure([union])["EI"][0] == pytest.approx(ratio, abs=TOL.max_ei_error)


def test_needle_keeps_ei_of_0_2():
    fit = fit_clump(_ellipse(5.0, 1.0), TOL, 24)
    _within(fit)
    union = outer_outline(fit.xyr)[0]
    assert measure([union])["EI"][0] == pytest.approx(0.2, abs=TOL.max_ei_error)
    assert fit.n_discs <= 24


def test_square_keeps_its_corners_within_the_corner_tolerance():
    fit = fit_clump(SQUARE, TOL, 24)
    _within(fit)
    # each corner tip lies within the distance tolerance of the union (in d_eq)
    outline, _ = normalise(SQUARE)
    union = outer_outline(fit.xyr)[0]
    for tip in outline:
        assert np.hypot(*(union - tip).T).min() <= TOL.max_hausdorff
    # the equal-area disc cuts each corner by sqrt(pi/8) - 1/2 = 0.127 d_eq, at IoU 0.834: one disc only
    # when the tolerances allow that much
    assert fit_clump(SQUARE, ShapeTolerance(0.03, 0.13, 0.8), 24).n_discs == 1
    assert fit_clump(SQUARE, ShapeTolerance(0.03, 0.12, 0.8), 24).n_discs > 1


def test_l_shape_keeps_its_notch():
    fit = fit_clump(L_SHAPE, TOL, 24)
    _within(fit)
    outline, polygon = normalise(L_SHAPE)
    scale = _d_eq(L_SHAPE)
    inner = (np.array([2.0, 2.0]) - polygon.centroid) / scale  # the re-entrant corner
    union = outer_outline(fit.xyr)[0]
    assert np.hypot(*(union - inner).T).min() <= TOL.max_hausdorff
    # the middle of the notch, 1.5 mm (0.27 d_eq) from either leg, is outside every disc
    notch = (np.array([4.0, 4.0]) - polygon.centroid) / scale
    assert (np.hypot(*(fit.xyr[:, :2] - notch).T) > fit.xyr[:, 2]).all()


def test_mass_centre_and_inertia_are_the_polygons():
    """Oracle: an L of two rectangles, by the parallel-axis theorem; the discs do not enter."""
    parts = [((0, 0), (6, 2)), ((0, 2), (2, 6))]  # (lower left, upper right), mm
    area = sum((x1 - x0) * (y1 - y0) for (x0, y0), (x1, y1) in parts)
    cx = sum((x1 - x0) * (y1 - y0) * (x0 + x1) / 2 for (x0, y0), (x1, y1) in parts) / area
    cy = sum((x1 - x0) * (y1 - y0) * (y0 + y1) / 2 for (x0, y0), (x1, y1) in parts) / area
    j = 0.0
    for (x0, y0), (x1, y1) in parts:
        w, h = x1 - x0, y1 - y0
        j += w * h * (w * w + h * h) / 12 + w * h * (((x0 + x1) / 2 - cx) ** 2 + ((y0 + y1) / 2 - cy) ** 2)
    d = np.sqrt(4 * area / np.pi)
    templates = build_templates([L_SHAPE], [5], measure([L_SHAPE]), TOL, 24, SETTINGS, "ballast", "L_B")
    assert templates.polar_moment[0] == pytest.approx(j / d**4, rel=1e-12)
    outline = templates.outlines[0]  # the centroid is the origin of the template frame
    np.testing.assert_allclose(outline * d + [cx, cy], normalise(L_SHAPE)[1].vertices, atol=1e-12)
    mass, inertia = templates.mass_properties(0, d * 1e-3, 2600.0)
    assert mass == pytest.approx(2600.0 * area * 1e-6, rel=1e-12)
    assert inertia == pytest.approx(2600.0 * j * 1e-12, rel=1e-12)


def test_same_contour_same_clump_whatever_its_size_and_place():
    a = fit_clump(_ellipse(2.0, 1.3), TOL, 24)
    b = fit_clump(_ellipse(2.0, 1.3) * 7.0 + [100.0, -50.0], TOL, 24)
    np.testing.assert_allclose(a.xyr, b.xyr, atol=1e-9)
    again = fit_clump(_ellipse(2.0, 1.3), TOL, 24)
    np.testing.assert_array_equal(a.xyr, again.xyr)


def test_measured_errors_agree_with_the_shape_indexes():
    """The fit's error is the library's EI of the union outline, and a Hausdorff distance that
    reaches the farthest contour point: here a disc that misses the square's corners."""
    target = ShapeTarget(SQUARE, SETTINGS)
    disc = np.array([[0.0, 0.0, 0.5]])
    error, on_outline = target.error(disc)
    half_side = np.sqrt(np.pi / 4) / 2  # the square of area pi/4
    assert error.hausdorff == pytest.approx(np.sqrt(2) * half_side - 0.5, abs=0.003)  # at the corners
    assert error.ei_error == pytest.approx(0.0, abs=2e-3)  # a disc and a square both have EI 1
    segment = 0.25 * np.arccos(half_side / 0.5) - half_side * np.sqrt(0.25 - half_side**2)  # disc beyond a side
    inter = np.pi / 4 - 4 * segment
    assert error.area_iou == pytest.approx(inter / (np.pi / 2 - inter), abs=0.005)
    assert on_outline.tolist() == [True]


def test_out_of_reach_keeps_the_best_and_warns_naming_the_record(caplog):
    needle = _ellipse(5.0, 1.0)
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        t = build_templates([needle, _ellipse(1.0, 1.0)], [41, 42], measure([needle, _ellipse(1.0, 1.0)]), TOL, 3,
                            SETTINGS, "sand", "L_F")
    assert t.n_discs[0] <= 3 and t.converged.tolist() == [0, 1]
    assert t.hausdorff[0] > TOL.max_hausdorff or abs(t.EI[0] - t.EI_ref[0]) > TOL.max_ei_error
    messages = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(messages) == 1
    assert "L_F record 41" in messages[0] and "Hausdorff" in messages[0] and "|dEI|" in messages[0]


def test_discs_only_makes_every_grain_one_disc_without_warnings(caplog):
    shapes = [_ellipse(2.0, 1.0), SQUARE]
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        t = build_templates(shapes, [1, 2], measure(shapes), TOL, 24, SETTINGS, "sand", "L_F", discs_only=True)
    assert t.n_discs.tolist() == [1, 1] and t.discs_only
    assert t.converged.tolist() == [0, 0] and not caplog.records


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        (dict(max_ei_error=0.0, max_hausdorff=0.05, min_area_iou=0.9), "max_ei_error"),
        (dict(max_ei_error=0.03, max_hausdorff=-0.1, min_area_iou=0.9), "max_hausdorff"),
        (dict(max_ei_error=0.03, max_hausdorff=0.05, min_area_iou=1.0), "min_area_iou"),
    ],
)
def test_tolerance_out_of_range_is_refused(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        ShapeTolerance(**kwargs)


def test_the_same_contour_gives_the_same_discs_bit_for_bit():
    """The DEM is chaotic: a template 1e-10 off shears into another packing's result
    (OpenCV's precise distance transform once gave one of two answers from call to call)."""
    t = 2 * np.pi * np.arange(720) / 720
    rock = np.column_stack([5.0 * np.cos(t), 1.6 * np.sin(t)]) * (1 + 0.15 * np.sin(7 * t)
                                                                    + 0.08 * np.cos(11 * t))[:, None]
    tight = ShapeTolerance(max_ei_error=0.01, max_hausdorff=0.008, min_area_iou=0.98)
    fits = [fit_clump(rock, tight, 24).xyr for _ in range(8)]
    assert len(fits[0]) > 8
    assert all(np.array_equal(f, fits[0]) for f in fits[1:])
