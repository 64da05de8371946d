"""Particle contours to and from DXF drawings (paper 2.3, step 3 of sample preparation).

Files written here are DXF R2010 with drawing units millimetres (``$INSUNITS = 4``). Each
particle is one closed ``LWPOLYLINE`` in model space, on one layer (the library name by
default), with its points in mm and the last point not repeated.

Tagging: each polyline carries its name (for library exports, the record number) as extended
data (XDATA) of the registered application ``GSMTOOLS``: a single string group
``(1000, name)``. XDATA travels with the entity through CAD edits and copies, which a
separate TEXT entity or a handle table would not. Polylines without this tag (drawn by other
software) are named ``#<handle>`` when read.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence

import ezdxf
import numpy as np
from ezdxf import units
from ezdxf.lldxf.const import DXFError

from gsmtools.io.atomic import atomic_path

#: Registered application name of the XDATA tag that names each polyline.
APPID = "GSMTOOLS"
_MM = 4  # DXF $INSUNITS code of millimetres

log = logging.getLogger("gsmtools")


def write_dxf(
    path: str | os.PathLike,
    contours: Sequence[np.ndarray],
    names: Sequence[str | int],
    layer: str = "PARTICLES",
) -> None:
    """Write contours as closed LWPOLYLINEs in mm, each tagged with its name, atomically.

    Parameters
    ----------
    path : path-like
        Destination ``.dxf`` file.
    contours : sequence of (n_i, 2) ndarray of float, mm
        Closed outlines, n_i >= 3, last point not repeated.
    names : sequence of str or int, same length as ``contours``
        Tag of each polyline (e.g. the record number).
    layer : str
        Layer of all polylines (e.g. the library name ``L_B``).

    Raises
    ------
    ValueError
        If ``names`` and ``contours`` differ in length or a contour is not (n, 2), n >= 3.
    """
    if len(names) != len(contours):
        raise ValueError(f"{len(names)} names for {len(contours)} contours")
    doc = ezdxf.new("R2010", units=_MM)
    doc.appids.add(APPID)
    doc.layers.add(layer)
    msp = doc.modelspace()
    for name, contour in zip(names, contours):
        pts = np.asarray(contour, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise ValueError(f"contour {name!s} has shape {pts.shape}; expected (n, 2) with n >= 3")
        poly = msp.add_lwpolyline(pts.tolist(), format="xy", close=True)
        poly.dxf.layer = layer
        poly.set_xdata(APPID, [(1000, str(name))])
    with atomic_path(path) as tmp:
        doc.saveas(tmp)


def read_dxf(path: str | os.PathLike) -> list[tuple[str, np.ndarray]]:
    """Read the closed LWPOLYLINE and 2D POLYLINE entities of a DXF's model space, in mm.

    Coordinates are converted to mm from the drawing's ``$INSUNITS``; a unitless drawing
    (0) is taken to be in mm. A repeated closing point is dropped. Everything else of model
    space (open polylines, circles, lines, text, 3D polylines, ...) is skipped, and one
    warning lists what was skipped by type and handle; arc segments (bulges) are read as
    straight edges, with a warning.

    Parameters
    ----------
    path : path-like
        DXF file.

    Returns
    -------
    list of (str, (n, 2) ndarray of float64, mm)
        Name (the ``GSMTOOLS`` XDATA tag, else ``#<handle>``) and points of each closed
        polyline, in file order.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        Naming the file: not a DXF file, or a damaged or truncated one; or naming the
        entity's handle: a closed polyline of fewer than 3 points.
    """
    try:
        doc = ezdxf.readfile(os.fspath(path))
    except FileNotFoundError:
        raise FileNotFoundError(f"{os.fspath(path)} does not exist") from None
    except (OSError, DXFError, UnicodeDecodeError) as exc:  # ezdxf: OSError for "not a DXF file"
        raise ValueError(f"{os.fspath(path)} is not a readable DXF file ({exc}); it may be damaged or cut short: "
                         "export it again from the CAD program (DXF R12 or later)") from None
    code = doc.header.get("$INSUNITS", 0)
    scale = 1.0 if code in (0, _MM) else units.conversion_factor(code, _MM)
    out = []
    skipped: dict[str, list[str]] = {}
    arcs = []
    for entity in doc.modelspace():
        kind, handle = entity.dxftype(), f"#{entity.dxf.handle}"
        if kind == "LWPOLYLINE":
            points = np.array(entity.get_points("xyb"), dtype=np.float64).reshape(-1, 3)
            pts = points[:, :2]
            if np.any(points[:, 2] != 0):
                arcs.append(handle)
        elif kind == "POLYLINE" and entity.is_2d_polyline:
            pts = np.array([(v.dxf.location.x, v.dxf.location.y) for v in entity.vertices], dtype=np.float64)
            pts = pts.reshape(-1, 2)
            if any(v.dxf.bulge for v in entity.vertices):
                arcs.append(handle)
        else:
            what = "3D POLYLINE" if kind == "POLYLINE" else kind
            skipped.setdefault(what, []).append(handle)
            continue
        if not entity.is_closed:
            skipped.setdefault(f"open {kind}", []).append(handle)
            continue
        if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) < 3:
            tag = "" if _name(entity) == handle else f" (tagged {_name(entity)!r})"
            raise ValueError(f"{os.fspath(path)}: closed {kind} {handle}{tag} has {len(pts)} point(s); an outline "
                             "needs at least 3: delete it or redraw it in the CAD program")
        out.append((_name(entity), pts * scale))
    if skipped:
        listed = "; ".join(f"{len(h)} {kind} ({', '.join(h[:5])}{', ...' if len(h) > 5 else ''})"
                           for kind, h in skipped.items())
        log.warning("%s: skipped %d entities that are not closed polylines: %s; only closed LWPOLYLINE and 2D "
                    "POLYLINE entities are outlines (close a polyline, or draw a circle as one, to measure it)",
                    os.fspath(path), sum(map(len, skipped.values())), listed)
    if arcs:
        log.warning("%s: arc segments (bulges) of %s read as straight edges; add vertices along the arcs to keep their "
                    "shape", os.fspath(path), ", ".join(arcs))
    return out


def _name(entity) -> str:
    if entity.has_xdata(APPID):
        return str(entity.get_xdata(APPID)[0].value)
    return f"#{entity.dxf.handle}"
