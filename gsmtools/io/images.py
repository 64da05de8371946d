"""Photographs from files: which files of a folder are images, their size before decoding, RGB.

:func:`read_header` reads the width, height, bit depth, channels and alpha of a PNG, JPEG,
TIFF or BMP file from its first bytes (PNG ``IHDR`` and ``tRNS``, JPEG ``SOFn``, TIFF
``IFD0``, BMP ``BITMAPINFOHEADER``), without decoding a pixel, so that an image above the
pixel limit is refused before it takes memory: a 30000 x 30000 PNG can be 1 MB on disk and
2.7 GB decoded. The limit is :data:`MAX_PIXELS`, or the environment variable
``GSM_MAX_IMAGE_PIXELS`` where it is set.

:func:`read_image` decodes one image (OpenCV, which also applies a JPEG's EXIF
orientation) into (H, W, 3) uint8 RGB and says what it converted: 16 bits per channel
reduced to 8, an alpha channel or transparency dropped, grey levels expanded to RGB.
:func:`folder_images` lists the images of a folder, skipping (with one warning that lists
them) hidden files such as macOS' ``._x.png`` resource forks and files of other formats.
"""

from __future__ import annotations

import logging
import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

log = logging.getLogger("gsmtools")

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
"""Suffixes of the files read as photographs (case ignored)."""

MAX_PIXELS = 200_000_000
"""Largest image read, pixels (200 megapixels: 600 MB as 8-bit RGB; a 45-megapixel camera
gives 45e6). ``GSM_MAX_IMAGE_PIXELS`` overrides it."""

_ENV_LIMIT = "GSM_MAX_IMAGE_PIXELS"


@dataclass(frozen=True)
class ImageHeader:
    """What an image file's header says, before decoding.

    Attributes
    ----------
    format : str
        ``"PNG"``, ``"JPEG"``, ``"TIFF"`` or ``"BMP"``.
    width, height : int, pixels
    bits : int
        Bits per channel (8 for palette images).
    channels : int
        Colour channels: 1 (grey) or 3 (colour; palette and CMYK images count as colour).
    alpha : bool
        An alpha channel or a transparency table.
    """

    format: str
    width: int
    height: int
    bits: int
    channels: int
    alpha: bool

    @property
    def pixels(self) -> int:
        return self.width * self.height


def max_pixels() -> int:
    """The pixel limit: ``GSM_MAX_IMAGE_PIXELS`` if set, else :data:`MAX_PIXELS`."""
    text = os.environ.get(_ENV_LIMIT)
    if text is None:
        return MAX_PIXELS
    try:
        limit = int(text)
    except ValueError:
        limit = 0
    if limit < 1:
        raise ValueError(f"{_ENV_LIMIT}={text!r} must be a positive whole number of pixels")
    return limit


def read_header(path: str | os.PathLike) -> ImageHeader:
    """Size, bit depth, channels and alpha of a PNG, JPEG, TIFF or BMP file (module docstring).

    The format is told by the file's first bytes, not by its suffix.

    Raises
    ------
    ValueError
        Naming the file, when it is none of these formats or its header is cut short.
    """
    try:
        with open(path, "rb") as fh:
            magic = fh.read(8)
            fh.seek(0)
            for prefix, reader in _READERS:
                if magic.startswith(prefix):
                    header = reader(fh)
                    break
            else:
                header = None
    except (struct.error, EOFError, IndexError, KeyError, ValueError):
        header = None
    if header is None or header.width < 1 or header.height < 1:
        raise ValueError(f"{os.fspath(path)} is not a readable image (corrupt, empty or not an image); remove it from "
                         f"the folder or replace it with a {'/'.join(IMAGE_SUFFIXES)} file")
    return header


