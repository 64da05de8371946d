"""Shape-index oracles (paper Eqs. 3-12) and the `measure` contract."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gsmtools.shapes.indexes import MEASURE_KEYS, ShapeIndexSettings, measure

from shape_factory import ellipse, radial, rounded_square, star

# A smooth, non-convex, non-symmetric outline: EI ~ 0.61, AI ~ 0.42, Rg ~ 5e-3. Smooth
# on purpose: at a sharp corner the 256-point resampling grid cuts the corner
# differently for each starting point, a genuine O(spacing) change of the polygon.
LUMPY = radial(
    lambda p: 1 + 0.3 * np.cos(2 * p) + 0.12 * np.cos(3 * p + 0.4) + 0.08 * np.cos(5 * p + 1)
    + 0.01 * np.cos(31 * p),
    n=3000,
)


def rotate(xy: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return xy @ np.array([[c, s], [-s, c]])


def test_circle():
    out = measure([ellipse(3.0, 3.0)])
    assert out["EI"][0] == pytest.approx(1.0, abs=1e-3)
    assert out["AI"][0] == pytest.approx(0.0, abs=1e-3)
    assert out["Rg"][0] == pytest.approx(0.0, abs=1e-3)
    assert out["size"][0] == pytest.approx(6.0, rel=1e-4)
    assert out["feret_min"][0] == pytest.approx(6.0, rel=1e-3)
    assert out["feret_max"][0] == pytest.approx(6.0, rel=1e-6)


def test_ellipses_elongation_and_angularity():
    out = measure([ellipse(2.0, 1.0), ellipse(2.0, 1.6)])
    np.testing.assert_allclose(out["EI"], [0.5, 0.8], rtol=0.01)
    # AI does not grow with elongation.
    assert out["AI"][0] <= out["AI"][1] + 1e-3
    np.testing.assert_allclose(out["feret_min"], [2.0, 3.2], rtol=1e-4)
    np.testing.assert_allclose(out["feret_max"], [4.0, 4.0], rtol=1e-6)


def test_angularity_ranks_corner_sharpness():
    shapes = [ellipse(1.0, 0.6), rounded_square(2.0, 0.3), rounded_square(2.0, 0.0), star()]
    ai = measure(shapes)["AI"]
    assert ai[0] < ai[1] < ai[2] < ai[3]
    assert ai[1] - ai[0] > 0.1 and ai[2] - ai[1] > 0.1  # a real gap, not rounding


def test_roughness_rises_with_small_high_frequency_amplitude():
    eps = [0.002, 0.005, 0.01, 0.02]
    rg = measure([radial(lambda p, e=e: 1 + e * np.cos(40 * p)) for e in eps])["Rg"]
    assert np.all(np.diff(rg) > 0)
    # Mean deviation of a cosine ripple is 2 eps / pi of the radius.
    np.testing.assert_allclose(rg, 2 * np.array(eps) / np.pi, rtol=0.2)


@settings(max_examples=25, derandomize=True, deadline=None)
@given(
    angle=st.floats(0, 2 * np.pi),
    shift=st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
    scale=st.floats(0.01, 100),
    start=st.integers(0, len(LUMPY) - 1),
)
def test_indexes_invariant_under_similarity_and_start(angle, shift, scale, start):
    moved = np.roll(rotate(LUMPY * scale, angle) + shift, start, axis=0)
    ref, out = measure([LUMPY]), measure([moved])
    for key in ("EI", "AI", "Rg"):
        assert out[key][0] == pytest.approx(ref[key][0], rel=1e-3), key
    assert out["size"][0] == pytest.approx(scale * ref["size"][0], rel=1e-9)
    assert out["feret_max"][0] == pytest.approx(scale * ref["feret_max"][0], rel=1e-3)
    assert out["feret_min"][0] == pytest.approx(scale * ref["feret_min"][0], rel=1e-3)


def test_orientation_and_closing_point_do_not_matter():
    closed = np.vstack([LUMPY, LUMPY[:1]])
    clockwise_same_start = np.roll(LUMPY[::-1], 1, axis=0)
    out = measure([LUMPY, clockwise_same_start, closed])
    for key in MEASURE_KEYS:
        np.testing.assert_allclose(out[key], out[key][0], rtol=1e-9, err_msg=key)


def test_square_feret_and_size():
    out = measure([rotate(rounded_square(2.0, 0.0), 0.3)])
    assert out["feret_min"][0] == pytest.approx(2.0, rel=1e-4)
    assert out["feret_max"][0] == pytest.approx(2 * np.sqrt(2), rel=1e-4)
    assert out["area"][0] == pytest.approx(4.0)
    assert out["perimeter"][0] == pytest.approx(8.0)
    assert out["size"][0] == pytest.approx(np.sqrt(16 / np.pi))


def test_measure_ragged_batch_contract():
    contours = [ellipse(1.0, 0.5, n=7), star(), LUMPY, np.array([[0, 0], [1, 0], [0, 1]])]
    out = measure(contours)
    assert set(out) == set(MEASURE_KEYS)
    for key in MEASURE_KEYS:
        assert out[key].shape == (4,)
        assert np.isfinite(out[key]).all()
    assert np.all((out["EI"] > 0) & (out["EI"] <= 1))
    single = [measure([c]) for c in contours]
    for key in MEASURE_KEYS:
        np.testing.assert_allclose(out[key], [s[key][0] for s in single], rtol=1e-12)


def test_measure_empty():
    out = measure([])
    assert set(out) == set(MEASURE_KEYS)
    assert all(v.shape == (0,) for v in out.values())


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.array([[0, 0], [1, 0], [np.nan, 1]]), "contour 2: non-finite"),
        (np.array([[0, 0], [1, 0]]), "contour 2: fewer than 3"),
        (np.array([[0, 0], [1, 1], [2, 2]]), "contour 2: zero area"),
        (np.zeros((4, 3)), "contour 2: expected an"),
    ],
)
def test_measure_names_the_bad_contour(bad, message):
    with pytest.raises(ValueError, match=message):
        measure([LUMPY, star(), bad, star()])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"resample_points": 8},
        {"ai_harmonics": 128},
        {"rg_harmonics": 0},
        {"ai_harmonics": 10, "ai_increments": 79},
        {"resample_points": 256.0},
    ],
)
def test_settings_validate(kwargs):
    with pytest.raises(ValueError):
        ShapeIndexSettings(**kwargs)


def test_settings_defaults():
    s = ShapeIndexSettings()
    assert (s.resample_points, s.rg_harmonics) == (256, 16)
    assert s.ai_increments >= 8 * s.ai_harmonics
