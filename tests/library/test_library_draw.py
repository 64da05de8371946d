"""Picture of a selection."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread

from gsmtools.library.draw import _centroid, draw_selection


def test_draws_png(tmp_path, make_library):
    lib = make_library(n=12)
    draw_selection(tmp_path / "sel.png", lib, np.arange(12))
    assert imread(tmp_path / "sel.png").shape[0] > 200


def test_large_selection_is_sampled(tmp_path, make_library):
    lib = make_library(n=40)
    draw_selection(tmp_path / "sel.png", lib, np.arange(40), max_items=9)
    assert (tmp_path / "sel.png").stat().st_size > 0


def test_empty_selection_is_refused(tmp_path, make_library):
    with pytest.raises(ValueError, match="empty"):
        draw_selection(tmp_path / "sel.png", make_library(n=2), [])
    assert not (tmp_path / "sel.png").exists()


def test_centroid_of_a_shifted_square_either_orientation():
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float) + [3, -1]
    np.testing.assert_allclose(_centroid(square), [4, 0])
    np.testing.assert_allclose(_centroid(square[::-1]), [4, 0])
