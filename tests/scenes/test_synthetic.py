"""Synthetic scenes: determinism, ground truth on hand-built cases, the scenes file."""

import dataclasses

import h5py
import numpy as np
import pytest

from gsmtools.scenes.shape_model import DEFAULT_SHAPE_MODELS, ShapeModel
from gsmtools.scenes.synthetic import (
    DEFAULT_SCENE_SETTINGS,
    SceneSettings,
    compose_scene,
    generate_scenes,
    read_scenes,
    write_preview,
    write_scenes,
)
from gsmtools.shapes.polygon import signed_area

SMALL = SceneSettings(count=2, image_size_px=128, mm_per_px=1.0, particles_per_scene=8,
                      shape=ShapeModel(20.0, 3.0, 0.8, 0.1, 0.7, 0.01))


def disc(cx, cy, r, n=256):
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])


@pytest.fixture(scope="module")
def scenes():
    return generate_scenes("ballast", SMALL, seed=11)


def test_same_seed_same_scenes_and_different_seed_differs(scenes):
    again = generate_scenes("ballast", SMALL, seed=11)
    other = generate_scenes("ballast", SMALL, seed=12)
    for a, b in zip(scenes, again):
        assert np.array_equal(a.image, b.image)
        assert np.array_equal(a.labels, b.labels)
        assert np.array_equal(a.fully_visible, b.fully_visible)
    assert not np.array_equal(scenes[0].image, other[0].image)


def test_scene_contents(scenes):
    sc = scenes[0]
    assert sc.image.shape == (128, 128, 3) and sc.image.dtype == np.uint8
    assert sc.labels.dtype == np.int32
    assert len(sc.outlines) == 8 and set(sc.classes) == {"coarse"}
    assert all(signed_area(xy) > 0 for xy in sc.outlines)
    # a fully visible particle's mask covers its outline's area
    k = int(np.nonzero(sc.fully_visible)[0][0])
    assert np.count_nonzero(sc.labels == k + 1) == pytest.approx(signed_area(sc.outlines[k]), rel=0.05)


def test_sand_class():
    sc = generate_scenes("sand", SceneSettings(1, 96, 0.05, 5, DEFAULT_SHAPE_MODELS["sand"]), seed=0)[0]
    assert set(sc.classes) == {"sand"}


def test_fully_visible_flags_on_hand_built_scene():
    # 1: alone; 2: cut by the left border; 3: covered by 4, painted later; 4: on top, alone otherwise
    outlines = [disc(30, 30, 10), disc(5, 80, 10), disc(80, 30, 10), disc(92, 30, 8), disc(70, 80, 8)]
    sc = compose_scene(np.random.default_rng(0), "cobble", outlines, 120, 1.0)
    assert sc.fully_visible.tolist() == [True, False, False, True, True]
    # y up: the disc at y = 80 mm sits in the top half of the image
    assert np.count_nonzero(sc.labels[:60] == 5) > 0 and np.count_nonzero(sc.labels[60:] == 5) == 0


def test_fully_covered_particle_is_not_visible():
    sc = compose_scene(np.random.default_rng(0), "sand", [disc(50, 50, 5), disc(50, 50, 12)], 100, 1.0)
    assert sc.fully_visible.tolist() == [False, True]
    assert np.count_nonzero(sc.labels == 1) == 0


@pytest.mark.parametrize(
    "kwargs, match",
    [(dict(count=0), "count"), (dict(particles_per_scene=0), "particles_per_scene"),
     (dict(image_size_px=8), "image_size_px"), (dict(mm_per_px=0.0), "mm_per_px"),
     (dict(mm_per_px=0.05), "more than half"), (dict(mm_per_px=10.0), "px across")],
)
def test_bad_settings_raise(kwargs, match):
    fields = dict(count=1, image_size_px=128, mm_per_px=1.0, particles_per_scene=5, shape=SMALL.shape)
    with pytest.raises(ValueError, match=match):
        SceneSettings(**{**fields, **kwargs})


def test_unknown_material_and_empty_scene_raise():
    with pytest.raises(ValueError, match="unknown material"):
        generate_scenes("gravel", SMALL, seed=0)
    with pytest.raises(ValueError, match="at least one particle"):
        compose_scene(np.random.default_rng(0), "sand", [], 64, 1.0)


def test_write_read_round_trip(tmp_path, scenes):
    path = tmp_path / "ballast.h5"
    write_scenes(path, "ballast", scenes, {"seed": 11})
    back = read_scenes(path)
    assert len(back) == len(scenes)
    for a, b in zip(scenes, back):
        assert np.array_equal(a.image, b.image) and np.array_equal(a.labels, b.labels)
        assert np.array_equal(a.classes, b.classes) and np.array_equal(a.fully_visible, b.fully_visible)
        assert all(np.array_equal(x, y) for x, y in zip(a.outlines, b.outlines))
        assert b.mm_per_px == a.mm_per_px
    with h5py.File(path) as f:
        assert f.attrs["material"] == "ballast"
        assert f["images"].shape == (2, 128, 128, 3)
        assert f["instances/label"].shape == (16,)


def test_failed_write_leaves_no_file(tmp_path, scenes, monkeypatch):
    path = tmp_path / "ballast.h5"

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr("gsmtools.scenes.synthetic.write_ragged", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_scenes(path, "ballast", scenes)
    assert list(tmp_path.iterdir()) == []


def test_write_rejects_empty_and_mixed(tmp_path, scenes):
    with pytest.raises(ValueError, match="no scenes"):
        write_scenes(tmp_path / "x.h5", "ballast", [])
    other = generate_scenes("ballast", SceneSettings(1, 96, 1.0, 3, SMALL.shape), seed=0)
    with pytest.raises(ValueError, match="image size"):
        write_scenes(tmp_path / "x.h5", "ballast", [scenes[0], other[0]])


def test_preview_png(tmp_path, scenes):
    path = tmp_path / "preview.png"
    write_preview(path, scenes)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_settings_give_visible_particles():
    settings = DEFAULT_SCENE_SETTINGS["cobble"]
    sc = generate_scenes("cobble", SceneSettings(1, settings.image_size_px, settings.mm_per_px,
                                                 settings.particles_per_scene, settings.shape), seed=1)[0]
    assert sc.fully_visible.sum() >= 8
    assert (~sc.fully_visible).sum() >= 5  # some cut by the border or covered


def test_bed_of_fines_changes_the_ground_only():
    """Fines are part of the ground: same seed, same labels and flags; only ground pixels change."""
    plain = generate_scenes("cobble", SMALL, seed=11)[0]
    fines = generate_scenes("cobble", dataclasses.replace(SMALL, fines_cover=0.5), seed=11)[0]
    assert np.array_equal(plain.labels, fines.labels)
    assert np.array_equal(plain.fully_visible, fines.fully_visible)
    changed = np.any(plain.image != fines.image, axis=2)
    assert changed[plain.labels == 0].mean() > 0.3
    with pytest.raises(ValueError, match="fines_cover"):
        dataclasses.replace(SMALL, fines_cover=0.95)


def test_split_ranges_are_disjoint_continuations():
    """Scenes first..first+count-1 of a seed are the same whether generated alone or in one run."""
    all4 = generate_scenes("sand", SceneSettings(4, 96, 0.05, 5, DEFAULT_SHAPE_MODELS["sand"]), seed=3)
    last2 = generate_scenes("sand", SceneSettings(2, 96, 0.05, 5, DEFAULT_SHAPE_MODELS["sand"]), seed=3, first=2)
    assert all(np.array_equal(a.image, b.image) for a, b in zip(all4[2:], last2))
