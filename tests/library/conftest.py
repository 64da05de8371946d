"""Fixtures of the library tests: a writer of small contours files U_m and known libraries."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import h5py
import numpy as np
import pytest

from gsmtools.io.h5 import atomic_h5, write_ragged
from gsmtools.library.store import ShapeLibrary


def blob(rng: np.random.Generator, radius: float, n: int = 96, elongation: float = 1.0) -> np.ndarray:
    """A closed, counter-clockwise, star-shaped outline (n, 2) in mm around a random centre."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    wobble = 1.0 + 0.08 * np.sin(3 * t + rng.uniform(0, 2 * np.pi)) + 0.04 * np.sin(7 * t)
    r = radius * wobble
    angle = rng.uniform(0, np.pi)
    x, y = r * np.cos(t) * elongation, r * np.sin(t)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return np.column_stack([x, y]) @ rot.T + rng.uniform(-50, 50, 2)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


@pytest.fixture
def write_contours_file() -> Callable[..., None]:
    """Return ``write(path, contours, material="ballast", classes=None)`` making a file U_m."""

    def write(path, contours: Sequence[np.ndarray], material: str = "ballast", classes=None) -> None:
        n = len(contours)
        classes = ["coarse"] * n if classes is None else list(classes)
        with atomic_h5(path, {"test": True}) as f:
            f.attrs["material"] = material
            f.attrs["source"] = "ground_truth"
            write_ragged(f.create_group("contours"), contours)
            rec = f.create_group("records")
            rec["scene"] = np.arange(n, dtype=np.int64) // 3
            rec["instance"] = np.arange(n, dtype=np.int64) + 1
            rec.create_dataset("class", data=np.array(classes, dtype=object), dtype=h5py.string_dtype())
            rec["bbox_px"] = np.tile(np.array([10, 20, 110, 140], dtype=np.int64), (n, 1)) + np.arange(n)[:, None]
            rec["confidence"] = np.linspace(0.5, 1.0, n)
            rec["mm_per_px"] = np.full(n, 0.25)
            rec.create_dataset(
                "source", data=np.array([f"scenes.h5#scene={i // 3}" for i in range(n)], dtype=object),
                dtype=h5py.string_dtype(),
            )

    return write


@pytest.fixture
def make_library(rng) -> Callable[..., ShapeLibrary]:
    """Return ``make(material="ballast", n=None, **fields)``: a library with the given field values, named as the
    demo config names it (``L_B``, ``L_C``, ``L_F``; ``L_<first letter>`` for any other material).

    Fields not given are filled with seeded random values; contours are blobs of the given size.
    """

    def make(material: str = "ballast", n: int | None = None, **fields) -> ShapeLibrary:
        if n is None:
            n = len(next(iter(fields.values())))
        size = np.asarray(fields.pop("size", rng.uniform(2.0, 10.0, n)), dtype=np.float64)
        values = {
            "feret_min": 0.9 * size,
            "feret_max": 1.1 * size,
            "area": np.pi * size**2 / 4,
            "perimeter": np.pi * size,
            "EI": rng.uniform(0.5, 1.0, n),
            "AI": rng.uniform(0.0, 0.3, n),
            "Rg": rng.uniform(0.0, 0.05, n),
        }
        values.update(fields)
        return ShapeLibrary(
            material=material,
            library_name={"sand": "L_F"}.get(material, f"L_{material[0].upper()}"),
            contours=[blob(rng, s / 2) for s in size],
            number=np.arange(n, dtype=np.int64) * 2 + 5,
            size=size,
            source=[f"img{i % 4}.png" for i in range(n)],
            bbox_px=rng.integers(0, 500, (n, 4)),
            confidence=rng.uniform(0.5, 1.0, n),
            **values,
        )

    return make


@pytest.fixture
def blobs(rng) -> Callable[[int], list[np.ndarray]]:
    """Return ``make(n)``: ``n`` seeded outlines (mm) of radius 1-8 mm and elongation 1-2."""

    def make(n: int) -> list[np.ndarray]:
        return [blob(rng, rng.uniform(1.0, 8.0), elongation=rng.uniform(1.0, 2.0)) for _ in range(n)]

    return make