def check_size(path: str | os.PathLike, header: ImageHeader, limit: int | None = None) -> None:
    """Refuse an image of more than ``limit`` pixels (default :func:`max_pixels`), naming the file."""
    limit = max_pixels() if limit is None else limit
    if header.pixels > limit:
        raise ValueError(
            f"{os.fspath(path)}: {header.width} x {header.height} px = {header.pixels / 1e6:.1f} megapixels, more than "
            f"the limit of {limit / 1e6:g} megapixels; cut it into tiles or resample it, or raise the limit with "
            f"{_ENV_LIMIT}=<pixels> if the memory allows (3 bytes a pixel, and more while recognising)"
        )


def folder_images(folder: str | os.PathLike) -> list[Path]:
    """The images of a folder in name order, each header read and its size checked.

    Hidden files (a name starting with ``.``, such as macOS' ``._x.png`` resource forks)
    and files whose suffix is not in :data:`IMAGE_SUFFIXES` are skipped with one warning
    that lists them; sub-folders are left alone.

    Raises
    ------
    ValueError
        When the folder holds no image, or an image is unreadable or too large
        (:func:`check_size`), before any image is decoded.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{os.fspath(folder)} is not a folder; give the folder that holds the photographs")
    paths, skipped = [], []
    for path in sorted(p for p in folder.iterdir() if not p.is_dir()):
        if path.name.startswith("._"):
            skipped.append(f"{path.name} (a macOS resource fork)")
        elif path.name.startswith("."):
            skipped.append(f"{path.name} (hidden)")
        elif path.suffix.lower() not in IMAGE_SUFFIXES:
            skipped.append(f"{path.name} ({path.suffix or 'no suffix'}: not a {'/'.join(IMAGE_SUFFIXES)} file)")
        else:
            paths.append(path)
    if skipped:
        log.warning("%s: skipped %d file(s) that are not read as photographs: %s; convert any photo among them to "
                    "PNG, JPEG or TIFF", os.fspath(folder), len(skipped), ", ".join(skipped))
    if not paths:
        raise ValueError(f"no image ({', '.join(IMAGE_SUFFIXES)}) in {os.fspath(folder)}")
    for path in paths:
        check_size(path, read_header(path))
    return paths


def read_image(path: str | os.PathLike, limit: int | None = None) -> np.ndarray:
    """An (H, W, 3) uint8 RGB image from a file, or a ValueError that names the file.

    The header is read first and an image of more than ``limit`` pixels (default
    :func:`max_pixels`) is refused before decoding. 16-bit channels are reduced to 8 bits
    (the high byte, as OpenCV does), an alpha channel is dropped and grey levels are
    expanded to RGB, each with a warning naming the file.
    """
    import cv2

    header = read_header(path)
    check_size(path, header, limit)
    img = cv2.imread(os.fspath(path), cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR)
    if img is None:
        raise ValueError(f"{os.fspath(path)} is not a readable image (corrupt, empty or not an image); "
                         f"remove it from the folder or replace it with a {'/'.join(IMAGE_SUFFIXES)} file")
    notes = []
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
        notes.append("16 bits per channel reduced to 8")
    elif img.dtype != np.uint8:
        raise ValueError(f"{os.fspath(path)}: pixels of type {img.dtype} are not read; save the image with 8 or "
                         "16 bits per channel")
    if header.alpha:
        notes.append("alpha channel (transparency) dropped")
    if header.channels == 1 or img.ndim == 2:
        notes.append("grey levels expanded to RGB")
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if notes:
        log.warning("%s: %s", os.fspath(path), "; ".join(notes))
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _png(fh: BinaryIO) -> ImageHeader:
    """PNG: IHDR (width, height, bit depth, colour type), then a tRNS chunk before IDAT."""
    fh.seek(8)
    length, kind = struct.unpack(">I4s", fh.read(8))
    if kind != b"IHDR":
        raise ValueError("no IHDR")
    width, height, bits, colour = struct.unpack(">IIBB", fh.read(10))
    fh.seek(length - 10 + 4, os.SEEK_CUR)  # rest of IHDR, CRC
    alpha = colour in (4, 6)
    while not alpha:
        head = fh.read(8)
        if len(head) < 8:
            break
        length, kind = struct.unpack(">I4s", head)
        if kind in (b"IDAT", b"IEND"):
            break
        alpha = kind == b"tRNS"
        fh.seek(length + 4, os.SEEK_CUR)
    return ImageHeader("PNG", width, height, 8 if colour == 3 else bits, 1 if colour in (0, 4) else 3, alpha)


_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def _jpeg(fh: BinaryIO) -> ImageHeader | None:
    """JPEG: the first start-of-frame segment (precision, height, width, components)."""
    fh.seek(2)
    while True:
        byte = fh.read(1)
        if not byte:
            return None
        if byte != b"\xff":
            continue
        marker = fh.read(1)[0]
        if marker in (0xFF, 0x01) or 0xD0 <= marker <= 0xD9:  # fill byte, TEM, RSTn, SOI, EOI: no length
            if marker == 0xFF:
                fh.seek(-1, os.SEEK_CUR)
            continue
        (length,) = struct.unpack(">H", fh.read(2))
        if marker in _SOF:
            bits, height, width, components = struct.unpack(">BHHB", fh.read(6))
            return ImageHeader("JPEG", width, height, bits, 1 if components == 1 else 3, False)
        fh.seek(length - 2, os.SEEK_CUR)


def _tiff(fh: BinaryIO) -> ImageHeader:
    """TIFF (classic or BigTIFF): the first value of each tag of the first image file directory."""
    order = "<" if fh.read(2) == b"II" else ">"
    (version,) = struct.unpack(order + "H", fh.read(2))
    big = version == 43
    offset_fmt, count_fmt, entry_size = (order + "Q", order + "Q", 20) if big else (order + "I", order + "H", 12)
    if big:
        fh.read(4)  # offset size (8) and padding
    (ifd,) = struct.unpack(offset_fmt, fh.read(struct.calcsize(offset_fmt)))
    fh.seek(ifd)
    (count,) = struct.unpack(count_fmt, fh.read(struct.calcsize(count_fmt)))
    entries = fh.read(count * entry_size)
    value_fmts = {1: "B", 3: "H", 4: "I", 16: "Q"}  # BYTE, SHORT, LONG, LONG8
    tags = {}
    for k in range(count):
        entry = entries[k * entry_size : (k + 1) * entry_size]
        tag, kind = struct.unpack(order + "HH", entry[:4])
        if kind not in value_fmts:
            continue
        fmt = order + value_fmts[kind]
        n = struct.unpack_from(offset_fmt, entry, 4)[0]
        field = entry[12:] if big else entry[8:]
        if n * struct.calcsize(fmt) > len(field):  # the values lie elsewhere; the field holds their offset
            fh.seek(struct.unpack_from(offset_fmt, field)[0])
            field = fh.read(struct.calcsize(fmt))
        tags[tag] = struct.unpack_from(fmt, field)[0]
    photometric = tags.get(262, 1)  # 0, 1 grey; 2 RGB; 3 palette; 5 CMYK; 6 YCbCr
    colour_samples = {0: 1, 1: 1, 3: 1, 5: 4}.get(photometric, 3)
    alpha = 338 in tags or tags.get(277, 1) > colour_samples  # ExtraSamples, or more SamplesPerPixel than colours
    return ImageHeader("TIFF", tags[256], tags[257], tags.get(258, 1), 1 if photometric in (0, 1) else 3, alpha)


def _bmp(fh: BinaryIO) -> ImageHeader:
    """BMP: the info header's width, height and bits per pixel."""
    fh.seek(14)
    size, width, height, _, bitcount = struct.unpack("<IiiHH", fh.read(16))
    if size < 40:
        raise ValueError("OS/2 bitmap")
    return ImageHeader("BMP", width, abs(height), 8, 3, bitcount == 32)


_READERS = ((b"\x89PNG\r\n\x1a\n", _png), (b"\xff\xd8", _jpeg), (b"II*\x00", _tiff), (b"MM\x00*", _tiff),
            (b"II+\x00", _tiff), (b"MM\x00+", _tiff), (b"BM", _bmp))
