"""Exact area of a disc union: analytic cases, a hole, and invariance under rigid motions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gsmtools.clumps.arcs import union_area


def _lens(r: float, d: float) -> float:
    """Overlap area of two discs of radius r whose centres are d apart (d < 2r)."""
    return 2 * r * r * np.arccos(d / (2 * r)) - 0.5 * d * np.sqrt(4 * r * r - d * d)


def test_one_disc_anywhere():
    assert union_area([[3.0, -7.0, 0.5]]) == pytest.approx(np.pi * 0.25, rel=1e-14)


def test_two_overlapping_discs_and_one_inside():
    area = union_area([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.3, 0.1, 0.2]])
    assert area == pytest.approx(2 * np.pi - _lens(1.0, 1.0), rel=1e-12)


def test_identical_and_apart_discs():
    assert union_area([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]) == pytest.approx(np.pi, rel=1e-14)
    assert union_area([[0.0, 0.0, 1.0], [5.0, 0.0, 2.0]]) == pytest.approx(5 * np.pi, rel=1e-14)


def test_the_hole_inside_a_ring_of_discs_is_not_counted():
    n, ring, r = 8, 1.0, 0.42  # neighbours overlap (chord 0.765 < 2r), the centre is left open
    t = 2 * np.pi * np.arange(n) / n
    xyr = np.column_stack([ring * np.cos(t), ring * np.sin(t), np.full(n, r)])
    d = 2 * ring * np.sin(np.pi / n)
    assert union_area(xyr) == pytest.approx(n * (np.pi * r * r - _lens(r, d)), rel=1e-12)


def test_bad_discs_are_refused():
    with pytest.raises(ValueError, match="radii > 0"):
        union_area([[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="expected"):
        union_area(np.zeros((0, 3)))


@settings(max_examples=30, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), angle=st.floats(0, 2 * np.pi),
       shift=st.tuples(st.floats(-5, 5), st.floats(-5, 5)))
def test_area_does_not_change_under_rotation_and_translation(seed, angle, shift):
    rng = np.random.default_rng(seed)
    xyr = np.column_stack([rng.uniform(-1, 1, (6, 2)), rng.uniform(0.2, 0.8, 6)])
    c, s = np.cos(angle), np.sin(angle)
    moved = np.column_stack([xyr[:, :2] @ np.array([[c, s], [-s, c]]) + shift, xyr[:, 2]])
    assert union_area(moved) == pytest.approx(union_area(xyr), rel=1e-9)
    assert np.pi * xyr[:, 2].max() ** 2 <= union_area(xyr) <= np.pi * np.sum(xyr[:, 2] ** 2)
