"""Fourier series of contours against phi (Eqs. 5-9)."""

import numpy as np
import pytest

from gsmtools.shapes.fourier import FourierSeries


def sampled(m: int = 64) -> tuple[np.ndarray, np.ndarray]:
    phi = 2 * np.pi * np.arange(m) / m
    x = 1.0 + 2.0 * np.cos(phi) + 0.3 * np.sin(3 * phi)
    y = -0.5 + 1.5 * np.sin(phi) + 0.2 * np.cos(5 * phi)
    return phi, np.stack([np.column_stack([x, y]), np.column_stack([2 * x, y])])


def test_coefficients_of_known_series():
    _, pts = sampled()
    series = FourierSeries.from_points(pts)
    assert series.max_harmonics == 32
    np.testing.assert_allclose(series.a[0, 0], [1.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(series.a[0, 1], [2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(series.b[0, 1], [0.0, 1.5], atol=1e-12)
    np.testing.assert_allclose(series.b[0, 3], [0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(series.a[0, 5], [0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(series.a[1, 1], [4.0, 0.0], atol=1e-12)


def test_reconstruction_and_derivative():
    phi, pts = sampled()
    series = FourierSeries.from_points(pts)
    np.testing.assert_allclose(series.evaluate(phi, 32), pts, atol=1e-12)
    # Truncation at N = 3 drops the 5th harmonic of y only.
    low = series.evaluate(phi, 3)
    np.testing.assert_allclose(low[0, :, 1], pts[0, :, 1] - 0.2 * np.cos(5 * phi), atol=1e-12)
    grad = series.derivative(phi, 5)
    np.testing.assert_allclose(grad[0, :, 0], -2 * np.sin(phi) + 0.9 * np.cos(3 * phi), atol=1e-12)
    np.testing.assert_allclose(grad[0, :, 1], 1.5 * np.cos(phi) - np.sin(5 * phi), atol=1e-12)


def test_harmonics_out_of_range():
    _, pts = sampled()
    series = FourierSeries.from_points(pts)
    with pytest.raises(ValueError, match="harmonics"):
        series.evaluate([0.0], 33)
    with pytest.raises(ValueError, match="B, M, 2"):
        FourierSeries.from_points(pts[0])
