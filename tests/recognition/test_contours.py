"""Sub-pixel contours from masks, and the ground-truth contours file."""

import h5py
import numpy as np
import pytest

from gsmtools.recognition.contours import ContourSettings, extract_ground_truth, mask_to_contour, read_contours
from gsmtools.scenes.render import fill_polygon
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes, write_scenes
from gsmtools.shapes.frame import mm_to_pixels, pixels_to_mm
from gsmtools.shapes.polygon import signed_area


def disc_mask(h, w, rc, radius):
    rows, cols = np.mgrid[:h, :w]
    return (rows - rc[0]) ** 2 + (cols - rc[1]) ** 2 <= radius**2


@pytest.mark.parametrize("centre", [(60.0, 60.0), (55.3, 61.7), (58.45, 57.1)])
def test_disc_radius_and_area(centre):
    """A 50 px disc: area within 1 %, mean radius within 0.1 px, RMS radial error < 0.3 px."""
    h, radius, scale = 120, 25.0, 0.2
    xy = mask_to_contour(disc_mask(h, h, centre, radius), scale, image_height=h)
    c_mm = pixels_to_mm(np.array(centre), h, scale)[0]
    r_px = np.hypot(*(xy - c_mm).T) / scale
    assert signed_area(xy) / scale**2 == pytest.approx(np.pi * radius**2, rel=0.01)
    assert abs(r_px.mean() - radius) < 0.1
    assert np.sqrt(np.mean((r_px - radius) ** 2)) < 0.3


def test_rasterised_polygon_outline_recovered():
    """A rasterised ellipse-like polygon comes back within a fraction of a pixel."""
    t = 2 * np.pi * np.arange(400) / 400
    rc = np.column_stack([70 + 30 * np.sin(t), 80 + 45 * np.cos(t)])
    mask = fill_polygon(rc, 0, 0, 150, 160)
    xy = mask_to_contour(mask, 1.0, image_height=150)
    back = mm_to_pixels(xy, 150, 1.0)
    # algebraic distance of the contour to the ellipse, in px: |r_norm - 1| times the local radius
    u, v = (back[:, 0] - 70) / 30, (back[:, 1] - 80) / 45
    rho = np.hypot(u, v)
    dist = np.abs(rho - 1) * np.hypot(back[:, 0] - 70, back[:, 1] - 80) / rho
    assert np.sqrt(np.mean(dist**2)) < 0.3
    assert abs(signed_area(xy) - np.pi * 30 * 45) / (np.pi * 30 * 45) < 0.01


def test_ccw_physical_frame_and_offset():
    """A blob in the top-left corner of a crop placed at origin_rc lands at large y, small x."""
    h = 400
    mask = disc_mask(40, 40, (15, 15), 8)
    xy = mask_to_contour(mask, 0.5, origin_rc=(10, 20), image_height=h)
    assert signed_area(xy) > 0
    centre = xy.mean(axis=0)
    assert centre == pytest.approx(pixels_to_mm(np.array([25.0, 35.0]), h, 0.5)[0], abs=0.05)
    assert centre[1] > 0.9 * h * 0.5


def test_largest_component_and_probability_map():
    small = disc_mask(80, 80, (20, 20), 5)
    big = disc_mask(80, 80, (50, 50), 15)
    prob = np.where(big, 0.9, 0.0) + np.where(small, 0.8, 0.0) + 0.1  # a probability map
    xy = mask_to_contour(prob, 1.0, image_height=80)
    assert signed_area(xy) == pytest.approx(np.pi * 15**2, rel=0.03)
    with pytest.raises(ValueError, match="no foreground"):
        mask_to_contour(np.zeros((10, 10)), 1.0, image_height=10)


def test_mask_with_hole_gives_outer_boundary():
    ring = disc_mask(60, 60, (30, 30), 20) & ~disc_mask(60, 60, (30, 30), 8)
    xy = mask_to_contour(ring, 1.0, image_height=60)
    assert signed_area(xy) == pytest.approx(np.pi * 20**2, rel=0.02)


def test_bad_settings():
    with pytest.raises(ValueError, match="resample_points"):
        ContourSettings(resample_points=3)
    with pytest.raises(ValueError, match="min_area_px"):
        ContourSettings(min_area_px=0)


SETTINGS = SceneSettings(2, 128, 1.0, 6, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.8, 0.01))


@pytest.fixture(scope="module")
def scenes_file(tmp_path_factory):
    scenes = generate_scenes("cobble", SETTINGS, seed=5)
    path = tmp_path_factory.mktemp("scenes") / "cobble.h5"
    write_scenes(path, "cobble", scenes)
    return path, scenes


def test_extract_ground_truth_round_trip(tmp_path, scenes_file):
    path, scenes = scenes_file
    out = tmp_path / "contours" / "cobble.h5"
    n = extract_ground_truth(path, out, ContourSettings(resample_points=128), {"knob": 1})
    expected = sum(int(sc.fully_visible.sum()) for sc in scenes)
    assert n == expected > 0
    contours, records, attrs = read_contours(out)
    assert attrs["material"] == "cobble" and attrs["source"] == "ground_truth"
    assert len(contours) == n and all(c.shape == (128, 2) for c in contours)
    assert records["bbox_px"].shape == (n, 4) and records["bbox_px"].dtype == np.int64
    assert set(records["class"]) == {"coarse"}
    assert records["source"][0] == f"{path}#scene={records['scene'][0]}"
    assert np.all(records["confidence"] == 1.0) and np.all(records["mm_per_px"] == 1.0)
    for xy, s, k, box in zip(contours, records["scene"], records["instance"], records["bbox_px"]):
        truth = scenes[s].outlines[k - 1]
        assert scenes[s].fully_visible[k - 1]
        assert signed_area(xy) == pytest.approx(signed_area(truth), rel=0.03)
        assert np.count_nonzero(scenes[s].labels[box[0]:box[2], box[1]:box[3]] == k) == \
            np.count_nonzero(scenes[s].labels == k)
    with h5py.File(out) as f:
        assert sorted(f["records"]) == sorted(
            ["scene", "instance", "class", "bbox_px", "confidence", "mm_per_px", "source"])
        assert f["records/scene"].dtype == np.int64


def test_no_visible_particle_raises_and_writes_nothing(tmp_path, scenes_file):
    path, _ = scenes_file
    out = tmp_path / "cobble.h5"
    with pytest.raises(ValueError, match="fewer or smaller particles"):
        extract_ground_truth(path, out, ContourSettings(min_area_px=10**6))
    assert not out.exists()


def test_failed_contour_write_leaves_no_file(tmp_path, scenes_file, monkeypatch):
    path, _ = scenes_file
    out = tmp_path / "cobble.h5"

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("gsmtools.recognition.contours.write_ragged", boom)
    with pytest.raises(OSError, match="disk full"):
        extract_ground_truth(path, out, ContourSettings())
    assert list(tmp_path.iterdir()) == []
