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

import os
from collections.abc import Sequence

import ezdxf
import numpy as np
from ezdxf import units

from gsmtools.io.atomic import atomic_path

#: Registered application name of the XDATA tag that names each polyline.
APPID = "GSMTOOLS"
_MM = 4  # DXF $INSUNITS code of millimetres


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

    Open polylines, other entities and bulges (arc segments) are ignored. Coordinates are
    converted to mm from the drawing's ``$INSUNITS``; a unitless drawing (0) is taken to be
    in mm. A repeated closing point is dropped.

    Parameters
    ----------
    path : path-like
        DXF file.

    Returns
    -------
    list of (str, (n, 2) ndarray of float64, mm)
        Name (the ``GSMTOOLS`` XDATA tag, else ``#<handle>``) and points of each closed
        polyline, in file order.
    """
    doc = ezdxf.readfile(os.fspath(path))
    code = doc.header.get("$INSUNITS", 0)
    scale = 1.0 if code in (0, _MM) else units.conversion_factor(code, _MM)
    out = []
    for entity in doc.modelspace().query("LWPOLYLINE POLYLINE"):
        if entity.dxftype() == "LWPOLYLINE":
            pts = np.array(entity.get_points("xy"), dtype=np.float64).reshape(-1, 2)
        elif entity.is_2d_polyline:
            xy = [(v.dxf.location.x, v.dxf.location.y) for v in entity.vertices]
            pts = np.array(xy, dtype=np.float64).reshape(-1, 2)
        else:
            continue
        if not entity.is_closed:
            continue
        if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
            pts = pts[:-1]
        out.append((_name(entity), pts * scale))
    return out


def _name(entity) -> str:
    if entity.has_xdata(APPID):
        return str(entity.get_xdata(APPID)[0].value)
    return f"#{entity.dxf.handle}"
