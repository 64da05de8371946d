"""The grain segmenter: targets, instance splitting, views back to photos, scores, grain sizes, tiles, weights."""

import dataclasses

import cv2
import h5py
import numpy as np
import pytest
import torch

from gsmtools.recognition.checkpoint import save_weights
from gsmtools.recognition.grain_training import IGNORE, View, photometric, random_crop, targets
from gsmtools.recognition.grains import GrainRecogniser, particles_of, split_grains
from gsmtools.recognition.gsd import GrainSizes, grain_measures, percentiles
from gsmtools.recognition.realdata import LabelledPhoto
from gsmtools.recognition.scoring import labels_to_masks, score_grains
from gsmtools.recognition.segmenter import GrainNet, SegmenterArch, predict_probs, view_zoom


def _disc(shape, centre, radius):
    rr, cc = np.indices(shape)
    return (rr - centre[0]) ** 2 + (cc - centre[1]) ** 2 <= radius**2


def _touching_discs(shape=(60, 100)):
    """Two discs of radius 15 whose masks touch along a column (labels 1 | 2)."""
    a, b = _disc(shape, (30, 30), 15), _disc(shape, (30, 58), 15)
    lab = np.zeros(shape, np.int32)
    lab[a] = 1
    lab[b & ~a & (np.indices(shape)[1] >= 44)] = 2
    return lab


def test_targets_band_inside_each_grain():
    lab = _touching_discs()
    ones = np.ones(lab.shape, bool)
    t = targets(lab, ones, ones, boundary_px=2)
    assert set(np.unique(t)) == {0, 1, 2}
    # interior = the grain shrunk by the band: erosion by a 5 x 5 square, labels kept apart
    for k in (1, 2):
        eroded = cv2.erode((lab == k).astype(np.uint8), np.ones((5, 5), np.uint8), borderType=cv2.BORDER_CONSTANT,
                           borderValue=0).astype(bool)
        assert np.array_equal((t == 1) & (lab == k), eroded)
    assert np.all(t[lab == 0] == 0)
    # the interiors of the two touching grains lie at least 2 x 2 + 1 pixels apart
    from scipy import ndimage

    far = ndimage.distance_transform_edt(~((t == 1) & (lab == 1)))
    assert far[(t == 1) & (lab == 2)].min() >= 5


def test_targets_unknown_and_photo_edge():
    lab = np.zeros((40, 40), np.int32)
    lab[10:30, 0:20] = 1  # cut by the photo's left edge
    known = np.zeros((40, 40), bool)
    known[10:30, 0:20] = True  # a partial photo: only the grain is labelled
    inside = np.ones((40, 40), bool)
    t = targets(lab, known, inside, boundary_px=1)
    assert np.all(t[~known] == IGNORE)
    assert t[20, 19] == 2  # next to the unlabelled area: the polygon's edge is the grain's edge
    assert t[20, 0] == 1  # at the photo's edge: the grain goes on beyond it, no boundary
    inside[:, :5] = False  # now the first columns lie beyond the photo (a crop reaching past its edge)
    t = targets(lab, known, inside, boundary_px=1)
    assert np.all(t[:, :5] == IGNORE) and t[20, 5] == 1  # no boundary against the unknown beyond the photo


def test_random_crop_keeps_labels_on_the_pixels():
    rng = np.random.default_rng(3)
    lab = _touching_discs((120, 120))
    image = np.zeros((120, 120, 3), np.uint8)
    image[lab == 1] = (200, 50, 50)
    image[lab == 2] = (50, 200, 50)
    view = View(name="v", image=image, labels=lab, known=np.ones(lab.shape, bool), partial=False, zoom=1.0)
    for _ in range(20):
        img, crop_lab, known, inside = random_crop(rng, view, 64, 1.5)
        red = (img[..., 0] > 150) & inside
        green = (img[..., 1] > 150) & inside
        # colours and labels were warped by the same map: they agree but for the rims (interpolation)
        assert np.mean(crop_lab[red] == 1) > 0.9 if red.sum() > 20 else True
        assert np.mean(crop_lab[green] == 2) > 0.9 if green.sum() > 20 else True
        assert np.all(crop_lab[~inside] == 0) and not known[~inside].any()
    assert photometric(rng, img, 0.3, 1.0).std(axis=2).max() == 0  # grey levels


