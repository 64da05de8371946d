"""The YOLO-style detector: NMS and AP on hand-made boxes, shapes, a tiny training run, weights."""

import numpy as np
import pytest
import torch

from gsmtools.recognition.checkpoint import load_weights, save_weights
from gsmtools.recognition.detector import (
    DetectorArch,
    YoloDetector,
    average_precision,
    box_iou,
    decode,
    detection_loss,
    load_detector,
    nms,
    prepare,
)
from gsmtools.recognition.training import Recipe, train_detector, visible_boxes
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes

TINY = DetectorArch(input_px=64, width=4)


def test_box_iou_by_hand():
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[0, 5, 10, 15], [20, 20, 30, 30], [0, 0, 10, 10]])
    assert box_iou(a, b) == pytest.approx(np.array([[50 / 150, 0.0, 1.0]]))


def test_nms_on_hand_made_boxes():
    """Two clusters of overlapping boxes and a loner: one box per cluster, highest score first."""
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [0, 1, 10, 11], [50, 50, 60, 60], [52, 50, 62, 60],
                      [30, 0, 40, 8]])
    scores = np.array([0.6, 0.9, 0.5, 0.7, 0.8, 0.3])
    assert list(nms(boxes, scores, 0.5)) == [1, 4, 5]
    # a high threshold keeps boxes whose IoU is below it: (1, 1, 11, 11) vs (0, 1, 10, 11) is 0.82
    assert list(nms(boxes, scores, 0.9)) == [1, 4, 3, 0, 2, 5]
    assert len(nms(np.zeros((0, 4)), np.zeros(0), 0.5)) == 0


def test_average_precision_by_hand():
    truth = [np.array([[0, 0, 10, 10], [20, 20, 30, 30]])]
    perfect = [(truth[0].astype(float), np.array([0.9, 0.8]))]
    assert average_precision(perfect, truth) == (1.0, 1.0, 1.0)
    # a false positive ranked last leaves AP at 1 but precision at 2/3
    with_fp = [(np.vstack([truth[0], [[50, 50, 60, 60]]]).astype(float), np.array([0.9, 0.8, 0.1]))]
    ap, precision, recall = average_precision(with_fp, truth)
    assert (ap, recall) == (1.0, 1.0) and precision == pytest.approx(2 / 3)
    # a false positive ranked first: precision 0, 1/2, 2/3 at recall 0, 1/2, 1; the interpolated
    # precision (the best at that recall or beyond) is 2/3 at both recall steps -> AP = 2/3
    fp_first = [(with_fp[0][0], np.array([0.5, 0.4, 0.9]))]
    assert average_precision(fp_first, truth)[0] == pytest.approx(2 / 3)
    # a duplicate of a matched box is a false positive
    dup = [(np.vstack([truth[0][:1], truth[0][:1]]).astype(float), np.array([0.9, 0.8]))]
    assert average_precision(dup, truth)[1:] == (0.5, 0.5)


def test_forward_and_decode_shapes():
    model = YoloDetector(DetectorArch(input_px=128, width=8))
    out = model(torch.zeros(2, 3, 128, 128))
    assert out.shape == (2, 7, 16, 16)  # 4 box + 1 objectness + 2 classes on the stride-8 grid
    boxes, obj, cls = decode(out)
    assert boxes.shape == (2, 256, 4) and obj.shape == (2, 256) and cls.shape == (2, 256, 2)
    assert torch.all(boxes[..., 2] > boxes[..., 0])


def test_bad_arch_raises():
    with pytest.raises(ValueError, match="multiple of 32"):
        DetectorArch(input_px=100)


@pytest.fixture(scope="module")
def tiny_scenes():
    settings = SceneSettings(6, 128, 1.0, 6, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005))
    return generate_scenes("cobble", settings, seed=4)


@pytest.mark.slow
def test_tiny_training_lowers_the_loss(tiny_scenes):
    """Forty steps on four 64 px inputs: the training loss falls by more than a third."""
    recipe = Recipe(4, 2, 1, 20, 2, 1e-2, 1000, 1.0)
    model, history = train_detector(tiny_scenes[:4], tiny_scenes[4:], TINY, recipe, seed=0)
    assert history["train_loss"][-1] < 0.66 * history["train_loss"][0]
    assert len(history["map50"]) == 20 and all(0 <= v <= 1 for v in history["map50"])


def test_loss_is_finite_without_targets():
    out = YoloDetector(TINY)(torch.zeros(1, 3, 64, 64))
    assert torch.isfinite(detection_loss(out, [np.zeros((0, 4))], [np.zeros(0, dtype=int)]))


