"""3 x 3 tiles with 2/3 overlap: cut from an image and stitched back exactly."""

import numpy as np
import pytest

from gsmtools.recognition.mosaic import stitch, tile_grid
from gsmtools.scenes.shape_model import DEFAULT_SHAPE_MODELS
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes


@pytest.fixture(scope="module")
def image():
    settings = SceneSettings(1, 300, 0.5, 20, DEFAULT_SHAPE_MODELS["ballast"], fines_cover=0.3)
    return generate_scenes("ballast", settings, seed=5)[0].image


def test_tiles_cover_with_two_thirds_overlap(image):
    tiles, offsets = tile_grid(image)
    assert len(tiles) == 9 and tiles[0].shape == (180, 180, 3)  # 300 = 180 * (1 + 2/3)
    assert sorted(set(offsets[:, 1])) == [0, 60, 120]  # stride = tile / 3


def test_stitching_reproduces_the_image(image):
    """Oracle: tiles cut from one image agree exactly wherever they overlap, so the seam error is 0."""
    tiles, offsets = tile_grid(image)
    mosaic = stitch(tiles)
    assert np.array_equal(mosaic.offsets_rc, offsets)
    assert np.array_equal(mosaic.image, image)
    assert mosaic.seam_error == 0.0


def test_irregular_positions_are_registered(image):
    """A gantry's tiles are not where planned: positions jittered by up to 7 px are found."""
    rng = np.random.default_rng(0)
    side = 150
    planned = np.array([(r, c) for r in (0, 50, 100) for c in (0, 50, 100)])
    offsets = planned + rng.integers(0, 8, planned.shape)
    tiles = [image[r : r + side, c : c + side] for r, c in offsets]
    mosaic = stitch(tiles)
    assert np.array_equal(mosaic.offsets_rc, offsets - offsets.min(axis=0))
    assert mosaic.seam_error == 0.0


def test_bad_tile_sets_raise(image):
    tiles, _ = tile_grid(image)
    with pytest.raises(ValueError, match="expected 9 tiles"):
        stitch(tiles[:8])
    with pytest.raises(ValueError, match="same shape"):
        stitch(tiles[:8] + [tiles[8][:-1]])
