"""Fourier series of a closed contour against the equal-perimeter-circle angle (Eqs. 5-9).

A contour resampled to ``M`` points at uniform arc length has point ``k`` at arc length
``s_k = k L / M`` from its start, i.e. at polar angle ``phi'_k = 2 pi s_k / L = 2 pi k / M``
on the circle with the same perimeter. Then

    x(phi) = a_x0 + sum_{n=1}^{N} [a_xn cos(n phi) + b_xn sin(n phi)]     (Eq. 5)

and likewise for y (Eq. 6); the derivatives (Eqs. 8-9) follow term by term. The
coefficients come from one real FFT of all contours at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FourierSeries:
    """Fourier coefficients of a batch of contours, x and y side by side.

    Attributes
    ----------
    a : (B, K + 1, 2) ndarray of float, mm
        Cosine coefficients; ``a[:, 0]`` is the mean point ``(a_x0, a_y0)``;
        ``a[:, n, 0]`` is ``a_xn`` and ``a[:, n, 1]`` is ``a_yn``.
    b : (B, K + 1, 2) ndarray of float, mm
        Sine coefficients, ``b[:, 0] = 0``.
    """

    a: np.ndarray
    b: np.ndarray

    @classmethod
    def from_points(cls, points: np.ndarray) -> FourierSeries:
        """Coefficients of contours sampled at uniform arc length.

        Parameters
        ----------
        points : (B, M, 2) array_like of float, mm
            Point ``k`` at ``phi = 2 pi k / M``, e.g. from
            :func:`gsmtools.shapes.polygon.resample_batch`.

        Returns
        -------
        FourierSeries
            With ``K = M // 2`` harmonics; exactly interpolates the points.
        """
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 3 or points.shape[2] != 2:
            raise ValueError(f"expected (B, M, 2) points, got shape {points.shape}")
        m = points.shape[1]
        spectrum = np.fft.rfft(points, axis=1) / m
        a = 2.0 * spectrum.real
        b = -2.0 * spectrum.imag
        a[:, 0] = spectrum[:, 0].real
        b[:, 0] = 0.0
        if m % 2 == 0:  # the Nyquist term is not doubled and has no sine part
            a[:, -1] = spectrum[:, -1].real
            b[:, -1] = 0.0
        return cls(a, b)

    @property
    def max_harmonics(self) -> int:
        """Number ``K`` of harmonics held."""
        return self.a.shape[1] - 1

    def _check(self, harmonics: int) -> None:
        if not 1 <= harmonics <= self.max_harmonics:
            raise ValueError(f"harmonics must be in [1, {self.max_harmonics}], got {harmonics}")

    def _combine(self, cos_basis: np.ndarray, sin_basis: np.ndarray, harmonics: int) -> np.ndarray:
        # One GEMM over the whole batch: (W, 2N) x (2N, B * 2) -> (B, W, 2).
        basis = np.concatenate([cos_basis, sin_basis], axis=1)
        coef = np.concatenate([self.a[:, 1 : harmonics + 1], self.b[:, 1 : harmonics + 1]], axis=1)
        return np.tensordot(basis, coef, axes=([1], [1])).transpose(1, 0, 2)

    def evaluate(self, phi: np.ndarray, harmonics: int) -> np.ndarray:
        """Reconstruct the contour from its first ``harmonics`` harmonics (Eqs. 5-6).

        Parameters
        ----------
        phi : (W,) array_like of float, radians
        harmonics : int
            ``N``, 1 <= N <= K.

        Returns
        -------
        (B, W, 2) ndarray of float, mm
        """
        self._check(harmonics)
        phi = np.asarray(phi, dtype=np.float64)
        n_phi = np.outer(phi, np.arange(1, harmonics + 1))
        return self.a[:, None, 0] + self._combine(np.cos(n_phi), np.sin(n_phi), harmonics)

    def derivative(self, phi: np.ndarray, harmonics: int) -> np.ndarray:
        """Derivatives ``(x'(phi), y'(phi))`` of the truncated series (Eqs. 8-9).

        Parameters
        ----------
        phi : (W,) array_like of float, radians
        harmonics : int
            ``N``, 1 <= N <= K.

        Returns
        -------
        (B, W, 2) ndarray of float, mm per radian
        """
        self._check(harmonics)
        phi = np.asarray(phi, dtype=np.float64)
        n = np.arange(1, harmonics + 1)
        n_phi = np.outer(phi, n)
        return self._combine(-n * np.sin(n_phi), n * np.cos(n_phi), harmonics)