def _probs_of(lab, boundary_px=2):
    ones = np.ones(lab.shape, bool)
    t = targets(lab, ones, ones, boundary_px)
    return np.stack([(t == k).astype(np.float32) for k in range(3)])


def test_split_grains_separates_touching_grains():
    lab = _touching_discs()
    out = split_grains(_probs_of(lab), 0.5, 0.5, grow_px=5)
    assert out.max() == 2
    score = score_grains(labels_to_masks(out), lab, 100)
    assert score.f1 == 1.0 and score.mean_iou == 1.0
    merged = split_grains(_probs_of((lab > 0).astype(np.int32)), 0.5, 0.5, grow_px=5)
    assert merged.max() == 1  # without a boundary between them they are one grain


def test_particles_of_a_finer_view_keep_area_and_place():
    shape = (80, 90)
    truth = _disc(shape, (40, 45), 12)
    for zoom in (0.5, 1.0, 2.0, 3.0):
        hv, wv = int(round(80 * zoom)), int(round(90 * zoom))
        view_lab = _disc((hv, wv), ((40 + 0.5) * zoom - 0.5, (45 + 0.5) * zoom - 0.5), 12 * zoom).astype(np.int32)
        (p,) = particles_of(view_lab, np.ones((hv, wv)), shape, 10, "coarse")
        mask = p.full_mask(shape)
        rows, cols = np.nonzero(mask)
        assert abs(rows.mean() - 40) < 0.1 and abs(cols.mean() - 45) < 0.1, zoom  # no half-pixel shift
        assert abs(mask.sum() / truth.sum() - 1) < 0.02, zoom
        # the view's own rasterisation limits the agreement: a disc of radius 6 view pixels at zoom 0.5
        assert np.sum(mask & truth) / np.sum(mask | truth) > (0.92 if zoom < 1 else 0.98), zoom
    edge = np.zeros(shape, np.int32)
    edge[0:20, 10:30] = 1
    assert particles_of(edge, np.ones(shape), shape, 10, "coarse") == []  # cut by the border


def test_scores_by_hand():
    truth = np.zeros((60, 100), np.int64)
    truth[10:30, 10:30] = 1  # 400 px
    truth[10:30, 50:70] = 2
    truth[40:45, 40:45] = 3  # 25 px: not scored
    truth[0:20, 80:100] = 4  # cut by the border: not scored
    w = truth.shape[1]

    def box(r0, r1, c0, c1):
        rr, cc = np.mgrid[r0:r1, c0:c1]
        return (rr * w + cc).ravel()

    masks = [box(10, 30, 10, 30),  # exact: IoU 1
             box(10, 30, 55, 75),  # shifted by a quarter: IoU 300 / 500 = 0.6
             box(40, 45, 40, 45),  # matches the small grain: neither right nor wrong
             box(40, 58, 80, 98)]  # nothing there: a false grain
    s = score_grains(masks, truth, 100)
    assert (s.hand, s.matched, s.recognised, s.hits) == (2, 2, 3, 2)
    assert s.recall == 1.0 and s.precision == pytest.approx(2 / 3)
    assert s.mean_iou == pytest.approx((1.0 + 0.6) / 2)
    assert s.f1 == pytest.approx(2 * (2 / 3) / (2 / 3 + 1))
    partial = score_grains(masks, truth, 100, known=truth > 0)
    assert np.isnan(partial.precision) and partial.recall == 1.0


def _circle(d, n=256):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([0.5 * d * np.cos(t), 0.5 * d * np.sin(t)])


