"""Image headers read without decoding agree with the decoded images; conversions to RGB uint8."""

import logging
import struct
import zlib

import cv2
import numpy as np
import pytest
from PIL import Image

from gsmtools.io.images import MAX_PIXELS, check_size, max_pixels, read_header, read_image

H, W = 37, 53  # odd sizes: width and height cannot be swapped unnoticed
RNG = np.random.default_rng(5)
RGB8 = RNG.integers(0, 256, (H, W, 3), dtype=np.uint8)
RGB16 = RNG.integers(0, 65536, (H, W, 3), dtype=np.uint16)


def _cv2(array):
    return lambda path: cv2.imwrite(str(path), array)


def _pil(array, mode=None, **options):
    return lambda path: Image.fromarray(array, mode).save(path, **options)


def _palette(path):
    Image.fromarray(RGB8[..., 0]).convert("P").save(path, transparency=0)


# name, writer, (bits, channels, alpha) the header must report
CASES = [
    ("rgb8.png", _cv2(RGB8), (8, 3, False)),
    ("rgb16.png", _cv2(RGB16), (16, 3, False)),
    ("grey16.png", _cv2(RGB16[..., 0]), (16, 1, False)),
    ("rgba.png", _cv2(np.dstack([RGB8, RGB8[..., :1]])), (8, 3, True)),
    ("grey_alpha.png", _pil(np.dstack([RGB8[..., 0]] * 2), "LA"), (8, 1, True)),
    ("palette_transparent.png", _palette, (8, 3, True)),
    ("grey.jpg", _cv2(RGB8[..., 0]), (8, 1, False)),
    ("progressive.jpg", _pil(RGB8, progressive=True), (8, 3, False)),
    ("rgb16.tif", _cv2(RGB16), (16, 3, False)),
    ("rgba.tif", _cv2(np.dstack([RGB8, RGB8[..., :1]])), (8, 3, True)),
    ("big.tif", _pil(RGB8, big_tiff=True), (8, 3, False)),
    ("grey.tif", _pil(RGB8[..., 0], compression="tiff_lzw"), (8, 1, False)),
    ("rgb.bmp", _cv2(RGB8), (8, 3, False)),
]


@pytest.mark.parametrize(("name", "write", "expected"), CASES, ids=[c[0] for c in CASES])
def test_header_matches_the_decoded_image(tmp_path, name, write, expected):
    path = tmp_path / name
    write(path)
    header = read_header(path)
    assert (header.width, header.height) == (W, H)
    assert (header.bits, header.channels, header.alpha) == expected
    decoded = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert decoded.shape[:2] == (H, W)
    assert decoded.dtype.itemsize * 8 == header.bits


def test_conversions_to_rgb8_are_exact_and_noted(tmp_path, caplog):
    cv2.imwrite(str(tmp_path / "a16.png"), RGB16[..., ::-1])  # cv2 writes BGR
    cv2.imwrite(str(tmp_path / "grey.png"), RGB8[..., 0])
    cv2.imwrite(str(tmp_path / "rgba.png"), np.dstack([RGB8[..., ::-1], np.full((H, W), 7, np.uint8)]))
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        np.testing.assert_array_equal(read_image(tmp_path / "a16.png"), (RGB16 >> 8).astype(np.uint8))
        np.testing.assert_array_equal(read_image(tmp_path / "grey.png"), np.dstack([RGB8[..., 0]] * 3))
        np.testing.assert_array_equal(read_image(tmp_path / "rgba.png"), RGB8)
    notes = {r.getMessage().split(": ", 1)[0].rsplit("/", 1)[-1]: r.getMessage() for r in caplog.records}
    assert "16 bits per channel reduced to 8" in notes["a16.png"]
    assert "grey levels expanded to RGB" in notes["grey.png"]
    assert "alpha channel (transparency) dropped" in notes["rgba.png"]


def test_plain_rgb_is_read_without_a_note(tmp_path, caplog):
    cv2.imwrite(str(tmp_path / "plain.png"), RGB8[..., ::-1])
    with caplog.at_level(logging.WARNING, logger="gsmtools"):
        np.testing.assert_array_equal(read_image(tmp_path / "plain.png"), RGB8)
    assert caplog.records == []


def _png_header_only(path, width, height):
    """A PNG whose IHDR claims width x height but whose pixel data is a few bytes of garbage."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"junk") + chunk(b"IEND", b""))


def test_size_is_read_from_the_header_alone(tmp_path):
    _png_header_only(tmp_path / "huge.png", 30000, 30000)
    header = read_header(tmp_path / "huge.png")
    assert header.pixels == 9e8 > MAX_PIXELS
    with pytest.raises(ValueError, match=r"huge\.png: 30000 x 30000 px = 900\.0 megapixels.*limit of 200 megapixels"):
        check_size(tmp_path / "huge.png", header)


def test_limit_from_the_environment(monkeypatch):
    assert max_pixels() == MAX_PIXELS
    monkeypatch.setenv("GSM_MAX_IMAGE_PIXELS", "5000")
    assert max_pixels() == 5000
    monkeypatch.setenv("GSM_MAX_IMAGE_PIXELS", "5e3")
    with pytest.raises(ValueError, match="GSM_MAX_IMAGE_PIXELS='5e3' must be a positive whole number"):
        max_pixels()


@pytest.mark.parametrize("data", [b"", b"\x89PNG\r\n\x1a\n\x00", b"\xff\xd8 truncated", b"II*\x00\xff\xff\xff\x7f",
                                  b"RIFF\x00\x00\x00\x00WEBPVP8 "])
def test_unreadable_headers_name_the_file(tmp_path, data):
    (tmp_path / "bad.png").write_bytes(data)
    with pytest.raises(ValueError, match=r"bad\.png is not a readable image"):
        read_header(tmp_path / "bad.png")
