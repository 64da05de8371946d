"""Whole-file recognition: D_m and U_m files, folders of photos, bad input, the shipped weights."""

import numpy as np
import pytest
import torch

from gsmtools.cli import main
from gsmtools.pipeline import make_contours, make_detections
from gsmtools.recognition import WEIGHTS_DIR, shipped_weights
from gsmtools.recognition.checkpoint import save_weights
from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
from gsmtools.recognition.contours import ContourSettings, read_contours
from gsmtools.recognition.detector import DetectorArch, YoloDetector
from gsmtools.recognition.particles import read_detections
from gsmtools.recognition.recognise import NeuralRecogniser, _starts, recognise_folder
from gsmtools.recognition.unet import UNet, UNetArch
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes, write_scenes

MATERIALS = ("ballast", "cobble", "sand")
SETTINGS = SceneSettings(2, 128, 1.0, 6, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005))


@pytest.fixture(scope="module")
def scenes_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "cobble.h5"
    write_scenes(path, "cobble", generate_scenes("cobble", SETTINGS, seed=2))
    return path


@pytest.fixture(scope="module")
def untrained_weights(tmp_path_factory):
    """Weights of untrained tiny networks: they exercise the plumbing, not the accuracy."""
    torch.manual_seed(0)
    d = tmp_path_factory.mktemp("weights")
    extra = {"mm_per_px": 1.0, "image_px": 128}
    arch, uarch = DetectorArch(input_px=64, width=4), UNetArch(input_px=32, base=4, depth=2)
    save_weights(d / "det.pt", "detector", arch, YoloDetector(arch).state_dict(), {}, extra)
    save_weights(d / "unet.pt", "unet", uarch, UNet(uarch).state_dict(), {}, extra)
    return d / "det.pt", d / "unet.pt"


def test_detections_then_unet_contours(tmp_path, scenes_file, untrained_weights):
    det, unet = untrained_weights
    make_detections(scenes_file, det, {"score_threshold": 0.0, "nms_iou": 0.3, "flip_tta": True}, tmp_path / "det.h5")
    boxes = read_detections(tmp_path / "det.h5")
    assert boxes["boxes_px"].shape[1] == 4 and len(boxes["scores"]) == len(boxes["scene"]) > 0
    assert set(boxes["scene"]) <= {0, 1}
    contours_cfg = {"source": "unet", "resample_points": 64, "min_area_px": 1, "smooth_px": 0.7}
    try:
        make_contours(scenes_file, contours_cfg, tmp_path / "u.h5", {"detector": {}},
                      {"detections": tmp_path / "det.h5", "detector": det, "unet": unet}, body_class="coarse")
    except ValueError as exc:  # an untrained U-Net may find no foreground: then nothing is written
        assert "no particle" in str(exc) and not (tmp_path / "u.h5").exists()
        return
    contours, records, attrs = read_contours(tmp_path / "u.h5")
    assert attrs["source"] == "unet" and all(c.shape == (64, 2) for c in contours)
    assert np.all(records["mm_per_px"] == 1.0)


def test_classical_contours_file(tmp_path, scenes_file):
    """The contours take the class the config gives the material (here sand), not one read off its name."""
    cfg = {"source": "classical", "resample_points": 64, "min_area_px": 20, "smooth_px": 0.7}
    make_contours(scenes_file, cfg, tmp_path / "c.h5", {"classical": {"blur_px": 1.0, "open_px": 2, "min_area_px": 30}},
                  body_class="sand")
    contours, records, attrs = read_contours(tmp_path / "c.h5")
    assert attrs["source"] == "classical" and len(contours) >= 2
    assert set(records["class"]) == {"sand"}


def test_folder_with_corrupt_image_names_it_and_writes_nothing(tmp_path, scenes_file):
    import cv2

    folder = tmp_path / "photos"
    folder.mkdir()
    image = generate_scenes("cobble", SETTINGS, seed=3)[0].image
    cv2.imwrite(str(folder / "a.png"), image[..., ::-1])
    (folder / "b.jpg").write_bytes(b"\xff\xd8 truncated")
    rec = ClassicalRecogniser(ClassicalSettings(blur_px=1.0, open_px=2, min_area_px=30))
    with pytest.raises(ValueError, match="b.jpg is not a readable image"):
        recognise_folder(folder, tmp_path / "out.h5", lambda s: rec, "classical", "cobble", 1.0, ContourSettings())
    assert not (tmp_path / "out.h5").exists()
    (folder / "b.jpg").unlink()
    n_images, n = recognise_folder(folder, tmp_path / "out.h5", lambda s: rec, "classical", "cobble", 1.0,
                                   ContourSettings())
    assert n_images == 1 and n >= 2
    with pytest.raises(ValueError, match="no image"):
        recognise_folder(tmp_path, tmp_path / "x.h5", lambda s: rec, "classical", "cobble", 1.0, ContourSettings())


