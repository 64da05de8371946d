"""The classical baseline on hand-made discs with known masks."""

import numpy as np
import pytest

from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings


def disc_scene():
    """Six discs (light) on a dark noisy ground: two touch, one is cut by the border."""
    rng = np.random.default_rng(1)
    h = w = 240
    rows, cols = np.mgrid[:h, :w]
    discs = [(50, 50, 22), (50, 93, 21), (150, 60, 25), (160, 160, 28), (70, 180, 18), (230, 110, 20)]
    image = np.full((h, w, 3), 60.0) + rng.normal(0, 4, (h, w, 3))
    masks = []
    for r, c, rad in discs:
        m = (rows - r) ** 2 + (cols - c) ** 2 <= rad**2
        image[m] = [190, 170, 140] + rng.normal(0, 6, (m.sum(), 3))
        masks.append(m)
    return np.clip(image, 0, 255).astype(np.uint8), masks


def test_discs_segmented_and_cut_one_dropped():
    """Oracle: each whole disc is one region of IoU > 0.9 with its mask (touching pair split by the
    watershed); the disc cut by the bottom border is not reported."""
    image, masks = disc_scene()
    found = ClassicalRecogniser(ClassicalSettings()).recognise(image)
    assert len(found) == 5
    for truth in masks[:5]:
        ious = [np.sum(p.full_mask(truth.shape) & truth) / np.sum(p.full_mask(truth.shape) | truth) for p in found]
        assert max(ious) > 0.9
    assert all(p.bbox[2] < 240 for p in found)
    assert all(0.9 < p.score <= 1.0 for p in found)


def test_empty_image_gives_no_particles_and_bad_input_raises():
    assert ClassicalRecogniser(ClassicalSettings()).recognise(np.full((64, 64, 3), 80, np.uint8)) == []
    with pytest.raises(ValueError, match="uint8"):
        ClassicalRecogniser(ClassicalSettings()).recognise(np.zeros((64, 64)))
    with pytest.raises(ValueError, match="cls"):
        ClassicalSettings(cls="pebble")
    with pytest.raises(ValueError, match="polarity"):
        ClassicalSettings(polarity="brighter")


def test_polarity_dark_discs_on_a_white_ground():
    """The disc scene in negative (dark discs on a light ground, like grains on a sheet): ``darker``
    and ``auto`` (the light side holds nearly all of the border) find the five whole discs; ``lighter``
    takes the ground for one particle that touches the border, and reports nothing."""
    image, _ = disc_scene()
    negative = 255 - image
    counts = {pol: len(ClassicalRecogniser(ClassicalSettings(polarity=pol)).recognise(negative))
              for pol in ("lighter", "darker", "auto")}
    assert counts == {"lighter": 0, "darker": 5, "auto": 5}
    # on the original (dark ground all round the border) auto agrees with lighter
    assert len(ClassicalRecogniser(ClassicalSettings(polarity="auto")).recognise(image)) == 5
