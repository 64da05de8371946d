"""The shape library of one material (L_B, L_C, L_F of paper 2.3) and its HDF5 file.

A library stores, per particle, the paper's record [number, contour, particle size, EI, AI, Rg],
the other measured extents, and where the particle came from.

HDF5 layout (``library/{material}.h5``)
---------------------------------------
Root attributes
    ``material`` : str
        ``ballast``, ``cobble``, ``sand`` (or another material name).
    ``library_name`` : str
        The config's ``materials.<material>.library`` (``L_B``, ``L_C``, ``L_F`` in the paper).
    ``contours_file`` : str
        The contours file U_m the library was built from.
    ``shape_index_settings`` : str
        JSON of the :class:`gsmtools.shapes.indexes.ShapeIndexSettings` used to measure.
    ``gsmtools_version``, ``config``, ``created_utc``
        Provenance, see :mod:`gsmtools.io.h5`.
Group ``contours``
    Ragged (N) contours, mm: ``points`` (P, 2) float64 and ``offsets`` (N + 1,) int64,
    see :func:`gsmtools.io.h5.write_ragged`.
Group ``records``, one dataset per field, each with attributes ``unit`` and ``description``
    (the full list is :data:`RECORD_FIELDS`):

    ============== ========= ====== ====================================================
    dataset        shape     unit   meaning
    ============== ========= ====== ====================================================
    ``number``     (N,) i8   1      record number = row of the record in the file U_m
    ``size``       (N,) f8   mm     equivalent diameter sqrt(4 A / pi)
    ``feret_min``  (N,) f8   mm     smallest Feret (caliper) diameter
    ``feret_max``  (N,) f8   mm     largest Feret diameter
    ``area``       (N,) f8   mm^2   area enclosed by the contour
    ``perimeter``  (N,) f8   mm     length of the contour
    ``EI``         (N,) f8   1      elongation index, Eqs. 3-4
    ``AI``         (N,) f8   1      angularity index, Eqs. 5-11
    ``Rg``         (N,) f8   1      roughness index, Eq. 12
    ``source``     (N,) str  -      image the particle was recognised in
    ``bbox_px``    (N, 4) i8 px     box in that image: row0, col0, row1, col1 (exclusive)
    ``confidence`` (N,) f8   1      detector/segmenter confidence
    ============== ========= ====== ====================================================

Record ``i`` of the library is ``contours[i]`` together with ``records/<field>[i]``.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import h5py
import numpy as np

from gsmtools.io.h5 import atomic_h5, open_h5, read_ragged, write_ragged
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

#: Measured float fields of a record: name -> (unit, description).
INDEX_FIELDS: dict[str, tuple[str, str]] = {
    "size": ("mm", "equivalent diameter sqrt(4 A / pi)"),
    "feret_min": ("mm", "smallest Feret (caliper) diameter"),
    "feret_max": ("mm", "largest Feret (caliper) diameter"),
    "area": ("mm^2", "area enclosed by the contour"),
    "perimeter": ("mm", "length of the contour"),
    "EI": ("1", "elongation index D_minor / D_major (paper Eqs. 3-4)"),
    "AI": ("1", "angularity index (paper Eqs. 5-11)"),
    "Rg": ("1", "roughness index (paper Eq. 12)"),
}

#: Every dataset of group ``records``: name -> (unit, description).
RECORD_FIELDS: dict[str, tuple[str, str]] = {
    "number": ("1", "record number: row of the particle in the contours file U_m"),
    **INDEX_FIELDS,
    "source": ("-", "image the particle was recognised in"),
    "bbox_px": ("px", "box in the source image: row0, col0, row1, col1 (row1, col1 exclusive)"),
    "confidence": ("1", "detector/segmenter confidence"),
}


_RAGGED = ("contours/points", "contours/offsets")
_CONTOUR_RECORDS = ("class", "source", "bbox_px", "confidence")
"""What a library is built from: the ragged contours and these records of the contours file."""


@dataclasses.dataclass(frozen=True, eq=False)
class ShapeLibrary:
    """Shape records of one material, validated and read-only.

    Parameters
    ----------
    material : str
        Material name (``ballast``, ``cobble``, ``sand``, ...).
    library_name : str
        Name of the library (the config's ``materials.<material>.library``: ``L_B``, ``L_C``,
        ``L_F`` in the paper).
    contours : sequence of (n_i, 2) ndarray of float, mm
        Closed particle outlines (last point not repeated), n_i >= 3. Stored as a tuple.
    number : (N,) ndarray of int64
        Record numbers, unique (row of each particle in the contours file U_m).
    size, feret_min, feret_max, perimeter : (N,) ndarray of float64, mm
        Equivalent diameter, smallest and largest Feret diameter, perimeter.
    area : (N,) ndarray of float64, mm^2
    EI, AI, Rg : (N,) ndarray of float64, dimensionless
        Shape indexes (paper Eqs. 3-12).
    source : (N,) ndarray of str
        Source image of each particle.
    bbox_px : (N, 4) ndarray of int64, pixels
        Detector box of each particle in its source image.
    confidence : (N,) ndarray of float64
        Detector/segmenter confidence.

    Raises
    ------
    ValueError
        If lengths differ, a contour is not (n, 2) with n >= 3, numbers repeat, or any
        value is not finite.
    """

    material: str
    library_name: str
    contours: tuple[np.ndarray, ...]
    number: np.ndarray
    size: np.ndarray
    feret_min: np.ndarray
    feret_max: np.ndarray
    area: np.ndarray
    perimeter: np.ndarray
    EI: np.ndarray
    AI: np.ndarray
    Rg: np.ndarray
    source: np.ndarray
    bbox_px: np.ndarray
    confidence: np.ndarray

    def __post_init__(self) -> None:
        contours = tuple(_frozen(np.asarray(c, dtype=np.float64)) for c in self.contours)
        n = len(contours)
        for i, c in enumerate(contours):
            if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] < 3:
                raise ValueError(f"contour {i} has shape {c.shape}; expected (n, 2) with n >= 3")
            if not np.isfinite(c).all():
                raise ValueError(f"contour {i} has non-finite points")
        object.__setattr__(self, "contours", contours)
        bbox = np.asarray(self.bbox_px, dtype=np.int64)
        arrays = {
            "number": np.asarray(self.number, dtype=np.int64),
            **{f: np.asarray(getattr(self, f), dtype=np.float64) for f in INDEX_FIELDS},
            "source": np.asarray(self.source, dtype=str),
            "bbox_px": bbox.reshape(0, 4) if n == 0 and bbox.size == 0 else bbox,
            "confidence": np.asarray(self.confidence, dtype=np.float64),
        }
        for name, a in arrays.items():
            expected = (n, 4) if name == "bbox_px" else (n,)
            if a.shape != expected:
                raise ValueError(f"{name} has shape {a.shape}; expected {expected} to match {n} contours")
            if a.dtype.kind == "f" and not np.isfinite(a).all():
                raise ValueError(f"{name} has non-finite values at records {np.flatnonzero(~np.isfinite(a))}")
            object.__setattr__(self, name, _frozen(a))
        if len(np.unique(arrays["number"])) != n:
            raise ValueError("record numbers are not unique")

    def __len__(self) -> int:
        return len(self.contours)

    def subset(self, indices: Sequence[int] | np.ndarray) -> ShapeLibrary:
        """Return the library of the records at positions ``indices`` (not record numbers), in that order."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        return dataclasses.replace(
            self,
            contours=[self.contours[i] for i in idx],
            **{name: getattr(self, name)[idx] for name in RECORD_FIELDS},
        )