def test_grain_sizes_of_circles_and_rectangles():
    rect = np.array([[0, 0], [30, 0], [30, 10], [0, 10]], float)
    b, d = grain_measures([_circle(10.0), rect])
    assert b == pytest.approx([10.0, 10.0], rel=2e-3)
    assert d == pytest.approx([10.0, np.sqrt(4 * 300 / np.pi)], rel=2e-3)
    sizes = [_circle(v) for v in (1, 2, 3, 4, 5)]
    gsd = GrainSizes.of(sizes + [_circle(7)], ["a"] * 5 + ["b"], ["a", "b", "empty"])
    assert list(gsd.count) == [5, 1, 0]
    assert gsd.d_equiv_mm[0] == pytest.approx(np.percentile([1, 2, 3, 4, 5], [16, 50, 84]), rel=1e-3)
    assert gsd.d_equiv_mm[1] == pytest.approx([7, 7, 7], rel=1e-3) and np.isnan(gsd.d_equiv_mm[2]).all()
    assert np.isnan(percentiles(np.zeros(0))).all()


def test_grain_sizes_round_trip(tmp_path):
    gsd = GrainSizes.of([_circle(3.0), _circle(4.0)], ["p.jpg", "p.jpg"], ["p.jpg"])
    with h5py.File(tmp_path / "c.h5", "w") as f:
        gsd.write(f.create_group("gsd"))
    back = GrainSizes.read(tmp_path / "c.h5")
    assert list(back.image) == ["p.jpg"] and np.allclose(back.b_axis_mm, gsd.b_axis_mm)


def test_view_zoom():
    assert view_zoom(0.39, 6.3, 24) == pytest.approx(24 * 0.39 / 6.3)
    with pytest.raises(ValueError):
        view_zoom(0.0, 6.3, 24)


def test_tiles_cover_the_view_and_sum_to_one():
    torch.manual_seed(0)
    model = GrainNet(SegmenterArch(base=4, depth=2)).eval()
    rng = np.random.default_rng(0)
    for shape in ((20, 30), (100, 150)):
        view = rng.integers(0, 255, (*shape, 3), dtype=np.uint8)
        prob = predict_probs(model, view, 64, 16)
        assert prob.shape == (3, *shape) and np.allclose(prob.sum(0), 1, atol=1e-5)
    with pytest.raises(ValueError, match="multiple of 4"):
        predict_probs(model, view, 66, 16)


def test_untrained_recogniser_runs_and_checks_its_range(tmp_path):
    torch.manual_seed(0)
    arch = SegmenterArch(base=4, depth=2)
    save_weights(tmp_path / "g.pt", "grains", arch, GrainNet(arch).state_dict(), {},
                 {"min_grain_px": 20.0, "median_view_px": 30.0, "boundary_px": 2})
    image = np.random.default_rng(1).integers(0, 255, (70, 90, 3), dtype=np.uint8)
    rec = GrainRecogniser(tmp_path / "g.pt", 0.5, (5.0, 50.0), tile_px=64, overlap_px=16)
    assert rec.zoom == pytest.approx(2.0)
    for p in rec.recognise(image):
        assert 0 <= p.score <= 1 and p.bbox[0] > 0 and p.bbox[2] < 70
    with pytest.raises(ValueError, match="outside"):
        GrainRecogniser(tmp_path / "g.pt", 0.001, (5.0, 50.0))
    with pytest.raises(ValueError, match="needs the scale"):
        GrainRecogniser(tmp_path / "g.pt", None, (5.0, 50.0))
    with pytest.raises(ValueError, match="does not hold grains weights"):
        save_weights(tmp_path / "d.pt", "detector", arch, GrainNet(arch).state_dict(), {})
        GrainRecogniser(tmp_path / "d.pt")


def test_labelled_photo_refuses_a_bad_scale():
    with pytest.raises(ValueError, match=r"p\.jpg: scale must be > 0 mm/px"):
        LabelledPhoto("p.jpg", np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4), np.int32), np.ones((4, 4), bool),
                      0.0, (1.0, 2.0))