def test_cli_needs_a_scale(tmp_path, capsys):
    assert main(["recognise", str(tmp_path), "--out", str(tmp_path / "o.h5")]) == 2
    assert "--mm-per-px" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:  # refused by argparse (tests/reliability/test_cli_options.py)
        main(["recognise", str(tmp_path), "--mm-per-px", "0", "--out", str(tmp_path / "o.h5")])
    assert stop.value.code == 2
    assert "argument --mm-per-px: 0 is not allowed; give a number > 0" in capsys.readouterr().err


needs_shipped = pytest.mark.skipif(not all(shipped_weights(k, m).exists() for k in ("detector", "unet")
                                           for m in MATERIALS), reason="shipped weights not built (make weights)")


@needs_shipped
def test_shipped_weights_load_with_weights_only_and_fit_the_budget():
    total = sum(p.stat().st_size for p in WEIGHTS_DIR.glob("*.pt"))
    assert total <= 5 * 2**20
    for path in WEIGHTS_DIR.glob("*.pt"):
        payload = torch.load(path, weights_only=True)
        assert payload["kind"] in ("detector", "unet", "grains")
        assert payload["mm_per_px" if payload["kind"] != "grains" else "min_grain_px"] > 0


def test_tiles_cover_the_image_with_half_overlap():
    assert _starts(100, 128) == [0]
    assert _starts(1000, 512) == [0, 256, 488]
    starts = _starts(700, 128)
    assert starts[0] == 0 and starts[-1] == 700 - 128 and max(np.diff(starts)) <= 64


def test_large_photo_is_tiled_and_rescaled(untrained_weights):
    """A 300 px photo at half the training scale is resampled to 150 px, then cut into 2 x 2 tiles of 128 px."""
    det, unet = untrained_weights
    rec = NeuralRecogniser(det, unet, 0.0, 0.3, mm_per_px=0.5)  # weights trained at 1.0 mm/px
    image = generate_scenes("cobble", SceneSettings(1, 300, 0.5, 20, ShapeModel(11.0, 1.5, 0.8, 0.1, 0.5, 0.005)),
                            seed=1)[0].image
    boxes, scores, classes = rec.detect(image)
    assert len(boxes) > 0 and len(boxes) == len(scores) == len(classes)
    centres = 0.5 * (boxes[:, :2] + boxes[:, 2:])
    assert centres.min() >= -8 and centres.max() <= 308


def test_folder_scale_from_the_board(tmp_path):
    """--board: the scale of each photo is found from its board; particles on the board are dropped."""
    import cv2

    from gsmtools.scenes.board import draw_board

    folder = tmp_path / "photos"
    folder.mkdir()
    image = generate_scenes("cobble", SceneSettings(1, 600, 0.35, 25, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005)),
                            seed=8)[0].image
    draw_board(image, (300, 300), 0.3, 0.35)
    cv2.imwrite(str(folder / "board.png"), image[..., ::-1])
    rec = ClassicalRecogniser(ClassicalSettings(min_area_px=200))
    recognise_folder(folder, tmp_path / "out.h5", lambda s: rec, "classical", "cobble", None, ContourSettings())
    contours, records, _ = read_contours(tmp_path / "out.h5")
    assert records["mm_per_px"] == pytest.approx(np.full(len(contours), 0.35), rel=1e-3)
    centres = 0.5 * (records["bbox_px"][:, :2] + records["bbox_px"][:, 2:])
    assert np.all(np.abs(centres - 300).max(axis=1) > 0.5 * 150 / 0.35 - 1)  # none on the board
    with pytest.raises(ValueError, match="board.png.*--mm-per-px"):
        cv2.imwrite(str(folder / "board.png"), np.full((100, 100, 3), 90, np.uint8))
        recognise_folder(folder, tmp_path / "o2.h5", lambda s: rec, "classical", "cobble", None, ContourSettings())


def test_size_range_sets_the_zoom_and_filters(tmp_path, untrained_weights):
    """Grains of 10-40 mm at 0.5 mm/px (geometric mean 20 mm = 40 px) against a median training
    particle of 60 px: the photo is enlarged 1.5 times. Weights that do not record their
    particles' size, a range without a scale and an empty range are refused."""
    from gsmtools.recognition.particles import Particle
    from gsmtools.recognition.recognise import within_sizes

    det, unet = untrained_weights
    payload = torch.load(det, weights_only=True)
    sized = tmp_path / "sized.pt"
    torch.save({**payload, "particle_px": 60.0}, sized)
    assert NeuralRecogniser(sized, unet, 0.3, 0.45, 0.5, (10.0, 40.0)).zoom == pytest.approx(1.5)
    with pytest.raises(ValueError, match="particle_px"):
        NeuralRecogniser(det, unet, 0.3, 0.45, 0.5, (10.0, 40.0))
    with pytest.raises(ValueError, match="mm_per_px"):
        NeuralRecogniser(sized, unet, 0.3, 0.45, None, (10.0, 40.0))
    with pytest.raises(ValueError, match="smallest < largest"):
        NeuralRecogniser(sized, unet, 0.3, 0.45, 0.5, (40.0, 10.0))
    # squares of 10 x 10 and 30 x 30 px: equivalent diameters 5.6 and 16.9 mm at 0.5 mm/px
    parts = [Particle(bbox=(0, 0, n, n), score=0.9, cls="coarse", origin=(0, 0), prob=np.ones((n, n), np.float32))
             for n in (10, 30)]
    assert [p.bbox[2] for p in within_sizes(parts, 0.5, (10.0, 40.0))] == [30]


