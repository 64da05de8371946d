"""Clump templates of one material: disc bodies in the normalised frame, and their HDF5 file.

A template is one library particle as discs (:func:`gsmtools.clumps.fit.fit_clump`),
in the particle's normalised frame: origin at the polygon's area centroid, lengths in
units of its equivalent diameter ``d_eq``. :meth:`ClumpTemplates.scaled` places a
template at any size and orientation; :meth:`ClumpTemplates.mass_properties` gives the
mass and polar inertia of the *true polygon* at that size (DESIGN.md section 5), never
the sum over overlapping discs.

HDF5 layout (``clumps/{material}.h5``)
--------------------------------------
Root attributes
    ``material`` : str
    ``library_name`` : str
        ``L_B``, ``L_C``, ``L_F``, ... of the library the templates came from.
    ``max_ei_error`` : float, dimensionless
        Tolerance on ``|EI(union) - EI(contour)|``.
    ``max_hausdorff`` : float, units of d_eq
        Tolerance on the Hausdorff distance of the outlines (the corner measure).
    ``min_area_iou`` : float, dimensionless
        Tolerance on the area IoU (see :mod:`gsmtools.clumps.shape_error` for all three).
    ``max_discs`` : int
        Most discs per template.
    ``discs_only`` : bool
        True when every particle was made one disc of equal area whatever its shape (the
        ``clumps.sand_as_discs`` simplification); the tolerances were then not applied.
    ``gsmtools_version``, ``config``, ``created_utc``
        Provenance, see :mod:`gsmtools.io.h5`.
Group ``discs``, ragged over the T templates
    ``xyr`` (D, 3) float64, units of d_eq: disc centre x, y and radius r; ``offsets``
    (T + 1,) int64: template ``i`` is ``xyr[offsets[i]:offsets[i + 1]]``.
Group ``outlines``
    Ragged (T) polygons in the normalised frame, units of d_eq, counter-clockwise:
    ``points`` (P, 2) and ``offsets`` (T + 1,), see :func:`gsmtools.io.h5.write_ragged`.
Group ``records``, one (T,) dataset per field of :data:`RECORD_FIELDS`, each with
    attributes ``unit`` and ``description``: the per-body shape error, what the DEM
    simulates against what the library measured:

    ================ ========= ====== ==================================================
    dataset          shape     unit   meaning
    ================ ========= ====== ==================================================
    ``number``       (T,) i8   1      record number of the particle in its library
    ``n_discs``      (T,) i8   1      discs of the body
    ``converged``    (T,) i8   1      1 if the body meets every tolerance, else 0
    ``area_iou``     (T,) f8   1      area IoU of the union (holes filled) and polygon
    ``hausdorff``    (T,) f8   d_eq   Hausdorff distance of the union's outline and the
                                      contour, in equivalent diameters
    ``EI``           (T,) f8   1      EI of the union's outline (Eqs. 3-4)
    ``AI``           (T,) f8   1      AI of the union's outline (Eqs. 5-11; counts the
                                      cusps between discs as corners)
    ``Rg``           (T,) f8   1      Rg of the union's outline (Eq. 12)
    ``EI_ref`` ...   (T,) f8   1      ``EI_ref``, ``AI_ref``, ``Rg_ref``: of the contour
    ``polar_moment`` (T,) f8   d_eq^4 ``J / d_eq^4`` of the polygon about its centroid
    ================ ========= ====== ==================================================
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Mapping, Sequence
from typing import Any

import h5py
import numpy as np

from gsmtools.clumps.discs import NORMALISED_AREA, normalise, union_outline
from gsmtools.clumps.fit import fit_clump
from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.io.h5 import atomic_h5, read_ragged, write_ragged
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

log = logging.getLogger("gsmtools")

#: Per-template fields, datasets ``records/<name>``: name -> (unit, description).
RECORD_FIELDS: dict[str, tuple[str, str]] = {
    "number": ("1", "record number of the particle in its shape library"),
    "n_discs": ("1", "number of discs of the template"),
    "converged": ("1", "1 if the disc union meets every shape tolerance, 0 if it is the best found"),
    "area_iou": ("1", "area intersection over union of the disc union (holes filled) and the polygon"),
    "hausdorff": ("d_eq", "Hausdorff distance between the disc union's outline and the contour, / d_eq"),
    "EI": ("1", "elongation index of the disc union's outline (paper Eqs. 3-4)"),
    "AI": ("1", "angularity index of the disc union's outline (paper Eqs. 5-11)"),
    "Rg": ("1", "roughness index of the disc union's outline (paper Eq. 12)"),
    "EI_ref": ("1", "elongation index of the original contour"),
    "AI_ref": ("1", "angularity index of the original contour"),
    "Rg_ref": ("1", "roughness index of the original contour"),
    "polar_moment": ("d_eq^4", "polar second moment of area of the polygon about its centroid, J / d_eq^4"),
}

_INT_FIELDS = ("number", "n_discs", "converged")
_TOLERANCE_FIELDS = tuple(field.name for field in dataclasses.fields(ShapeTolerance))


@dataclasses.dataclass(frozen=True, eq=False)
class ClumpTemplates:
    """Disc templates of one material, validated and read-only.

    Parameters
    ----------
    material : str
    library_name : str
    tolerance : ShapeTolerance
        Tolerances the templates were fitted to.
    max_discs : int
        Disc limit of the fit, >= 1.
    discs_only : bool
        Every template is one disc of equal area, whatever the shape (tolerances not applied).
    discs : sequence of (k_i, 3) ndarray of float, units of d_eq
        Disc centres and radii of each template, centroid frame. Stored as a tuple.
    outlines : sequence of (n_i, 2) ndarray of float, units of d_eq
        The polygon of each template in the same frame (area pi / 4). Stored as a tuple.
    number, n_discs, converged : (T,) ndarray of int64
        Library record numbers (unique), disc counts (``len(discs[i])``) and whether each
        template meets the tolerances (1) or is the best found (0).
    area_iou, EI, AI, Rg, EI_ref, AI_ref, Rg_ref : (T,) ndarray of float64, dimensionless
        Fit quality: area IoU, and the shape indexes of the disc union's outline and of
        the original contour.
    hausdorff : (T,) ndarray of float64, units of d_eq
        Hausdorff distance of the union's outline and the contour.
    polar_moment : (T,) ndarray of float64, dimensionless
        ``J / d_eq^4`` of the polygon about its centroid.

    Raises
    ------
    ValueError
        If lengths differ, an array has the wrong shape or non-finite values, a radius is
        not positive, ``n_discs`` disagrees with ``discs``, or numbers repeat.
    """

    material: str
    library_name: str
    tolerance: ShapeTolerance
    max_discs: int
    discs_only: bool
    discs: tuple[np.ndarray, ...]
    outlines: tuple[np.ndarray, ...]
    number: np.ndarray
    n_discs: np.ndarray
    converged: np.ndarray
    area_iou: np.ndarray
    hausdorff: np.ndarray
    EI: np.ndarray
    AI: np.ndarray
    Rg: np.ndarray
    EI_ref: np.ndarray
    AI_ref: np.ndarray
    Rg_ref: np.ndarray
    polar_moment: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.tolerance, ShapeTolerance):
            raise ValueError(f"tolerance must be a ShapeTolerance, got {self.tolerance!r}")
        if self.max_discs < 1:
            raise ValueError(f"max_discs must be >= 1, got {self.max_discs}")
        discs = tuple(_frozen(np.asarray(d, dtype=np.float64)) for d in self.discs)
        outlines = tuple(_frozen(np.asarray(o, dtype=np.float64)) for o in self.outlines)
        n = len(discs)
        if len(outlines) != n:
            raise ValueError(f"{len(outlines)} outlines for {n} templates")
        for i, (d, o) in enumerate(zip(discs, outlines)):
            if d.ndim != 2 or d.shape[1] != 3 or len(d) == 0:
                raise ValueError(f"template {i}: discs have shape {d.shape}; expected (k, 3), k >= 1")
            if not np.isfinite(d).all() or (d[:, 2] <= 0).any():
                raise ValueError(f"template {i}: discs need finite values and radii > 0")
            if o.ndim != 2 or o.shape[1] != 2 or len(o) < 3 or not np.isfinite(o).all():
                raise ValueError(f"template {i}: outline has shape {o.shape}; expected finite (n, 2), n >= 3")
        object.__setattr__(self, "discs", discs)
        object.__setattr__(self, "outlines", outlines)
        for name in RECORD_FIELDS:
            a = np.asarray(getattr(self, name), dtype=np.int64 if name in _INT_FIELDS else np.float64)
            if a.shape != (n,):
                raise ValueError(f"{name} has shape {a.shape}; expected ({n},)")
            if not np.isfinite(a).all():
                raise ValueError(f"{name} has non-finite values")
            object.__setattr__(self, name, _frozen(a))
        if not np.array_equal(self.n_discs, [len(d) for d in discs]):
            raise ValueError("n_discs does not match the disc arrays")
        if not np.isin(self.converged, (0, 1)).all():
            raise ValueError("converged must be 0 or 1")
        if len(np.unique(self.number)) != n:
            raise ValueError("record numbers are not unique")

    def __len__(self) -> int:
        return len(self.discs)

    def scaled(self, template_index: int, d_eq_m: float, angle_rad: float) -> np.ndarray:
        """Discs of one template at a size and orientation, about its centroid.

        Parameters
        ----------
        template_index : int
            Position of the template (not its record number).
        d_eq_m : float, m
            Equivalent diameter of the particle, > 0.
        angle_rad : float, rad
            Counter-clockwise rotation about the centroid.

        Returns
        -------
        (k, 3) ndarray of float, m
            Disc centres relative to the body's centre of mass, and radii.
        """
        if not d_eq_m > 0:
            raise ValueError(f"d_eq_m must be > 0, got {d_eq_m}")
        xyr = self.discs[template_index] * d_eq_m
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        out = xyr.copy()
        out[:, 0] = c * xyr[:, 0] - s * xyr[:, 1]
        out[:, 1] = s * xyr[:, 0] + c * xyr[:, 1]
        return out

    def mass_properties(self, template_index: int, d_eq_m: float, density: float) -> tuple[float, float]:
        """Mass and polar inertia of the polygon of one template, per metre of thickness.

        Parameters
        ----------
        template_index : int
            Position of the template (not its record number).
        d_eq_m : float, m
            Equivalent diameter of the particle, > 0.
        density : float, kg/m^3
            Solid density, > 0 (2600 in the paper).

        Returns
        -------
        mass : float, kg per m of thickness
            ``rho (pi / 4) d_eq^2``.
        inertia : float, kg m^2 per m of thickness
            ``rho J_n d_eq^4`` about the centroidal axis normal to the plane, ``J_n`` the
            template's ``polar_moment``.
        """
        if not (d_eq_m > 0 and density > 0):
            raise ValueError(f"d_eq_m and density must be > 0, got {d_eq_m}, {density}")
        mass = density * NORMALISED_AREA * d_eq_m**2
        inertia = density * float(self.polar_moment[template_index]) * d_eq_m**4
        return mass, inertia


def _frozen(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.flags.writeable = False
    return a


def build_templates(
    contours: Sequence[np.ndarray],
    numbers: Sequence[int] | np.ndarray,
    ref_indexes: Mapping[str, np.ndarray],
    tolerance: ShapeTolerance,
    max_discs: int,
    shape_settings: ShapeIndexSettings,
    material: str = "",
    library_name: str = "",
    discs_only: bool = False,
) -> ClumpTemplates:
    """Fit discs to every contour and measure the shape error of each disc union.

    A contour that does not meet ``tolerance`` within ``max_discs`` discs keeps the best
    body found, and a warning (logger ``gsmtools``) names its record and its errors.

    Parameters
    ----------
    contours : sequence of (n_i, 2) array_like of float, mm (any unit)
        Closed particle outlines, first point not repeated.
    numbers : (T,) array_like of int
        Library record number of each contour, unique.
    ref_indexes : mapping with keys ``"EI"``, ``"AI"``, ``"Rg"`` of (T,) array_like
        Shape indexes of the original contours (e.g. the library's), measured with
        ``shape_settings`` so that they compare with the union's.
    tolerance : ShapeTolerance
    max_discs : int
        Most discs per template.
    shape_settings : ShapeIndexSettings
        Settings for measuring EI during the fit and the union outlines after it.
    material, library_name : str
        Stored with the templates; ``library_name`` names the records in warnings.
    discs_only : bool, default False
        Make every contour one disc of equal area at its centroid, whatever its shape
        (a simplification; the errors are still measured and stored, and no warning is given).

    Returns
    -------
    ClumpTemplates
    """
    fits = []
    for number, contour in zip(numbers, contours, strict=True):
        fit = fit_clump(contour, tolerance, 1 if discs_only else max_discs, shape_settings)
        if not (fit.converged or discs_only):
            e = fit.error
            log.warning("%s record %d: no body of at most %d discs meets the tolerance; kept the best, "
                        "%d discs: |dEI| %.3f (max %g), Hausdorff %.3f d_eq (max %g), area IoU %.3f (min %g)",
                        library_name or material, int(number), max_discs, fit.n_discs, e.ei_error,
                        tolerance.max_ei_error, e.hausdorff, tolerance.max_hausdorff, e.area_iou,
                        tolerance.min_area_iou)
        fits.append(fit)
    outlines = [normalise(c)[0] for c in contours]
    union = measure([union_outline(f.xyr) for f in fits], shape_settings)
    return ClumpTemplates(
        material=material,
        library_name=library_name,
        tolerance=tolerance,
        max_discs=int(max_discs),
        discs_only=bool(discs_only),
        discs=[f.xyr for f in fits],
        outlines=outlines,
        number=np.asarray(numbers),
        n_discs=np.array([f.n_discs for f in fits]),
        converged=np.array([int(f.converged) for f in fits]),
        area_iou=np.array([f.error.area_iou for f in fits]),
        hausdorff=np.array([f.error.hausdorff for f in fits]),
        EI=union["EI"],
        AI=union["AI"],
        Rg=union["Rg"],
        EI_ref=ref_indexes["EI"],
        AI_ref=ref_indexes["AI"],
        Rg_ref=ref_indexes["Rg"],
        polar_moment=np.array([f.polar_moment for f in fits]),
    )


def write_templates(path: str | os.PathLike, templates: ClumpTemplates, provenance: Mapping[str, Any]) -> None:
    """Write templates atomically to the HDF5 file ``path`` (layout in this module's docstring).

    Parameters
    ----------
    path : path-like
        Destination; it appears only if the whole write succeeds.
    templates : ClumpTemplates
    provenance : mapping
        Config values that made the templates (root attribute ``config``).
    """
    with atomic_h5(path, provenance) as f:
        f.attrs["material"] = templates.material
        f.attrs["library_name"] = templates.library_name
        for name, value in dataclasses.asdict(templates.tolerance).items():
            f.attrs[name] = value
        f.attrs["max_discs"] = templates.max_discs
        f.attrs["discs_only"] = templates.discs_only
        g = f.create_group("discs")
        xyr = g.create_dataset("xyr", data=np.concatenate(templates.discs).reshape(-1, 3))
        xyr.attrs["unit"] = "d_eq"
        xyr.attrs["shape"] = "(D, 3): x, y, r"
        g.create_dataset("offsets", data=np.concatenate([[0], np.cumsum(templates.n_discs)]).astype(np.int64))
        write_ragged(f.create_group("outlines"), templates.outlines, unit="d_eq")
        rec = f.create_group("records")
        for name, (unit, description) in RECORD_FIELDS.items():
            d = rec.create_dataset(name, data=getattr(templates, name))
            d.attrs["unit"] = unit
            d.attrs["description"] = description


def read_templates(path: str | os.PathLike) -> ClumpTemplates:
    """Read a file written by :func:`write_templates`.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    ClumpTemplates
    """
    with h5py.File(path, "r") as f:
        xyr = f["discs/xyr"][...]
        offsets = f["discs/offsets"][...]
        return ClumpTemplates(
            material=str(f.attrs["material"]),
            library_name=str(f.attrs["library_name"]),
            tolerance=ShapeTolerance(**{name: float(f.attrs[name]) for name in _TOLERANCE_FIELDS}),
            max_discs=int(f.attrs["max_discs"]),
            discs_only=bool(f.attrs["discs_only"]),
            discs=[xyr[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)],
            outlines=read_ragged(f["outlines"]),
            **{name: f["records"][name][...] for name in RECORD_FIELDS},
        )
