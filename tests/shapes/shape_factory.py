"""Analytic test outlines, dense (n, 2) arrays in mm, counter-clockwise unless noted."""

from __future__ import annotations

import numpy as np


def ellipse(a: float = 1.0, b: float = 1.0, n: int = 2000) -> np.ndarray:
    """Ellipse with semi-axes ``a`` (along x) and ``b``; a circle when ``a == b``."""
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def radial(r, n: int = 4000) -> np.ndarray:
    """Star-shaped outline ``r(phi)`` sampled at ``n`` equal steps of the polar angle."""
    phi = 2 * np.pi * np.arange(n) / n
    rad = r(phi)
    return np.column_stack([rad * np.cos(phi), rad * np.sin(phi)])


def rounded_square(side: float = 2.0, radius: float = 0.3, n_arc: int = 200) -> np.ndarray:
    """Square of ``side`` with corners rounded to ``radius`` (0 gives the plain square)."""
    h = side / 2 - radius
    pts = []
    for k, (cx, cy) in enumerate([(h, h), (-h, h), (-h, -h), (h, -h)]):
        t = np.pi / 2 * (k + np.linspace(0, 1, n_arc if radius > 0 else 1))
        pts.append(np.column_stack([cx + radius * np.cos(t), cy + radius * np.sin(t)]))
    return np.concatenate(pts)


def star(points: int = 5, outer: float = 1.0, inner: float = 0.382) -> np.ndarray:
    """Regular star polygon with ``points`` tips, ``2 * points`` vertices."""
    k = np.arange(2 * points)
    rad = np.where(k % 2 == 0, outer, inner)
    t = np.pi / 2 + np.pi * k / points
    return np.column_stack([rad * np.cos(t), rad * np.sin(t)])
