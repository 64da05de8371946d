"""Real photographs (not in the repository): no crash, plausible counts and sizes against hand masks.

The photos live in ``/work/shared/data/real`` (README there); the tests skip when it is absent.
The FH photos are cobble-sand mixtures at 0.39 mm/px whose hand masks label every grain,
sand-sized ones included. Both recognisers are told to ignore grains under 200 px (6.2 mm
equivalent diameter; the baseline through ``min_area_px``, the networks by what they were
trained on, synthetic cobble of about 30 mm), so they are compared with the hand-labelled
whole grains of at least that size. Oracle for "plausible": neither should reproduce the
hand count (they were not trained on these photos), but a recogniser that works finds some
grains, does not invent more than three times as many as there are, and the grains it
finds have a median equivalent diameter between a third of the hand median and the
largest hand grain.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

from gsmtools.recognition import shipped_weights
from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
from gsmtools.recognition.recognise import NeuralRecogniser, read_image

REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "real"
if not REAL.is_dir():
    REAL = Path("/work/shared/data/real")
FH = sorted((REAL / "imagegrains_FH").glob("*_[0-9].jpg")) if REAL.is_dir() else []
FH_MM_PER_PX = 0.39
MIN_AREA_PX = 200
REAL_SCORE_THRESHOLD = 0.1  # the synthetic-trained detector is under-confident on real photos (README)

pytestmark = pytest.mark.skipif(not FH, reason=f"real photographs not found in {REAL} (see its README)")


def recognisers():
    out = {"classical": ClassicalRecogniser(ClassicalSettings(min_area_px=MIN_AREA_PX))}
    det, unet = shipped_weights("detector", "cobble"), shipped_weights("unet", "cobble")
    if det.exists() and unet.exists():
        out["unet"] = NeuralRecogniser(det, unet, REAL_SCORE_THRESHOLD, 0.45, FH_MM_PER_PX)
    return out


def whole_grains_mm(mask: np.ndarray) -> np.ndarray:
    """Equivalent diameters (mm) of the hand-labelled grains of >= MIN_AREA_PX not cut by the border."""
    h, w = mask.shape
    areas = np.bincount(mask.ravel())
    keep = [k for k, sl in enumerate(ndimage.find_objects(mask), start=1)
            if sl is not None and sl[0].start > 0 and sl[1].start > 0 and sl[0].stop < h and sl[1].stop < w]
    keep = [k for k in keep if areas[k] >= MIN_AREA_PX]
    return np.sqrt(4 * areas[keep] / np.pi) * FH_MM_PER_PX


@pytest.mark.slow
@pytest.mark.parametrize("photo", FH, ids=[p.stem for p in FH])
def test_fh_counts_and_sizes_are_plausible(photo):
    hand = whole_grains_mm(cv2.imread(str(photo.with_name(photo.stem + "_mask.tif")), cv2.IMREAD_UNCHANGED))
    image = read_image(photo)
    for name, rec in recognisers().items():
        parts = rec.recognise(image)
        sizes = np.array([np.sqrt(4 * p.area_px / np.pi) * FH_MM_PER_PX for p in parts if p.area_px > 0])
        assert 1 <= len(sizes) <= 3 * len(hand), name
        assert np.median(hand) / 3 <= np.median(sizes) <= hand.max(), name


@pytest.mark.parametrize("name", ["skimage/coins.png", "opencv/smarties.png"])
def test_other_photos_run(name):
    if not (REAL / name).exists():
        pytest.skip(f"{REAL / name} not present")
    image = read_image(REAL / name)
    for rec in recognisers().values():
        for p in rec.recognise(image):
            assert p.bbox[2] > p.bbox[0] and 0 <= p.score <= 1
