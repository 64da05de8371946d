"""Range queries on a shape library (paper 2.3, steps 1-3 of sample preparation).

A range is written ``LO:HI`` with either end open (``:0.2``, ``5:``); both bounds are
inclusive. A query is a mapping of field names to ranges, all of which a record must meet.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping

import numpy as np

from gsmtools.library.draw import draw_selection
from gsmtools.library.dxf import write_dxf
from gsmtools.library.store import INDEX_FIELDS, ShapeLibrary, read_library

#: Fields a query may restrict.
QUERY_FIELDS = tuple(INDEX_FIELDS)


def parse_range(text: str) -> tuple[float, float]:
    """Parse ``"LO:HI"``, ``"LO:"`` or ``":HI"`` into inclusive bounds.

    Parameters
    ----------
    text : str
        The range; an open end becomes -inf or +inf.

    Returns
    -------
    (float, float)
        ``(lo, hi)`` with ``lo <= hi``.

    Raises
    ------
    ValueError
        For a single value, a range with no bound, a bound that is not a number, or lo > hi.
    """
    parts = text.strip().split(":")
    if len(parts) != 2:
        raise ValueError(f"range {text!r}: write LO:HI, LO: or :HI (one ':'), e.g. 0.7:0.9")
    lo_text, hi_text = (p.strip() for p in parts)
    if not lo_text and not hi_text:
        raise ValueError(f"range {text!r} has no bound; write LO:HI, LO: or :HI")
    lo = _bound(lo_text, -math.inf, text)
    hi = _bound(hi_text, math.inf, text)
    if lo > hi:
        raise ValueError(f"range {text!r}: lower bound {lo:g} is above upper bound {hi:g}")
    return lo, hi


def _bound(text: str, open_value: float, whole: str) -> float:
    if not text:
        return open_value
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"range {whole!r}: {text!r} is not a number") from None
    if math.isnan(value):
        raise ValueError(f"range {whole!r}: a bound cannot be NaN")
    return value


def select(lib: ShapeLibrary, ranges: Mapping[str, tuple[float | None, float | None]]) -> np.ndarray:
    """Positions of the records that lie in every given range (bounds inclusive).

    Parameters
    ----------
    lib : ShapeLibrary
        Library to search.
    ranges : mapping of str to (lo, hi)
        Field (one of :data:`QUERY_FIELDS`) to bounds in the field's unit (mm, mm^2 or 1);
        ``None`` or an infinite bound is open. An empty mapping selects everything.

    Returns
    -------
    (K,) ndarray of int64
        Ascending positions in ``lib`` (use ``lib.number[...]`` for record numbers).

    Raises
    ------
    ValueError
        For an unknown field.
    """
    unknown = sorted(set(ranges) - set(QUERY_FIELDS))
    if unknown:
        raise ValueError(f"unknown field(s) {unknown}; a query may use {list(QUERY_FIELDS)}")
    keep = np.ones(len(lib), dtype=bool)
    for field, (lo, hi) in ranges.items():
        values = getattr(lib, field)
        if lo is not None:
            keep &= values >= lo
        if hi is not None:
            keep &= values <= hi
    return np.flatnonzero(keep)


def query_library(
    lib_path: str | os.PathLike,
    ranges: Mapping[str, str],
    out_dxf: str | os.PathLike | None = None,
    out_png: str | os.PathLike | None = None,
) -> ShapeLibrary:
    """Select records of a library file by ranges; optionally export them to DXF and draw them.

    Parameters
    ----------
    lib_path : path-like
        Library file (see :mod:`gsmtools.library.store`).
    ranges : mapping of str to str
        Field to range text, e.g. ``{"EI": "0.7:0.9", "size": "5:"}`` (see :func:`parse_range`).
    out_dxf : path-like, optional
        DXF of the selected contours: one closed LWPOLYLINE each, in mm, on the layer named
        after the library, tagged with its record number (see :mod:`gsmtools.library.dxf`).
    out_png : path-like, optional
        Picture of the selection (see :func:`gsmtools.library.draw.draw_selection`).

    Returns
    -------
    ShapeLibrary
        The selected records.

    Raises
    ------
    ValueError
        For a malformed range or unknown field, or if nothing is selected (naming the ranges).
    """
    bounds = {field: parse_range(text) for field, text in ranges.items()}
    lib = read_library(lib_path)
    idx = select(lib, bounds)
    if len(idx) == 0:
        asked = ", ".join(f"{k}={v}" for k, v in ranges.items()) or "no ranges"
        raise ValueError(f"{os.fspath(lib_path)}: no record has {asked} (library of {len(lib)} records)")
    if out_png is not None:
        draw_selection(out_png, lib, idx)
    chosen = lib.subset(idx)
    if out_dxf is not None:
        write_dxf(out_dxf, chosen.contours, [int(n) for n in chosen.number], layer=chosen.library_name)
    return chosen
