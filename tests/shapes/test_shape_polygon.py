"""Polygon geometry: orientation, resampling round trips, second moments, mass."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gsmtools.shapes.polygon import (
    Polygon,
    ensure_ccw,
    perimeter,
    resample_batch,
    resample_by_arclength,
    signed_area,
)

from shape_factory import ellipse

UNIT_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def rectangle(w: float, h: float, x0: float = 0.0, y0: float = 0.0) -> np.ndarray:
    return np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]])


def rotate(xy: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return xy @ np.array([[c, s], [-s, c]])


def test_area_and_perimeter_of_unit_square():
    assert signed_area(UNIT_SQUARE) == pytest.approx(1.0)
    assert signed_area(UNIT_SQUARE[::-1]) == pytest.approx(-1.0)
    assert perimeter(UNIT_SQUARE) == pytest.approx(4.0)


def test_ensure_ccw_reverses_keeping_start_and_drops_closing_point():
    cw = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    ccw = ensure_ccw(cw)
    np.testing.assert_array_equal(ccw, UNIT_SQUARE)
    np.testing.assert_array_equal(ensure_ccw(ccw), ccw)


def test_resample_square_hits_exact_points():
    out = resample_by_arclength(rectangle(2.0, 2.0), 8)
    expected = [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2], [0, 1]]
    np.testing.assert_allclose(out, expected, atol=1e-12)


def test_resample_round_trip_of_regular_polygon():
    xy = ellipse(3.0, 3.0, n=64)
    np.testing.assert_allclose(resample_by_arclength(xy, 64), xy, atol=1e-12)


def test_resample_spacing_is_uniform():
    out = resample_by_arclength(ellipse(2.0, 0.5, n=3000), 200)
    step = np.linalg.norm(np.roll(out, -1, axis=0) - out, axis=1)
    assert step.std() / step.mean() < 1e-3
    np.testing.assert_allclose(out[0], [2.0, 0.0])


def test_resample_batch_matches_single_contours_on_ragged_input():
    rng = np.random.default_rng(1)
    contours = [ellipse(1 + i, 0.5, n=n) * rng.uniform(0.1, 10) for i, n in enumerate([5, 17, 300])]
    contours.append(UNIT_SQUARE[::-1] + 100.0)
    batch = resample_batch(contours, 50)
    assert batch.shape == (4, 50, 2)
    for contour, out in zip(contours, batch):
        np.testing.assert_allclose(out, resample_by_arclength(contour, 50), atol=1e-9)
        assert perimeter(out) == pytest.approx(perimeter(contour), rel=0.05)


def test_resample_batch_keeps_orientation():
    out = resample_batch([UNIT_SQUARE[::-1]], 4)[0]
    assert signed_area(out) < 0


def test_rectangle_second_moments():
    w, h = 3.0, 2.0
    poly = Polygon(rectangle(w, h, 10.0, -5.0))
    area = w * h
    assert poly.area == pytest.approx(area)
    np.testing.assert_allclose(poly.centroid, [11.5, -4.0])
    assert poly.Ixx == pytest.approx(w * h**3 / 12)
    assert poly.Iyy == pytest.approx(h * w**3 / 12)
    assert poly.Ixy == pytest.approx(0.0, abs=1e-12)
    assert poly.second_moment == pytest.approx(area * (w**2 + h**2) / 12)


def test_parallel_axis_theorem_on_l_shape():
    # L made of a 4 x 1 bar and a 1 x 3 bar on top of its left end.
    l_shape = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], dtype=float)
    parts = [Polygon(rectangle(4, 1)), Polygon(rectangle(1, 3, 0, 1))]
    whole = Polygon(l_shape)
    area = sum(p.area for p in parts)
    centroid = sum(p.area * p.centroid for p in parts) / area
    j = sum(p.second_moment + p.area * np.sum((p.centroid - centroid) ** 2) for p in parts)
    ixy = sum(p.Ixy + p.area * np.prod(p.centroid - centroid) for p in parts)
    assert whole.area == pytest.approx(area)
    np.testing.assert_allclose(whole.centroid, centroid)
    assert whole.second_moment == pytest.approx(j)
    assert whole.Ixy == pytest.approx(ixy)


def test_disc_polygon_approaches_disc():
    r = 2.5
    poly = Polygon(ellipse(r, r, n=4000))
    assert poly.area == pytest.approx(np.pi * r**2, rel=1e-5)
    assert poly.second_moment == pytest.approx(np.pi * r**4 / 2, rel=1e-5)


@settings(max_examples=30, derandomize=True, deadline=None)
@given(
    angle=st.floats(0, 2 * np.pi),
    shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    start=st.integers(0, 11),
)
def test_moments_invariant_under_rigid_motion(angle, shift, start):
    base = np.array([[0, 0], [3, 0], [4, 1], [2, 2], [3, 4], [0, 3]], dtype=float)
    ref = Polygon(base)
    moved = Polygon(np.roll(rotate(base, angle) + shift, start % 6, axis=0)[::-1])
    assert moved.area == pytest.approx(ref.area, rel=1e-9)
    assert moved.second_moment == pytest.approx(ref.second_moment, rel=1e-8)
    expected = rotate(ref.centroid[None], angle)[0] + shift
    np.testing.assert_allclose(moved.centroid, expected, atol=1e-8)


def test_mass_properties_are_si():
    # 10 mm x 20 mm plate, 10 mm thick, quartz density.
    poly = Polygon(rectangle(10.0, 20.0))
    rho, t = 2650.0, 0.01
    props = poly.mass_properties(rho, t)
    mass = rho * t * 0.010 * 0.020
    assert props.mass == pytest.approx(mass)
    np.testing.assert_allclose(props.centroid, [0.005, 0.010])
    assert props.inertia == pytest.approx(mass * (0.010**2 + 0.020**2) / 12)


@pytest.mark.parametrize(
    ("xy", "message"),
    [
        (np.array([[0, 0], [1, 0], [np.nan, 1]]), "non-finite"),
        (np.array([[0, 0], [1, 0]]), "at least 3"),
        (np.array([[0, 0], [1, 1], [2, 2]]), "zero area"),
    ],
)
def test_polygon_rejects_bad_input(xy, message):
    with pytest.raises(ValueError, match=message):
        Polygon(xy)