def test_weights_round_trip_with_weights_only(tmp_path, tiny_scenes):
    model = YoloDetector(TINY).eval()
    path = tmp_path / "det.pt"
    save_weights(path, "detector", TINY, model.state_dict(), {"map50": [0.5]}, {"mm_per_px": 1.0, "image_px": 128})
    payload = torch.load(path, weights_only=True)  # plain types only
    assert payload["kind"] == "detector" and payload["arch"] == {"input_px": 64, "width": 4}
    back, payload = load_detector(path)
    assert payload["mm_per_px"] == 1.0
    x, _ = prepare(np.stack([tiny_scenes[0].image]), 64)
    # float16 storage: outputs agree to its round-off
    assert torch.allclose(back(x), model(x), atol=0.05)
    with pytest.raises(ValueError, match="does not hold unet"):
        load_weights(path, "unet")
    (tmp_path / "bad.pt").write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="not a readable weights file"):
        load_weights(tmp_path / "bad.pt", "detector")


def test_visible_boxes_are_the_fully_visible_particles(tiny_scenes):
    sc = tiny_scenes[0]
    boxes, labels = visible_boxes(sc)
    assert len(boxes) == sc.fully_visible.sum()
    for box, k in zip(boxes, labels):
        rows, cols = np.nonzero(sc.labels == k)
        assert tuple(box) == (rows.min(), cols.min(), rows.max() + 1, cols.max() + 1)


def test_weight_average_follows_the_model_at_zero_decay_and_lags_it_otherwise():
    """Decay 0 copies the model exactly; decay 0.9 after one step (ramped decay
    0.9 (1 - exp(-1/50)) = 0.0178) keeps that fraction of the starting weights."""
    from gsmtools.recognition.training import WeightAverage

    model = YoloDetector(TINY)
    start = {k: v.clone() for k, v in model.state_dict().items()}
    follow, lag = WeightAverage(model, 0.0), WeightAverage(model, 0.9)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(1.0)
    follow.update(model)
    lag.update(model)
    d = 0.9 * (1 - np.exp(-1 / 50))
    for name, value in model.state_dict().items():
        assert torch.equal(follow.model.state_dict()[name], value)
        if value.is_floating_point():
            assert torch.allclose(lag.model.state_dict()[name], d * start[name] + (1 - d) * value, atol=1e-6)


def test_recipe_rejects_a_weight_average_that_never_moves():
    with pytest.raises(ValueError, match="ema_decay"):
        Recipe(4, 2, 1, 20, 2, 1e-2, 1000, 1.0, ema_decay=1.0)


def test_flipped_predictions_mirror_with_the_image(tiny_scenes):
    """The four test-time flips form a group: with ``flips`` the detections of a column-mirrored
    image are the mirror images of the original's (same scores), which a wrong back-mapping breaks."""
    from gsmtools.recognition.detector import predict

    torch.manual_seed(3)
    model = YoloDetector(TINY).eval()
    image = tiny_scenes[0].image
    w = image.shape[1]
    (b, s, _), = predict(model, image[None], 0.001, 0.45, flips=True)
    (bm, sm, _), = predict(model, image[None, :, ::-1].copy(), 0.001, 0.45, flips=True)
    assert len(b) > 0 and len(b) == len(bm)
    mirrored = np.column_stack([b[:, 0], w - b[:, 3], b[:, 2], w - b[:, 1]])
    def in_order(boxes):
        return boxes[np.lexsort(np.round(boxes, 2).T[::-1])]

    assert np.allclose(in_order(mirrored), in_order(bm), atol=0.05)
    assert np.allclose(np.sort(s), np.sort(sm), atol=1e-4)


def test_photometric_randomisation():
    """No jitter and no grey leave a batch as it is; grey_fraction 1 makes the three channels equal
    (their mean); a jitter keeps values in [0, 1] and changes them."""
    from gsmtools.recognition.training import _photometric

    x = torch.rand(4, 3, 8, 8)
    assert torch.equal(_photometric(np.random.default_rng(0), x, 0.0, 0.0), x)
    grey = _photometric(np.random.default_rng(0), x, 0.0, 1.0)
    assert torch.allclose(grey, x.mean(1, keepdim=True).expand(-1, 3, -1, -1))
    jittered = _photometric(np.random.default_rng(0), x, 0.3, 0.0)
    assert jittered.min() >= 0 and jittered.max() <= 1 and not torch.allclose(jittered, x)
