"""The U-Net: shapes, windows, the weighted loss and a tiny training run."""

import numpy as np
import pytest
import torch

from gsmtools.recognition.training import Recipe, mask_iou, train_unet
from gsmtools.recognition.unet import UNet, UNetArch, cut, segment_boxes, weighted_bce, window
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes


@pytest.mark.parametrize("input_px, depth", [(32, 2), (64, 3)])
def test_forward_shape(input_px, depth):
    model = UNet(UNetArch(input_px=input_px, base=4, depth=depth))
    assert model(torch.zeros(3, 3, input_px, input_px)).shape == (3, 1, input_px, input_px)


def test_bad_arch_raises():
    with pytest.raises(ValueError, match="multiple of 2"):
        UNetArch(input_px=60, depth=3)


def test_window_is_square_grown_and_centred():
    r0, c0, side = window(np.array([10, 20, 30, 60]), 0.25)
    assert side == 60  # longer side 40, grown by 25 % on each side
    assert (r0 + side / 2, c0 + side / 2) == (20, 40)


def test_cut_pads_outside_the_image():
    image = np.arange(25, dtype=np.uint8).reshape(5, 5)
    out = cut(image, -2, 3, 4)
    assert out.shape == (4, 4)
    assert np.all(out[:2] == 0) and np.all(out[:, 2:] == 0)
    assert np.array_equal(out[2:, :2], image[:2, 3:])


def test_weighted_bce_balances_classes():
    """With the foreground weighted by the background/foreground ratio, an all-background
    prediction costs as much on the few foreground pixels as a wrong all-foreground one on the rest."""
    target = torch.zeros(1, 1, 10, 10)
    target[..., :1, :] = 1.0  # 10 % foreground
    low, high = torch.full_like(target, -5.0), torch.full_like(target, 5.0)
    assert float(weighted_bce(low, target)) == pytest.approx(float(weighted_bce(high, target)), rel=0.01)


@pytest.mark.slow
def test_tiny_training_lowers_the_loss_and_segments():
    settings = SceneSettings(4, 128, 1.0, 6, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005))
    scenes = generate_scenes("cobble", settings, seed=9)
    recipe = Recipe(3, 1, 1, 1, 1, 1e-2, 1000, 1.0)  # 4 windows per step
    model, history = train_unet(scenes[:3], scenes[3:], UNetArch(input_px=32, base=4, depth=2), recipe, 8, seed=1)
    assert history["train_loss"][-1] < 0.7 * history["train_loss"][0]
    assert max(history["val_iou"]) > 0.6
    boxes = np.array([[10.0, 10.0, 40.0, 40.0]])
    (origin, prob), = segment_boxes(model, scenes[0].image, boxes)
    assert prob.shape == (42, 42) and origin == (4, 4) and 0 <= prob.min() and prob.max() <= 1


def test_mask_iou_by_hand():
    a = torch.zeros(1, 1, 4, 4)
    a[..., :2, :] = 1
    b = torch.zeros(1, 1, 4, 4)
    b[..., 1:3, :] = 1
    assert mask_iou(a, b) == pytest.approx([1 / 3])
