"""The calibration board: drawn at a known scale and angle, found again."""

import numpy as np
import pytest

from gsmtools.recognition.calibration import find_board
from gsmtools.scenes.board import SPACING_MM, draw_board
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes


@pytest.fixture(scope="module")
def ground():
    """A 600 px ballast-like scene at 0.35 mm/px (210 mm across) to lay the 150 mm board on."""
    settings = SceneSettings(1, 600, 0.35, 25, ShapeModel(30.0, 5.0, 0.7, 0.1, 0.9, 0.01), fines_cover=0.3)
    return generate_scenes("ballast", settings, seed=3)[0].image


@pytest.mark.parametrize("angle", [0.0, 0.4, 1.9, -2.6])
def test_known_scale_recovered(ground, angle):
    """Scale within 0.1 % and points within 0.1 px.

    Oracle: the board is drawn with exact area coverage, so the darkness-weighted centroid
    of a mark is its true centre up to the grey-level noise of the edge pixels; 0.1 px over
    the 110 mm / 0.35 mm/px = 314 px spacing is 0.03 %, so 0.1 % leaves a margin of 3.
    """
    rng = np.random.default_rng(int(angle * 100) % 7)
    image = ground.copy()
    truth = draw_board(image, (300 + rng.uniform(-30, 30), 300 + rng.uniform(-30, 30)), angle, 0.35)
    cal = find_board(image)
    assert cal.mm_per_px == pytest.approx(0.35, rel=1e-3)
    assert np.abs(cal.points_rc - truth.points_rc).max() < 0.1
    assert cal.control_error_mm < 0.05
    assert np.angle(np.exp(1j * (cal.axis_angle_rad - angle))) == pytest.approx(0.0, abs=2e-3)


def test_other_spacing_scales_linearly(ground):
    image = ground.copy()
    draw_board(image, (300, 300), 0.2, 0.35)
    assert find_board(image, spacing_mm=2 * SPACING_MM).mm_per_px == pytest.approx(0.70, rel=1e-3)


def test_no_board_raises(ground):
    with pytest.raises(ValueError, match="reference squares|bright region"):
        find_board(ground)
    with pytest.raises(ValueError, match="uint8"):
        find_board(ground.astype(float))
