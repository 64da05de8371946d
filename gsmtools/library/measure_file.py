"""Measure outlines given as a DXF or CSV file (``gsm shapes measure FILE --out OUT``).

Input
-----
``.dxf``
    Closed LWPOLYLINE or 2D POLYLINE entities of model space, read by
    :func:`gsmtools.library.dxf.read_dxf` (mm; ``$INSUNITS`` honoured; other entities are
    skipped with a warning). The contour id is the ``GSMTOOLS`` XDATA tag, else ``#<handle>``.
``.csv``
    A header row with (at least) the columns ``contour_id``, ``x``, ``y``; x, y in mm. The
    rows of one contour are consecutive and in outline order (last point not repeated);
    contours keep the order in which they first appear. Blank lines are skipped.

An outline whose edges cross (a bow tie) is refused, naming it: its shoelace area would be
the difference of its lobes.

Output, chosen by the suffix of OUT
-----------------------------------
``.csv``
    Header ``contour_id,size,feret_min,feret_max,area,perimeter,EI,AI,Rg``, one row per
    contour, floats at full precision (mm, mm^2, dimensionless).
``.json``
    ``{"source": FILE, "units": {field: unit}, "settings": {...}, "records": [{field: value}]}``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np

from gsmtools.io.atomic import atomic_path
from gsmtools.library.dxf import read_dxf
from gsmtools.library.store import INDEX_FIELDS
from gsmtools.shapes.indexes import ShapeIndexSettings, measure
from gsmtools.shapes.polygon import crossing_edges, crossing_message

_CSV_COLUMNS = ("contour_id", "x", "y")
_OUTPUTS = (".csv", ".json")


def read_outlines(path: str | os.PathLike) -> list[tuple[str, np.ndarray]]:
    """Read the outlines of a ``.dxf`` or ``.csv`` file (formats in the module docstring).

    Parameters
    ----------
    path : path-like
        Input file.

    Returns
    -------
    list of (str, (n, 2) ndarray of float64, mm)
        Contour id and points, in file order.

    Raises
    ------
    ValueError
        For another suffix, a file without outlines, a malformed CSV (the message names
        the file and line) or an outline whose edges cross (naming the contour).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".dxf":
        outlines = read_dxf(path)
    elif suffix == ".csv":
        outlines = _read_csv(path)
    else:
        raise ValueError(f"{path}: outlines must be a .dxf or .csv file, not {path.suffix or 'no suffix'!r}")
    if not outlines:
        raise ValueError(f"{path}: no closed outlines found")
    for cid, points in outlines:
        edges = crossing_edges(points)
        if edges is not None:
            raise ValueError(f"{path}: contour {cid!r}: {crossing_message(points, edges)}")
    return outlines


def _read_csv(path: Path) -> list[tuple[str, np.ndarray]]:
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file; expected a header with columns {', '.join(_CSV_COLUMNS)}")
        names = [h.strip() for h in header]
        missing = [c for c in _CSV_COLUMNS if c not in names]
        if missing:
            raise ValueError(f"{path}, line 1: missing column(s) {missing}; header is {names}")
        col = {c: names.index(c) for c in _CSV_COLUMNS}
        ids: list[str] = []
        points: dict[str, list[tuple[float, float]]] = {}
        first_line: dict[str, int] = {}
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue
            line = reader.line_num
            if len(row) < len(names):
                raise ValueError(f"{path}, line {line}: {len(row)} fields, header has {len(names)}")
            cid = row[col["contour_id"]].strip()
            if not cid:
                raise ValueError(f"{path}, line {line}: empty contour_id")
            xy = tuple(_number(row[col[c]], c, path, line) for c in ("x", "y"))
            if cid not in points:
                ids.append(cid)
                points[cid] = []
                first_line[cid] = line
            elif cid != ids[-1]:
                raise ValueError(
                    f"{path}, line {line}: contour_id {cid!r} reappears after other contours; "
                    f"the rows of one contour must be consecutive (it began at line {first_line[cid]})"
                )
            points[cid].append(xy)
    for cid in ids:
        if len(points[cid]) < 3:
            raise ValueError(
                f"{path}, line {first_line[cid]}: contour {cid!r} has {len(points[cid])} point(s); at least 3 needed"
            )
    return [(cid, np.array(points[cid], dtype=np.float64)) for cid in ids]


def _number(text: str, column: str, path: Path, line: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{path}, line {line}: {column} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{path}, line {line}: {column} = {text!r} is not finite")
    return value


def measure_outlines(
    in_path: str | os.PathLike,
    out_path: str | os.PathLike,
    settings: ShapeIndexSettings | None = None,
) -> list[dict[str, str | float]]:
    """Measure size and shape indexes of every outline of a file; write CSV or JSON atomically.

    Parameters
    ----------
    in_path : path-like
        ``.dxf`` or ``.csv`` outlines (see :func:`read_outlines`).
    out_path : path-like
        ``.csv`` or ``.json`` result (module docstring).
    settings : ShapeIndexSettings, optional
        Shape-index knobs; the defaults of :class:`ShapeIndexSettings` if omitted.

    Returns
    -------
    list of dict
        One record per contour: ``contour_id`` and the fields of
        :data:`gsmtools.library.store.INDEX_FIELDS`.

    Raises
    ------
    ValueError
        For an output suffix other than .csv or .json, or a bad input (see :func:`read_outlines`).
    """
    out_path = Path(out_path)
    suffix = out_path.suffix.lower()
    if suffix not in _OUTPUTS:
        raise ValueError(f"{out_path}: output must end in .csv or .json, not {out_path.suffix or 'no suffix'!r}")
    settings = ShapeIndexSettings() if settings is None else settings
    outlines = read_outlines(in_path)
    values = measure([pts for _, pts in outlines], settings)
    records = [
        {"contour_id": cid, **{f: float(values[f][i]) for f in INDEX_FIELDS}} for i, (cid, _) in enumerate(outlines)
    ]
    with atomic_path(out_path) as tmp:
        if suffix == ".csv":
            with tmp.open("w", newline="") as fh:
                writer = csv.DictWriter(fh, fieldnames=["contour_id", *INDEX_FIELDS], lineterminator="\n")
                writer.writeheader()
                writer.writerows(records)  # str(float) is the shortest exact repr
        else:
            doc = {
                "source": os.fspath(in_path),
                "units": {f: unit for f, (unit, _) in INDEX_FIELDS.items()},
                "settings": dataclasses.asdict(settings),
                "records": records,
            }
            tmp.write_text(json.dumps(doc, indent=1) + "\n")
    return records
