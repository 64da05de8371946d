"""Labelled real photos: label images and COCO polygons read right, and bad input stops naming the file."""

import json

import cv2
import numpy as np
import pytest

from gsmtools.recognition.realdata import LabelledSet, read_scales


def _photo(path, shape=(40, 50)):
    rng = np.random.default_rng(0)
    cv2.imwrite(str(path), rng.integers(0, 255, (*shape, 3), dtype=np.uint8))


def _labels(path, labels):
    assert cv2.imwrite(str(path), labels.astype(np.uint16))


def _label_set(folder, **kw):
    return LabelledSet(**{"name": "t", "folder": folder, "format": "label_image", "size_mm": (2.0, 20.0),
                          "mm_per_px": 0.5, "suffix": "_mask.png", **kw})


def _two_squares():
    lab = np.zeros((40, 50), np.uint16)
    lab[5:15, 5:15] = 7  # labels need not be consecutive
    lab[20:30, 10:30] = 3
    return lab


def test_label_images_read_and_renumbered(tmp_path):
    _photo(tmp_path / "a.png")
    _labels(tmp_path / "a_mask.png", _two_squares())
    (photo,) = _label_set(tmp_path).load()
    assert photo.grain_count == 2 and set(np.unique(photo.labels)) == {0, 1, 2}
    assert photo.known.all()  # fully labelled: the rest is background
    assert np.count_nonzero(photo.labels) == 100 + 200
    assert photo.mm_per_px == 0.5 and photo.size_mm == (2.0, 20.0)


def test_partial_label_image_leaves_the_unlabelled_area_unknown(tmp_path):
    _photo(tmp_path / "a.png")
    _labels(tmp_path / "a_mask.png", _two_squares())
    (photo,) = _label_set(tmp_path, partial=True).load()
    assert np.array_equal(photo.known, photo.labels > 0)


def test_label_image_of_another_shape_is_refused(tmp_path):
    _photo(tmp_path / "a.png")
    _labels(tmp_path / "a_mask.png", _two_squares()[:, :45])
    with pytest.raises(ValueError, match=r"a_mask\.png has shape \(40, 45\) but its photo a\.png has \(40, 50\)"):
        _label_set(tmp_path).load()


def test_unlabelled_photo_in_a_training_folder_is_refused(tmp_path):
    _photo(tmp_path / "a.png")
    _labels(tmp_path / "a_mask.png", _two_squares())
    _photo(tmp_path / "b.jpg")
    with pytest.raises(ValueError, match=r"b\.jpg has no label image b_mask\.png"):
        _label_set(tmp_path).load()
    (photo,) = _label_set(tmp_path, photos=("a",)).load()  # or list the photos to use
    assert photo.name.endswith("a.png")


def test_scales_from_a_csv_and_bad_scales(tmp_path):
    _photo(tmp_path / "a.png")
    _labels(tmp_path / "a_mask.png", _two_squares())
    csv = tmp_path / "scales.csv"
    csv.write_text("name,resolution,resampling_grid\na,0.39,10\nother,0.2,5\n")
    (photo,) = _label_set(tmp_path, mm_per_px=None, mm_per_px_csv=csv).load()
    assert photo.mm_per_px == 0.39
    assert read_scales(csv) == {"a": 0.39, "other": 0.2}
    csv.write_text("name,mm_per_px\na,0\n")
    with pytest.raises(ValueError, match=r"scales\.csv: scale of a must be > 0 mm/px, got 0\.0"):
        _label_set(tmp_path, mm_per_px=None, mm_per_px_csv=csv).load()
    csv.write_text("name,mm_per_px\nb,0.3\n")
    with pytest.raises(ValueError, match=r"scales\.csv gives no scale for photo a"):
        _label_set(tmp_path, mm_per_px=None, mm_per_px_csv=csv).load()
    with pytest.raises(ValueError, match=r"mm_per_px must be > 0, got -0\.1"):
        _label_set(tmp_path, mm_per_px=-0.1)


def _coco(tmp_path, images, annotations):
    path = tmp_path / "labels.json"
    categories = [{"id": 1, "name": "belt"}, {"id": 2, "name": "rock"}, {"id": 3, "name": "cluster"}]
    path.write_text(json.dumps({"images": images, "annotations": annotations, "categories": categories}))
    return path


def _square(x0, y0, x1, y1):
    return [[x0, y0, x1, y0, x1, y1, x0, y1]]


def test_coco_polygons_partial_and_overlaps(tmp_path):
    (tmp_path / "images").mkdir()
    _photo(tmp_path / "images" / "t.png")
    images = [{"id": 1, "file_name": "../images/t.png", "height": 40, "width": 50},
              {"id": 2, "file_name": "../images/gone.png", "height": 40, "width": 50}]  # no grain: left out
    anns = [{"id": 1, "image_id": 1, "category_id": 2, "segmentation": _square(5, 5, 14, 14)},
            {"id": 2, "image_id": 1, "category_id": 2, "segmentation": _square(12, 5, 24, 14)},  # overlaps the first
            {"id": 3, "image_id": 1, "category_id": 1, "segmentation": _square(30, 20, 49, 39)},
            {"id": 4, "image_id": 1, "category_id": 3, "segmentation": _square(0, 30, 10, 39)},
            {"id": 5, "image_id": 2, "category_id": 1, "segmentation": _square(0, 0, 10, 10)}]
    coco = _coco(tmp_path, images, anns)
    spec = dict(name="r", folder=tmp_path / "images", format="coco", coco=coco, grain_categories=("rock",),
                background_categories=("belt",), mm_per_px=1.0, size_mm=(5.0, 50.0))
    (photo,) = LabelledSet(**spec, partial=True).load()
    assert photo.grain_count == 2
    overlap = np.zeros((40, 50), bool)
    overlap[5:15, 12:15] = True  # columns 12-14 of rows 5-14 are in both polygons
    assert not photo.known[overlap].any() and not photo.labels[overlap].any()
    assert photo.known[20:40, 30:50].all() and not photo.labels[20:40, 30:50].any()  # belt: known background
    assert not photo.known[30:40, 0:10].any()  # cluster: neither grain nor background
    assert not photo.known[0:3, 30:50].any()  # unlabelled area of a partial photo
    (full,) = LabelledSet(**spec, partial=False).load()
    assert full.known[0:3, 30:50].all() and not full.known[overlap].any()


def test_coco_naming_missing_images_is_refused(tmp_path):
    (tmp_path / "images").mkdir()
    images = [{"id": 1, "file_name": "../images/lost.png", "height": 40, "width": 50}]
    anns = [{"id": 1, "image_id": 1, "category_id": 2, "segmentation": _square(5, 5, 14, 14)}]
    coco = _coco(tmp_path, images, anns)
    with pytest.raises(ValueError, match=r"labels\.json names 1 labelled image\(s\) not in .*images, e\.g\. "
                                         r"'\.\./images/lost\.png'"):
        LabelledSet(name="r", folder=tmp_path / "images", format="coco", coco=coco, grain_categories=("rock",),
                    mm_per_px=1.0, size_mm=(5.0, 50.0)).load()


def test_coco_without_the_grain_category_is_refused(tmp_path):
    coco = _coco(tmp_path, [], [])
    with pytest.raises(ValueError, match=r"labels\.json has none of the grain categories \['grain'\]"):
        LabelledSet(name="r", folder=tmp_path, format="coco", coco=coco, mm_per_px=1.0, size_mm=(5.0, 50.0)).load()


def test_missing_folder_names_it(tmp_path):
    with pytest.raises(ValueError, match=r"nowhere is not a folder"):
        _label_set(tmp_path / "nowhere").load()
