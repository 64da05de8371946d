"""Real photographs (not in the repository): no crash, plausible counts and sizes against hand counts.

The photos live in ``/work/shared/data/real`` (README there); the tests skip when it is absent.
The FH photos are cobble-sand mixtures at 0.39 mm/px whose hand masks label every grain,
sand-sized ones included; they are compared with the hand-labelled whole grains (touching no
border) of at least 6.2 mm (200 px), and both recognisers keep only grains of 6.2-63 mm
(the settings of ``bench/real_photos.py``: the networks look at the photo resampled to ISO
14688-1 medium and coarse gravel, 6.3-63 mm). The detector + U-Net never saw these photos;
the shipped grain segmenter was trained on FH photos 1 and 2 and is scored on photo 3 only.

Oracle for "plausible" (bench/results/real_photos.md has the measured values): the count
within a factor 2 of the hand count and the median equivalent diameter within a factor 2
of the hand median. The count is what tells a working recogniser from one that is not:
the cobble detector trained without the photometric randomisation misses it by a factor
5-15 at the same settings (4 of 60, 4 of 26 grains). The size bound asks for the size class:
the hand's own 10th and 90th percentiles lie a factor 0.6-0.7 and 2.1-2.4 from its median,
so a median within a factor 2 is a typical hand grain, while grains at the synthetic
cobble's size (30 mm, a factor 3) or the sand's (1 mm) are not (measured: 1.1-1.5 for the
networks, 0.75-0.9 for the baseline). Coins (24) and candies (12 whole) have no scale: they
are read at a nominal 1 mm/px keeping objects of 30-90 px, and both recognisers must count
within 25 % of the truth (measured: 23 and 22 coins, 10 and 10 candies; the classical
baseline with polarity auto, which takes the candies to be darker than their white sheet).
"""

import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from gsmtools.io.images import read_image
from gsmtools.recognition import shipped_weights
from gsmtools.recognition.recognise import within_sizes

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from real_photos import FH_MM_PER_PX, FH_SIZE_MM, MIN_MM, OBJECT_SIZE_PX, recognisers, whole_hand_labels

REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "real"
if not REAL.is_dir():
    REAL = Path("/work/shared/data/real")
FH = sorted((REAL / "imagegrains_FH").glob("*_[0-9].jpg")) if REAL.is_dir() else []
WEIGHTS = shipped_weights("detector", "cobble").parent

pytestmark = [pytest.mark.skipif(not FH, reason=f"real photographs not found in {REAL} (see its README)"),
              pytest.mark.skipif(not shipped_weights("detector", "cobble").exists(),
                                 reason="shipped cobble weights missing (make weights)")]


@pytest.mark.slow
@pytest.mark.parametrize("photo", FH, ids=[p.stem for p in FH])
def test_fh_counts_and_sizes_are_plausible(photo):
    mask = cv2.imread(str(photo.with_name(photo.stem + "_mask.tif")), cv2.IMREAD_UNCHANGED)
    hand = whole_hand_labels(mask, FH_MM_PER_PX, MIN_MM)
    hand_mm = np.sqrt(4 * np.bincount(mask.ravel())[hand] / np.pi) * FH_MM_PER_PX
    image = read_image(photo)
    for name, rec in recognisers(WEIGHTS, FH_MM_PER_PX, FH_SIZE_MM).items():
        parts = within_sizes(rec.recognise(image), FH_MM_PER_PX, (MIN_MM, FH_SIZE_MM[1]))
        sizes = np.array([np.sqrt(4 * p.area_px / np.pi) * FH_MM_PER_PX for p in parts])
        assert len(hand) / 2 <= len(sizes) <= 2 * len(hand), (name, len(sizes), len(hand))
        assert np.median(hand_mm) / 2 <= np.median(sizes) <= 2 * np.median(hand_mm), name


@pytest.mark.parametrize("name,count", [("skimage/coins.png", 24), ("opencv/smarties.png", 12)])
def test_coins_and_candies_counts(name, count):
    if not (REAL / name).exists():
        pytest.skip(f"{REAL / name} not present")
    image = read_image(REAL / name)
    for method, rec in recognisers(WEIGHTS, 1.0, OBJECT_SIZE_PX).items():
        parts = within_sizes(rec.recognise(image), 1.0, OBJECT_SIZE_PX)
        assert all(p.bbox[2] > p.bbox[0] and 0 <= p.score <= 1 for p in parts)
        assert 0.75 * count <= len(parts) <= 1.25 * count, (method, len(parts))


GRAINS = shipped_weights("grains")
HELD_OUT = "3_P1060343_3"
F1_BOUND, IOU_BOUND = 0.68, 0.75  # measured 0.73 and 0.79 (bench/results/real_photos.md, fold 3)


@pytest.mark.slow
@pytest.mark.skipif(not GRAINS.exists(), reason="shipped grain segmenter missing (make weights)")
def test_grain_segmenter_on_the_fh_photo_it_never_saw():
    """The shipped segmenter was trained on FH photos 1 and 2 only; on photo 3, grain by grain (scored grains
    >= 200 px not touching the border, IoU >= 0.5), it must beat the bounds below, set under the values
    bench/results/real_photos.md measured (fold 3) and far above the detector + U-Net's (F1 0.36)."""
    import torch

    from gsmtools.config import load_config
    from gsmtools.recognition.scoring import score_grains

    from real_photos import MIN_AREA_PX, grain_recogniser, hand_mask

    payload = torch.load(GRAINS, weights_only=True)
    assert HELD_OUT not in {Path(n).stem for n in payload["train_photos"]}
    (photo,) = [p for p in FH if p.stem == HELD_OUT]
    cfg = load_config(Path(__file__).resolve().parents[2] / "config" / "config.yaml")
    parts = grain_recogniser(GRAINS, cfg, FH_MM_PER_PX, FH_SIZE_MM).recognise(read_image(photo))
    mask = hand_mask(photo)
    s = score_grains([np.flatnonzero(p.full_mask(mask.shape)) for p in parts], mask, MIN_AREA_PX)
    assert s.f1 >= F1_BOUND and s.mean_iou >= IOU_BOUND, s.as_dict()
