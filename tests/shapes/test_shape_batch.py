"""Ragged contour batches (gsmtools.shapes.batch) against analytic polygons.

Resampling puts point k at arc length k L / n along the outline, so every point lies on the
outline and the arc between neighbours is L / n (the chord too, when n is a multiple of the
number of sides: every corner is then a sample). A batch is the same as its contours one by one.
A regular m-gon of circumradius r has perimeter 2 m r sin(pi/m) and area (m/2) r^2 sin(2 pi/m);
both fall short of the circle's 2 pi r and pi r^2 by at most a fraction x^2/6, x = pi/m and
2 pi/m (1 - sin(x)/x <= x^2/6).
"""

import numpy as np
import pytest

from gsmtools.shapes.batch import ContourBatch, pack_contours, resample_packed

from shape_factory import ellipse, star


def regular(m: int, r: float = 1.0, centre=(0.0, 0.0), turn: float = 0.0) -> np.ndarray:
    """Regular m-gon with circumradius ``r``, counter-clockwise, vertex 0 at polar angle ``turn``."""
    t = turn + 2 * np.pi * np.arange(m) / m
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def on_outline(outline: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each point to the closed outline, and its arc length from vertex 0 along it."""
    a = outline
    e = np.roll(outline, -1, axis=0) - a
    t = np.clip(np.einsum("pjk,jk->pj", points[:, None] - a, e) / np.einsum("jk,jk->j", e, e), 0.0, 1.0)
    dist = np.linalg.norm(a + t[..., None] * e - points[:, None], axis=2)
    j = dist.argmin(axis=1)
    start = np.concatenate([[0.0], np.cumsum(np.linalg.norm(e, axis=1))[:-1]])
    rows = np.arange(len(points))
    return dist[rows, j], start[j] + t[rows, j] * np.linalg.norm(e[j], axis=1)


SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])  # perimeter 8
HEXAGON = regular(6, 3.0, centre=(-40.0, 12.0), turn=0.3)  # side = circumradius: perimeter 18


@pytest.mark.parametrize(("outline", "perimeter", "sides"), [(SQUARE, 8.0, 4), (HEXAGON, 18.0, 6)])
@pytest.mark.parametrize("n", [7, 12, 50])
def test_resampled_points_sit_on_the_outline_at_equal_arc_steps(outline, perimeter, sides, n):
    batch = ContourBatch([outline])
    assert batch.perimeter[0] == pytest.approx(perimeter, rel=1e-14)
    out = batch.resample(n)[0]
    dist, arc = on_outline(outline, out)
    np.testing.assert_allclose(dist, 0.0, atol=1e-12)
    np.testing.assert_allclose(arc, np.arange(n) * perimeter / n, atol=1e-12)
    np.testing.assert_array_equal(out[0], outline[0])
    if n % sides == 0:  # every corner is a sample: chords are arcs
        chords = np.linalg.norm(np.roll(out, -1, axis=0) - out, axis=1)
        np.testing.assert_allclose(chords, perimeter / n, rtol=1e-12)


def test_a_batch_is_its_contours_one_by_one():
    cw_closed = np.vstack([SQUARE[::-1], SQUARE[-1]]) + 1e6  # clockwise, closing point repeated, far out
    contours = [regular(3, 0.5), cw_closed, star(5), ellipse(4.0, 1.0, n=37), regular(90, 2.0, (3.0, -7.0))]
    batch = ContourBatch(contours)
    assert batch.lengths.tolist() == [3, 4, 10, 37, 90]
    assert batch.offsets.tolist() == [0, 3, 7, 17, 54]
    out = batch.resample(64)
    for k, contour in enumerate(contours):
        one = ContourBatch([contour])
        assert (batch.area[k], batch.perimeter[k]) == pytest.approx((one.area[0], one.perimeter[0]), rel=1e-14)
        scale = np.abs(contour).max()
        np.testing.assert_allclose(out[k], one.resample(64)[0], rtol=0, atol=1e-13 * scale)
    square = batch.points[3:7]  # reversed to counter-clockwise, vertex 0 kept first
    np.testing.assert_array_equal(square, SQUARE[[3, 0, 1, 2]] + 1e6)  # given v3 v2 v1 v0
    assert batch.area[1] == 4.0 and batch.perimeter[1] == 8.0  # exact: shoelace relative to vertex 0


@pytest.mark.parametrize("m", [7, 360])
def test_circle_polygon_perimeter_and_area(m):
    r = 2.5
    batch = ContourBatch([regular(m, r, centre=(1e4, -3e3))])
    perimeter, area = 2 * m * r * np.sin(np.pi / m), m / 2 * r**2 * np.sin(2 * np.pi / m)
    assert batch.perimeter[0] == pytest.approx(perimeter, rel=1e-12)
    assert batch.area[0] == pytest.approx(area, rel=1e-10)
    assert 0 < 2 * np.pi * r - batch.perimeter[0] <= 2 * np.pi * r * (np.pi / m) ** 2 / 6
    assert 0 < np.pi * r**2 - batch.area[0] <= np.pi * r**2 * (2 * np.pi / m) ** 2 / 6


def test_a_needle_is_not_degenerate():
    """The ZERO_AREA_RATIO comment: 1 x 10^4 has area / perimeter^2 = 2.5e-5, far above 1e-10."""
    batch = ContourBatch([[[0, 0], [1e4, 0], [1e4, 1], [0, 1]]])
    assert batch.area[0] == 1e4 and batch.perimeter[0] == 20002.0


def test_pack_drops_only_a_repeated_closing_point():
    points, lengths = pack_contours([SQUARE, np.vstack([SQUARE, SQUARE[:1]]), [[1.0, 1.0]]])
    assert lengths.tolist() == [4, 4, 1] and len(points) == 9
    np.testing.assert_array_equal(points[4:8], SQUARE)
    empty_points, empty_lengths = pack_contours([])
    assert empty_points.shape == (0, 2) and empty_lengths.shape == (0,)
    assert ContourBatch([]).resample(8).shape == (0, 8, 2)


@pytest.mark.parametrize(
    ("contours", "message"),
    [
        ([SQUARE, SQUARE[:2]], "contour 1: fewer than 3 points"),
        ([SQUARE, [[0, 0], [1, 0], [0, 0]]], "contour 1: fewer than 3 points"),  # closing point dropped: 2 left
        ([[[0, 0], [1, 1], [3, 3]]], "contour 0: zero area"),
        ([SQUARE, SQUARE, [[0, 0], [1, 0], [np.inf, 1]]], "contour 2: non-finite coordinate"),
        ([SQUARE, np.zeros((4, 3))], r"contour 1: expected an \(n, 2\) array"),
    ],
)
def test_bad_contours_are_refused_by_index(contours, message):
    with pytest.raises(ValueError, match=message):
        ContourBatch(contours)


def test_resample_packed_keeps_each_contour_to_its_own_points():
    """Hand-packed: a square then a hexagon; n = 12 hits every corner of both."""
    out = resample_packed(np.vstack([SQUARE, HEXAGON]), np.array([4, 6]), 12)
    np.testing.assert_allclose(out[0, ::3], SQUARE, atol=1e-15)
    np.testing.assert_allclose(out[1, ::2], HEXAGON, atol=1e-13)


def test_zero_perimeter_cannot_be_resampled():
    points = np.vstack([SQUARE, np.full((3, 2), 5.0)])
    with pytest.raises(ValueError, match="contour 1: zero perimeter"):
        resample_packed(points, np.array([4, 3]), 16)


@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_resample_packed_refuses_a_point_count_below_one(n):
    points, lengths = pack_contours([np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])])
    with pytest.raises(ValueError, match="n must be a whole number >= 1"):
        resample_packed(points, lengths, n)
