"""Disc fitting: one disc for a round grain, monotone disc count, inscribed discs, union outline."""

from __future__ import annotations

import numpy as np
import pytest

from gsmtools.clumps.discs import NORMALISED_AREA, fit_discs, normalise, pixel_distance, union_outline
from gsmtools.shapes.indexes import measure


def _ellipse(a: float, b: float, n: int = 1000) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def _lumpy(seed: int, n: int = 256) -> np.ndarray:
    """A random star-shaped grain with a few Fourier harmonics, in mm, off the origin."""
    rng = np.random.default_rng(seed)
    phi = 2 * np.pi * np.arange(n) / n
    r = 10.0 * np.ones(n)
    for k in range(2, 7):
        r += 10.0 * rng.uniform(0, 0.25 / k) * np.cos(k * phi + rng.uniform(0, 2 * np.pi))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)]) + rng.uniform(-50, 50, 2)


def test_circle_is_one_disc():
    fit = fit_discs(_ellipse(3.0, 3.0) + [7.0, -2.0], min_area_iou=0.95, max_discs=20)
    assert fit.n_discs == 1
    assert fit.area_iou > 0.99
    assert fit.converged
    np.testing.assert_allclose(fit.xyr, [[0.0, 0.0, 0.5]])
    assert fit.area == NORMALISED_AREA
    assert fit.polar_moment == pytest.approx(np.pi / 32, rel=1e-4)  # disc of diameter 1


def test_ellipse_count_grows_with_tolerance():
    counts = []
    for tol in (0.8, 0.85, 0.9, 0.95):
        fit = fit_discs(_ellipse(2.0, 1.0), tol, max_discs=64)
        assert fit.converged and fit.area_iou >= tol
        counts.append(fit.n_discs)
    assert counts[2] > 1
    assert counts == sorted(counts)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tol", [0.8, 0.9, 0.95])
def test_iou_meets_tolerance_below_the_limit(seed, tol):
    for max_discs in (2, 6, 40):
        fit = fit_discs(_lumpy(seed), tol, max_discs)
        assert 1 <= fit.n_discs <= max_discs
        if fit.n_discs < max_discs:
            assert fit.area_iou >= tol


@pytest.mark.parametrize("seed", range(4))
def test_greedy_discs_lie_inside(seed):
    contour = _lumpy(seed)
    pixels = 200
    fit = fit_discs(contour, 0.95, 40, pixels=pixels)
    assert fit.n_discs > 1
    outline, _ = normalise(contour)
    pixel = np.ptp(outline, axis=0).max() / pixels
    for x, y, r in fit.xyr:
        assert r >= 0.025
        # distance from the disc centre to the nearest outline point (dense outline)
        assert np.hypot(*(outline - [x, y]).T).min() >= r - pixel


def test_rectangle_polar_moment():
    w, h = 6.0, 2.0
    rect = np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=float) + [3.0, 4.0]
    fit = fit_discs(rect, 0.9, 30)
    area = w * h
    d = np.sqrt(4 * area / np.pi)
    assert fit.polar_moment == pytest.approx((w * w + h * h) / 12 * area / d**4, rel=1e-12)


def test_invalid_arguments():
    with pytest.raises(ValueError):
        fit_discs(_ellipse(1, 1), 0.0, 5)
    with pytest.raises(ValueError):
        fit_discs(_ellipse(1, 1), 0.9, 0)


def test_union_outline_of_one_disc():
    out = union_outline([[1.0, 2.0, 0.5]])
    np.testing.assert_allclose(np.hypot(out[:, 0] - 1.0, out[:, 1] - 2.0), 0.5)
    m = measure([out])
    assert m["area"][0] == pytest.approx(np.pi / 4, rel=1e-4)
    assert m["EI"][0] == pytest.approx(1.0, abs=1e-3)


def test_union_outline_of_two_discs_is_ccw_and_exact():
    r, d = 1.0, 1.0  # two unit discs, centres 1 apart
    out = union_outline([[0.0, 0.0, r], [d, 0.0, r], [0.3, 0.1, 0.2]])  # the third is inside
    lens = 2 * r * r * np.arccos(d / (2 * r)) - 0.5 * d * np.sqrt(4 * r * r - d * d)
    m = measure([out])
    assert m["area"][0] == pytest.approx(2 * np.pi * r * r - lens, rel=1e-4)
    nxt = np.roll(out, -1, axis=0)
    assert np.sum(out[:, 0] * nxt[:, 1] - nxt[:, 0] * out[:, 1]) > 0
    assert np.all(np.minimum(np.hypot(*out.T), np.hypot(out[:, 0] - d, out[:, 1])) == pytest.approx(r))


def test_out_of_reach_tolerance_is_flagged():
    fit = fit_discs(_ellipse(2.0, 1.0), 0.99, max_discs=200)
    assert not fit.converged and fit.area_iou < 0.99
    assert fit.n_discs < 200  # stopped by the floor: no inscribed disc >= min_radius left
    limited = fit_discs(_ellipse(2.0, 1.0), 0.95, max_discs=3)
    assert limited.n_discs == 3 and not limited.converged


def test_pixel_distance_is_the_exact_euclidean_distance_to_the_nearest_outside_pixel():
    rng = np.random.default_rng(3)
    mask = rng.random((23, 31)) < 0.85
    mask[0, :] = mask[:, 0] = True  # inside pixels on the border: nothing is assumed beyond it
    dist = pixel_distance(mask)
    rows, cols = np.nonzero(~mask)
    for r, c in zip(*np.nonzero(mask)):
        assert dist[r, c] == np.sqrt(np.min((rows - r) ** 2 + (cols - c) ** 2))
    assert np.all(dist[~mask] == 0.0)