@pytest.fixture(scope="module")
def untrained_grains(tmp_path_factory):
    from gsmtools.recognition.segmenter import GrainNet, SegmenterArch

    torch.manual_seed(0)
    arch = SegmenterArch(base=4, depth=2)
    path = tmp_path_factory.mktemp("grains") / "grains.pt"
    save_weights(path, "grains", arch, GrainNet(arch).state_dict(), {},
                 {"min_grain_px": 16.0, "median_view_px": 24.0, "boundary_px": 2})
    return path


def test_grain_contours_of_scenes(tmp_path, scenes_file, untrained_grains):
    """contours.source grains: the segmenter on each scene, no size range (untrained: plumbing)."""
    cfg = {"source": "grains", "resample_points": 64, "min_area_px": 20, "smooth_px": 0.7}
    knobs = {"grains": {"tile_px": 64, "overlap_px": 16, "interior_threshold": 0.5, "foreground_threshold": 0.5}}
    try:
        make_contours(scenes_file, cfg, tmp_path / "g.h5", knobs, {"grains": untrained_grains}, body_class="coarse")
    except ValueError as exc:  # no grain found (untrained), or none to estimate the zoom from: nothing written
        assert "no grain" in str(exc) or "no particle" in str(exc)
        assert not (tmp_path / "g.h5").exists()
        return
    contours, records, attrs = read_contours(tmp_path / "g.h5")
    assert attrs["source"] == "grains" and all(c.shape == (64, 2) for c in contours)


def _disc_photos(folder, diameters_px):
    """Photos of light discs on a dark ground, touching none of each other nor the border."""
    import cv2

    folder.mkdir()
    for i, d in enumerate(diameters_px):
        image = np.full((160, 160, 3), 40, np.uint8)
        for r in (40, 110):
            for c in (40, 110):
                cv2.circle(image, (c, r), d // 2, (200, 190, 180), -1, lineType=cv2.LINE_8)
        cv2.imwrite(str(folder / f"p{i}.png"), image)


def _threshold_oracle(model, view, tile_px, overlap_px, flips=False):
    """Class probabilities a perfect segmenter would give for light grains on a dark ground."""
    from scipy import ndimage

    from gsmtools.recognition.grain_training import targets

    labels, _ = ndimage.label(view.mean(axis=2) > 120)
    ones = np.ones(labels.shape, bool)
    t = targets(labels, ones, ones, 2)
    return np.stack([(t == k).astype(np.float32) for k in range(3)])


def test_cli_recognise_grains_writes_the_grain_size_distribution(tmp_path, monkeypatch, untrained_grains, capsys):
    """gsm recognise --method grains: contours of every grain and, per photo, D16/D50/D84 of the b-axis and
    equivalent diameter in mm (discs of 30 and 44 px at 0.5 mm/px: 15 and 22 mm), and the figure."""
    from gsmtools.recognition import grains
    from gsmtools.recognition.gsd import GrainSizes

    monkeypatch.setattr(grains, "predict_probs", _threshold_oracle)
    _disc_photos(tmp_path / "photos", (30, 44))
    out = tmp_path / "g.h5"
    assert main(["recognise", str(tmp_path / "photos"), "--mm-per-px", "0.5", "--size-mm", "8", "40", "--method",
                 "grains", "--weights", str(untrained_grains), "--out", str(out)]) == 0
    assert "g_gsd.png" in capsys.readouterr().out
    assert (tmp_path / "g_gsd.png").stat().st_size > 0
    contours, records, attrs = read_contours(out)
    assert attrs["source"] == "grains" and len(contours) == 8
    gsd = GrainSizes.read(out)
    assert [p.rsplit("/", 1)[-1] for p in gsd.image] == ["p0.png", "p1.png"] and list(gsd.count) == [4, 4]
    for k, d_mm in enumerate((15.0, 22.0)):  # a disc of radius r drawn by OpenCV holds about pi r^2 pixels
        assert gsd.d_equiv_mm[k] == pytest.approx(np.full(3, d_mm), rel=0.03)
        assert gsd.b_axis_mm[k] == pytest.approx(np.full(3, d_mm), rel=0.03)
    assert main(["recognise", str(tmp_path / "photos"), "--mm-per-px", "0.5", "--weights", str(untrained_grains),
                 "--out", str(out)]) == 2
    assert "--method grains" in capsys.readouterr().err