def _disc_photo(seed, n=96, count=9):
    """Touching discs of random grey levels on a noisy ground, fully labelled."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((n, n), np.int32)
    image = rng.normal(90, 12, (n, n)).astype(np.float32)
    k = 0
    for r in range(14, n - 10, 24):
        for c in range(14, n - 10, 24):
            k += 1
            disc = _disc((n, n), (r + rng.uniform(-2, 2), c + rng.uniform(-2, 2)), rng.uniform(11, 13.5))
            labels[disc & (labels == 0)] = k
            image[disc] = rng.uniform(140, 220) + rng.normal(0, 6, disc.sum())
    rgb = np.clip(np.repeat(image[..., None], 3, axis=2), 0, 255).astype(np.uint8)
    return LabelledPhoto(f"discs {seed}", rgb, labels, np.ones((n, n), bool), 1.0, (20.0, 30.0))


@pytest.mark.slow
def test_training_learns_to_split_touching_grains(tmp_path):
    """A small segmenter trained briefly on touching discs finds the discs of an unseen photo one by one."""
    from gsmtools.recognition.grain_training import GrainRecipe, train_segmenter

    recipe = GrainRecipe(steps=150, batch=4, crop_px=64, lr=5e-3, weight_decay=1e-4, boundary_px=2,
                         boundary_weight=3.0, zoom_jitter=1.1, colour_jitter=0.05, grey_fraction=0.0, ema_decay=0.9,
                         val_every=150)
    views = [View.of(_disc_photo(s), 20.0, False) for s in range(4)]
    test = View.of(_disc_photo(99), 20.0, False)
    arch = SegmenterArch(base=4, depth=2)
    model, history = train_segmenter([(views, 1.0)], {"test": [test]}, arch, recipe, 20.0, seed=0)
    assert history["test_f1"][-1] >= 0.8 and history["test_mean_iou"][-1] >= 0.8, history
    save_weights(tmp_path / "g.pt", "grains", arch, model.state_dict(), history,
                 {"min_grain_px": 20.0, "median_view_px": 25.0, "boundary_px": 2})
    rec = GrainRecogniser(tmp_path / "g.pt", 1.0, (20.0, 30.0), tile_px=64, overlap_px=16)
    parts = rec.recognise(test.image)
    score = score_grains([np.flatnonzero(p.full_mask(test.labels.shape)) for p in parts], test.labels, 300)
    assert score.f1 >= 0.8 and score.mean_iou >= 0.8


def test_wide_size_range_is_cut_into_passes(tmp_path):
    """6.3-63 mm (ratio 10) is one pass; 2-200 mm (ratio 100) two passes of ratio 10, coarsest first; without a
    size range, the photo's pixels."""
    torch.manual_seed(0)
    arch = SegmenterArch(base=4, depth=2)
    save_weights(tmp_path / "g.pt", "grains", arch, GrainNet(arch).state_dict(), {},
                 {"min_grain_px": 16.0, "median_view_px": 30.0, "boundary_px": 2})
    one = GrainRecogniser(tmp_path / "g.pt", 0.4, (6.3, 63.0))
    assert one.passes == [(pytest.approx(16 * 0.4 / 6.3), 0.0)]
    two = GrainRecogniser(tmp_path / "g.pt", 0.5, (2.0, 200.0))
    assert [z for z, _ in two.passes] == pytest.approx([16 * 0.5 / 20.0, 16 * 0.5 / 2.0])
    assert two.passes[0][1] == pytest.approx(20.0 / 0.5) and two.passes[1][1] == 0.0
    assert two.zoom == pytest.approx(4.0)
    # no size range: 16 px (zoom 1) to half the shorter side, 16-64 px and 64-256 px for a 512 x 600 photo
    free = GrainRecogniser(tmp_path / "g.pt", tile_px=64, overlap_px=16)
    assert free.passes == [] and free.zoom is None
    free.recognise(np.zeros((512, 600, 3), np.uint8))
    assert free.last_passes == [(pytest.approx(0.25), pytest.approx(64.0)), (pytest.approx(1.0), 0.0)]
    free.recognise(np.zeros((40, 30, 3), np.uint8))  # smaller than 2 x 16 px: one pass at zoom 1
    assert free.last_passes == [(pytest.approx(1.0), 0.0)]


