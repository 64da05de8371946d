"""Rows 9-11 of issue 15: what a folder of photographs may hold besides 8-bit RGB images."""

import logging
import struct
import zlib
from collections import Counter

import cv2
import numpy as np
import pytest

from gsmtools.recognition.contours import read_contours
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes

from cli_run import files_in

MM_PER_PX = 0.5


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    """A 256 px RGB scene of eight 22 mm cobbles at 0.5 mm/px (the classical baseline finds 7 of them)."""
    return generate_scenes("cobble", SceneSettings(1, 256, MM_PER_PX, 8, ShapeModel(22.0, 3.0, 0.8, 0.1, 0.5, 0.005)),
                           seed=3)[0].image


def recognise(gsm, folder, out, repo_root):
    return gsm("recognise", folder, "--mm-per-px", MM_PER_PX, "--method", "classical", "--out", out,
               "--config", repo_root / "config" / "config.yaml")


def test_row9_resource_forks_and_other_formats_are_skipped_with_a_warning(gsm, tmp_path, repo_root, scene, caplog):
    photos = tmp_path / "photos"
    photos.mkdir()
    cv2.imwrite(str(photos / "a.png"), scene[..., ::-1])
    (photos / "._a.png").write_bytes(b"\x00\x05\x16\x07\x00\x02\x00\x00Mac OS X        ")  # AppleDouble header
    cv2.imwrite(str(photos / "b.webp"), scene[..., ::-1])
    (photos / "notes.txt").write_text("site 3, 2024-05-02\n")
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        status, err = recognise(gsm, photos, tmp_path / "c.h5", repo_root)
    assert status == 0, err
    warning = next(r.getMessage() for r in caplog.records if "skipped" in r.getMessage())
    assert "skipped 3 file(s)" in warning
    assert "._a.png (a macOS resource fork)" in warning and "b.webp (.webp: not a" in warning and "notes.txt" in warning
    _, records, _ = read_contours(tmp_path / "c.h5")
    assert {name.split("#")[0] for name in records["source"]} == {str(photos / "a.png")}


def _png_header_only(path, width, height):
    """A 1 kB PNG that claims width x height pixels (its pixel data is garbage: decoding it would fail)."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", bytes(1000)) + chunk(b"IEND", b""))


def test_row10_an_image_above_the_pixel_limit_is_refused_before_decoding(gsm, tmp_path, repo_root, scene,
                                                                        monkeypatch):
    """30000 x 30000 px (2.7 GB decoded) against the default 200-megapixel limit; the message is the size one, so
    the header alone was read (decoding the garbage pixel data would have said 'not a readable image')."""
    photos = tmp_path / "photos"
    photos.mkdir()
    cv2.imwrite(str(photos / "a.png"), scene[..., ::-1])
    _png_header_only(photos / "z_huge.png", 30000, 30000)
    before = files_in(tmp_path)
    status, err = recognise(gsm, photos, tmp_path / "c.h5", repo_root)
    assert status == 2 and files_in(tmp_path) == before
    assert "z_huge.png: 30000 x 30000 px = 900.0 megapixels, more than the limit of 200 megapixels" in err
    assert "GSM_MAX_IMAGE_PIXELS" in err

    # a real image above a lowered limit: the same refusal, for the first image, before any work
    (photos / "z_huge.png").unlink()
    monkeypatch.setenv("GSM_MAX_IMAGE_PIXELS", str(256 * 256 - 1))
    status, err = recognise(gsm, photos, tmp_path / "c.h5", repo_root)
    assert status == 2 and "a.png: 256 x 256 px = 0.1 megapixels, more than the limit of 0.065535 megapixels" in err
    assert not (tmp_path / "c.h5").exists()
    monkeypatch.setenv("GSM_MAX_IMAGE_PIXELS", str(256 * 256))
    assert recognise(gsm, photos, tmp_path / "c.h5", repo_root)[0] == 0


def test_row11_16_bit_rgba_and_grey_images_are_converted_with_a_note(gsm, tmp_path, repo_root, scene, caplog):
    """16-bit (x 257, so the high byte is the 8-bit value) and RGBA copies of a photo give its particles exactly."""
    photos = tmp_path / "photos"
    photos.mkdir()
    bgr = scene[..., ::-1]
    cv2.imwrite(str(photos / "a_rgb8.png"), bgr)
    cv2.imwrite(str(photos / "b_rgb16.png"), bgr.astype(np.uint16) * 257)
    cv2.imwrite(str(photos / "c_rgba.png"), np.dstack([bgr, np.full(scene.shape[:2], 128, np.uint8)]))
    cv2.imwrite(str(photos / "d_grey.png"), cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY))
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        status, err = recognise(gsm, photos, tmp_path / "c.h5", repo_root)
    assert status == 0, err
    notes = {r.getMessage().split(": ", 1)[0].rsplit("/", 1)[-1]: r.getMessage() for r in caplog.records}
    assert "a_rgb8.png" not in notes
    assert "16 bits per channel reduced to 8" in notes["b_rgb16.png"]
    assert "alpha channel (transparency) dropped" in notes["c_rgba.png"]
    assert "grey levels expanded to RGB" in notes["d_grey.png"]
    contours, records, _ = read_contours(tmp_path / "c.h5")
    per_image = Counter(records["scene"])  # images in name order: a, b, c, d
    assert per_image[0] > 0 and per_image[1] == per_image[2] == per_image[0]

    def of(k):
        return [c for c, s in zip(contours, records["scene"]) if s == k]

    for k in (1, 2):
        for got, want in zip(of(k), of(0)):
            np.testing.assert_array_equal(got, want)