def _frozen(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.flags.writeable = False
    return a


def build_library(
    contours_path: str | os.PathLike,
    out_path: str | os.PathLike,
    settings: ShapeIndexSettings,
    library_name: str,
    provenance: Mapping[str, Any],
    classes: Collection[str] | None = None,
) -> ShapeLibrary:
    """Measure every contour of a contours file U_m and write the library file L_m.

    Parameters
    ----------
    contours_path : path-like
        Contours file U_m: group ``contours`` (ragged, mm), datasets
        ``records/{scene,instance,class,bbox_px,confidence,mm_per_px,source}`` (N,) and
        root attribute ``material``.
    out_path : path-like
        Library file to write (layout in this module's docstring).
    settings : ShapeIndexSettings
        Knobs of the shape-index measurement, stored in the library.
    library_name : str
        Name of the library (the config's ``materials.<material>.library``).
    provenance : mapping
        Config values that made the library (root attribute ``config``).
    classes : collection of str, optional
        Keep only records whose ``records/class`` is one of these (e.g. ``{"coarse"}`` for the
        gravel of a mixed scene); all records by default.

    Returns
    -------
    ShapeLibrary
        The library written.

    Raises
    ------
    ValueError
        If no record is left (naming ``contours_path``).
    """
    with open_h5(contours_path, "contours file", [*_RAGGED, *(f"records/{n}" for n in _CONTOUR_RECORDS)], ["material"],
                 "make it again (`gsm contours extract`, `gsm recognise`, or delete it and rerun snakemake)") as f:
        material = str(f.attrs["material"])
        contours = read_ragged(f["contours"])
        rec = f["records"]
        cls = rec["class"].asstr()[...]
        source = rec["source"].asstr()[...]
        bbox = rec["bbox_px"][...]
        confidence = rec["confidence"][...]
    keep = np.arange(len(contours)) if classes is None else np.flatnonzero(np.isin(cls, list(classes)))
    if len(keep) == 0:
        which = "" if classes is None else f" of class {sorted(classes)}"
        raise ValueError(f"{os.fspath(contours_path)}: no contours{which}; cannot build an empty library")
    kept = [contours[i] for i in keep]
    values = measure(kept, settings)
    lib = ShapeLibrary(
        material=material,
        library_name=library_name,
        contours=kept,
        number=keep,
        **{f: values[f] for f in INDEX_FIELDS},
        source=source[keep],
        bbox_px=bbox[keep],
        confidence=confidence[keep],
    )
    write_library(
        out_path,
        lib,
        provenance,
        extra_attrs={
            "contours_file": os.fspath(contours_path),
            "shape_index_settings": json.dumps(dataclasses.asdict(settings), sort_keys=True),
        },
    )
    return lib


def write_library(
    path: str | os.PathLike,
    lib: ShapeLibrary,
    provenance: Mapping[str, Any],
    extra_attrs: Mapping[str, str] | None = None,
) -> None:
    """Write ``lib`` atomically to the HDF5 file ``path`` (layout in this module's docstring).

    Parameters
    ----------
    path : path-like
        Destination file; it appears only if the whole write succeeds.
    lib : ShapeLibrary
        Records to store.
    provenance : mapping
        Config values that made the library (root attribute ``config``).
    extra_attrs : mapping of str to str, optional
        More root attributes (``contours_file``, ``shape_index_settings``).
    """
    with atomic_h5(path, provenance) as f:
        f.attrs["material"] = lib.material
        f.attrs["library_name"] = lib.library_name
        for key, value in (extra_attrs or {}).items():
            f.attrs[key] = value
        write_ragged(f.create_group("contours"), lib.contours, unit="mm")
        rec = f.create_group("records")
        for name, (unit, description) in RECORD_FIELDS.items():
            data = getattr(lib, name)
            if name == "source":
                d = rec.create_dataset(name, data=data.astype(object), dtype=h5py.string_dtype())
            else:
                d = rec.create_dataset(name, data=data)
            d.attrs["unit"] = unit
            d.attrs["description"] = description


def read_library(path: str | os.PathLike) -> ShapeLibrary:
    """Read a library file written by :func:`write_library`.

    Parameters
    ----------
    path : path-like
        Library file.

    Returns
    -------
    ShapeLibrary
    """
    with open_h5(path, "shape library", [*_RAGGED, *(f"records/{n}" for n in RECORD_FIELDS)],
                 ["material", "library_name"],
                 "build it again (`gsm library build`, or delete it and rerun snakemake)") as f:
        rec = f["records"]
        return ShapeLibrary(
            material=str(f.attrs["material"]),
            library_name=str(f.attrs["library_name"]),
            contours=read_ragged(f["contours"]),
            **{name: rec[name][...] for name in RECORD_FIELDS if name != "source"},
            source=rec["source"].asstr()[...],
        )