def test_passes_keep_each_grain_once(tmp_path, monkeypatch):
    """Discs of 20 and 150 px, range 15-300 mm at 1 mm/px: each found once, the large one from the coarse pass."""
    from scipy import ndimage

    from gsmtools.recognition import grains

    def oracle(model, view, tile_px, overlap_px, flips=False):
        labels, _ = ndimage.label(view.mean(axis=2) > 120)
        ones = np.ones(labels.shape, bool)
        t = targets(labels, ones, ones, 2)
        return np.stack([(t == k).astype(np.float32) for k in range(3)])

    monkeypatch.setattr(grains, "predict_probs", oracle)
    image = np.full((300, 400, 3), 30, np.uint8)
    cv2.circle(image, (120, 150), 75, (210, 210, 210), -1)
    for r, c in ((40, 300), (150, 320), (250, 300)):
        cv2.circle(image, (c, r), 10, (210, 210, 210), -1)
    torch.manual_seed(0)
    arch = SegmenterArch(base=4, depth=2)
    save_weights(tmp_path / "g.pt", "grains", arch, GrainNet(arch).state_dict(), {},
                 {"min_grain_px": 16.0, "median_view_px": 30.0, "boundary_px": 2})
    rec = GrainRecogniser(tmp_path / "g.pt", 1.0, (15.0, 300.0), tile_px=64, overlap_px=16)
    assert len(rec.passes) == 2
    parts = rec.recognise(image)
    sizes = sorted(np.sqrt(4 * p.area_px / np.pi) for p in parts)
    assert (len(parts) == 4 and sizes[:3] == pytest.approx([21, 21, 21], rel=0.1)
            and sizes[3] == pytest.approx(151, rel=0.03))


@pytest.mark.slow
def test_rule_train_grains_end_to_end(tmp_path):
    """make_grain_weights on a tiny config: a label-image set (train), a partial COCO set (val), synthetic
    scenes; weights load with weights_only and record what they were trained on; the curves are drawn; a
    second run gives the same weights bit for bit (what `make weights` relies on to reproduce the shipped ones)."""
    import json

    from gsmtools.pipeline import make_grain_weights

    folder = tmp_path / "photos"
    folder.mkdir()
    for s in range(2):
        photo = _disc_photo(s)
        cv2.imwrite(str(folder / f"d{s}.png"), photo.image)
        cv2.imwrite(str(folder / f"d{s}_mask.png"), photo.labels.astype(np.uint16))
    coco = tmp_path / "val.json"
    coco.write_text(json.dumps({"images": [{"id": 1, "file_name": "x/d0.png", "height": 96, "width": 96}],
                                "annotations": [{"id": 1, "image_id": 1, "category_id": 1,
                                                 "segmentation": [[2, 2, 25, 2, 25, 25, 2, 25]]}],
                                "categories": [{"id": 1, "name": "grain"}]}))
    grains_cfg = {
        "arch": {"base": 4, "depth": 2}, "min_grain_px": 20.0,
        "recipe": {"steps": 4, "batch": 2, "crop_px": 32, "lr": 1e-3, "weight_decay": 0.0, "boundary_px": 1,
                   "boundary_weight": 2.0, "zoom_jitter": 1.2, "colour_jitter": 0.1, "grey_fraction": 0.5,
                   "ema_decay": 0.5, "val_every": 2},
        "synthetic": {"material": "cobble", "train_scenes": 1, "val_scenes": 0, "size_mm": [20.0, 40.0], "weight": 0.5},
        "sets": [{"name": "discs", "split": "train", "weight": 1.0, "folder": str(folder), "format": "label_image",
                  "suffix": "_mask.png", "mm_per_px": 1.0, "size_mm": [20.0, 30.0], "partial": False},
                 {"name": "val", "split": "val", "folder": str(folder), "format": "coco", "coco": str(coco),
                  "mm_per_px": 1.0, "size_mm": [20.0, 30.0], "partial": True}]}
    from gsmtools.scenes.shape_model import ShapeModel

    materials = {"cobble": {"scenes": {"count": 1, "image_size_px": 128, "mm_per_px": 0.5, "particles_per_scene": 6},
                            "shape": dataclasses.asdict(ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005))}}
    make_grain_weights(grains_cfg, materials, 7, tmp_path / "g.pt", tmp_path / "g.png")
    payload = torch.load(tmp_path / "g.pt", weights_only=True)
    assert payload["kind"] == "grains" and payload["min_grain_px"] == 20.0 and payload["boundary_px"] == 1
    assert sorted(n.rsplit("/", 1)[-1] for n in payload["train_photos"]) == ["d0.png", "d1.png"]
    assert payload["val_sets"] == ["val"] and payload["history"]["step"] == [2, 4]
    assert "val_recall" in payload["history"] and (tmp_path / "g.png").stat().st_size > 0
    GrainRecogniser(tmp_path / "g.pt", 1.0, (20.0, 30.0), tile_px=64, overlap_px=16).recognise(photo.image)
    make_grain_weights(grains_cfg, materials, 7, tmp_path / "again.pt", tmp_path / "again.png")
    again = torch.load(tmp_path / "again.pt", weights_only=True)["state_dict"]
    assert again.keys() == payload["state_dict"].keys()
    assert all(torch.equal(again[k], v) for k, v in payload["state_dict"].items())


def test_training_stopped_midway_resumes_to_the_same_weights(tmp_path, monkeypatch):
    """A training killed after step 7 of 12 and started again ends bitwise where an unbroken one does, with
    the same history; its state file is gone at the end; a state of another training is not resumed."""
    from gsmtools.recognition import grain_training as gt
    from gsmtools.recognition.checkpoint import load_training_state, save_training_state

    recipe = gt.GrainRecipe(steps=12, batch=2, crop_px=32, lr=5e-3, weight_decay=1e-4, boundary_px=2,
                            boundary_weight=3.0, zoom_jitter=1.1, colour_jitter=0.05, grey_fraction=0.2,
                            ema_decay=0.9, val_every=5)
    views = [View.of(_disc_photo(s, n=64, count=4), 20.0, False) for s in range(2)]
    val = {"test": [View.of(_disc_photo(9, n=64), 20.0, False)]}
    arch = SegmenterArch(base=4, depth=2)
    unbroken, history = gt.train_segmenter([(views, 1.0)], val, arch, recipe, 20.0, seed=3)

    state = tmp_path / "g.training.pt"
    batch, calls = gt._batch, []

    def dies_at_step_8(*args):
        calls.append(1)
        if len(calls) == 8:
            raise KeyboardInterrupt("killed")
        return batch(*args)

    monkeypatch.setattr(gt, "_batch", dies_at_step_8)
    with pytest.raises(KeyboardInterrupt):
        gt.train_segmenter([(views, 1.0)], val, arch, recipe, 20.0, seed=3, state_path=state, state_every_s=0.0)
    monkeypatch.setattr(gt, "_batch", batch)
    fingerprint = gt.training_fingerprint([(views, 1.0)], val, arch, recipe, 20.0, 3)
    assert load_training_state(state, fingerprint)["step"] == 7
    assert load_training_state(state, gt.training_fingerprint([(views, 1.0)], val, arch, recipe, 20.0, 4)) is None
    resumed, history2 = gt.train_segmenter([(views, 1.0)], val, arch, recipe, 20.0, seed=3, state_path=state,
                                           state_every_s=0.0)
    assert not state.exists()
    for (name, a), b in zip(unbroken.state_dict().items(), resumed.state_dict().values()):
        assert torch.equal(a, b), name
    assert history2["step"] == [5, 10, 12] and history2.keys() == history.keys()
    np.testing.assert_equal({k: v for k, v in history2.items() if k != "seconds"},  # NaN scores equal too
                            {k: v for k, v in history.items() if k != "seconds"})
    # an unreadable state file, or one of another kind, is ignored, not trusted
    state.write_bytes(b"not a torch file")
    assert load_training_state(state, fingerprint) is None
    save_training_state(state, fingerprint, {"step": 1})
    assert load_training_state(state, fingerprint) == {"kind": "training state", "fingerprint": fingerprint, "step": 1}
