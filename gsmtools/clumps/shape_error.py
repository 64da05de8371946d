"""How far a union of discs is from the particle it stands for: tolerances and measures.

A body is judged on three errors against its contour, all in the contour's normalised
frame (centroid at the origin, lengths in units of ``d_eq``; see
:func:`gsmtools.clumps.discs.normalise`):

``ei_error``
    ``|EI(union outline) - EI(contour)|``, the elongation index of paper Eqs. 3-4
    measured the library's way (:func:`gsmtools.shapes.indexes.elongation` on
    ``resample_points`` points). Elongation sets the fabric a packing can build.
``hausdorff``, units of d_eq
    The Hausdorff distance between the outline of the union and the contour: the
    farthest any point of either lies from the other. This is the corner measure.
``area_iou``
    Area intersection over union of the region inside the union's outer outline (holes
    between discs filled: no other body can reach them) and the polygon.

Why the Hausdorff distance and not the AI of the union
------------------------------------------------------
A union of discs has a concave cusp wherever two circles meet on its outline. The
angularity index AI (Eqs. 5-11) counts every reversal of the outline's tangent, so it
reads each cusp as a corner, however shallow: the union of many small discs along a
straight side scores as angular as a star, and the AI error of a clump is not even
monotonic in its fidelity (``bench/results/clump_fidelity.md``, old generator: cobble's
median |dAI| 0.036 at area IoU 0.90 and 0.221 at 0.93). The Hausdorff distance weighs a
cusp by its depth, so shallow cusps cost little, and it sees what makes a corner matter
in a contact law: a corner of interior angle ``alpha`` whose nearest disc has radius
``rho`` is cut by ``rho (1 / sin(alpha / 2) - 1)`` at its tip, so a bound ``h`` on the
distance forces discs of radius at most ``h / (1 / sin(alpha / 2) - 1)`` into every
corner (``0.12 d_eq`` at a right angle for ``h = 0.05``), sharper corners getting smaller
discs: the union keeps the contour's corners at the scale ``h``. It also bounds how far
a disc may bulge out of the contour. Area IoU alone does neither: corners are little area.

Measured (``bench/results/clump_fidelity.md``, the demo libraries): under the Hausdorff
tolerance the AI error falls as the tolerance tightens (ballast median |dAI| 0.19, 0.12,
0.08 at 0.08, 0.05, 0.035 d_eq), where under an area tolerance alone it did not (0.44,
0.49, 0.27 at IoU 0.85, 0.90, 0.93). The alternative corner measure, the AI of the union
with its cusps filled (closed by a disc of 0.05 d_eq, the contour closed alike), tracks the
contour's AI no better than the raw AI (rank correlations within 0.08 of each other, not
consistently higher), and neither follows it closely below ten discs a body (0.1-0.6;
0.9 at 20 discs): AI, a count of tangent reversals of a 10-harmonic series, is not a
tolerance a few discs can be held to, while a distance is. The union's AI is still
recorded, per body, with the others.

Accuracy: the contour is sampled every ``spacing`` (its vertices included) and the
union outline every ``spacing`` along its arcs, so the distance is exact to about half a
spacing (``0.0025 d_eq`` by default); the IoU is counted on pixel centres, ``pixels``
across the contour's larger extent, with room for discs to reach ``reach`` beyond it
(parts farther out are not counted; such a body fails the distance anyway).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from gsmtools.clumps.discs import PolygonRaster, normalise, outer_outline
from gsmtools.shapes.indexes import ShapeIndexSettings, elongation
from gsmtools.shapes.polygon import perimeter, resample_by_arclength


@dataclass(frozen=True)
class ShapeTolerance:
    """What a clump must meet against its contour.

    Parameters
    ----------
    max_ei_error : float, dimensionless
        Largest ``|dEI|``, in (0, 1).
    max_hausdorff : float, units of d_eq
        Largest Hausdorff distance between the outlines, > 0.
    min_area_iou : float, dimensionless
        Least area IoU, in (0, 1).

    Raises
    ------
    ValueError
        For a value out of range; the message names it.
    """

    max_ei_error: float
    max_hausdorff: float
    min_area_iou: float

    def __post_init__(self) -> None:
        if not 0.0 < self.max_ei_error < 1.0:
            raise ValueError(f"max_ei_error must be in (0, 1), got {self.max_ei_error}")
        if not self.max_hausdorff > 0.0:
            raise ValueError(f"max_hausdorff must be > 0 (units of d_eq), got {self.max_hausdorff}")
        if not 0.0 < self.min_area_iou < 1.0:
            raise ValueError(f"min_area_iou must be in (0, 1), got {self.min_area_iou}")


@dataclass(frozen=True)
class ShapeError:
    """The errors of one disc union against its contour (see the module docstring).

    Attributes
    ----------
    ei_error : float, dimensionless
    hausdorff : float, units of d_eq
    area_iou : float, dimensionless
    """

    ei_error: float
    hausdorff: float
    area_iou: float

    def excess(self, tolerance: ShapeTolerance) -> float:
        """The worst error as a multiple of its tolerance: <= 1 when every tolerance is met."""
        return max(self.ei_error / tolerance.max_ei_error, self.hausdorff / tolerance.max_hausdorff,
                   (1.0 - self.area_iou) / (1.0 - tolerance.min_area_iou))

    def within(self, tolerance: ShapeTolerance) -> bool:
        """Whether every tolerance is met."""
        return self.excess(tolerance) <= 1.0


class ShapeTarget:
    """One contour in its normalised frame, ready to score disc unions against.

    Parameters
    ----------
    contour : (n, 2) array_like of float, any length unit
        Closed simple polygon, first point not repeated.
    settings : ShapeIndexSettings
        How EI is measured (``resample_points``), as in the library.
    spacing : float, default 0.005
        Sampling step of both outlines for the distance, units of d_eq.
    pixels : int, default 200
        IoU raster: pixels across the contour's larger extent.
    reach : float, default 0.2
        Room beyond the contour for the IoU raster, units of d_eq.

    Attributes
    ----------
    outline : (n, 2) ndarray of float, units of d_eq
        The contour, counter-clockwise, centroid at the origin, area pi / 4.
    boundary : (m, 2) ndarray of float, units of d_eq
        The contour sampled at uniform arc length, at most ``spacing`` apart.
    ei : float
        EI of the contour.
    polar_moment : float, dimensionless
        ``J / d_eq^4`` of the polygon about its centroid.
    raster : PolygonRaster
        The polygon on pixel centres (also gives the distance transform for seeding).
    """

    def __init__(self, contour: np.ndarray, settings: ShapeIndexSettings, spacing: float = 0.005,
                 pixels: int = 200, reach: float = 0.2) -> None:
        self.outline, polygon = normalise(contour)
        self.polar_moment = float(polygon.second_moment / (4.0 * polygon.area / np.pi) ** 2)
        self.settings, self.spacing = settings, spacing
        n = int(np.ceil(perimeter(self.outline) / spacing))
        self.boundary = resample_by_arclength(self.outline, n)
        self._tree = cKDTree(np.vstack([self.boundary, self.outline]))  # vertices: corners exactly
        self.ei = float(self._elongation(self.outline))
        self.raster = PolygonRaster(self.outline, pixels, margin=reach)

    def _elongation(self, outline: np.ndarray) -> float:
        points = resample_by_arclength(outline, self.settings.resample_points)  # CCW, as in measure()
        return float(elongation(points[None])[0])

    def gaps(self, xyr: np.ndarray, points: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance of contour points to the union of discs, and the nearest disc.

        Parameters
        ----------
        xyr : (k, 3) ndarray of float, units of d_eq
        points : (m, 2) ndarray of float, optional
            Where to evaluate (default :attr:`boundary`).

        Returns
        -------
        gap : (m,) ndarray of float, units of d_eq
            ``min_i (|p - c_i| - r_i)``: the exact distance to the union outside it,
            negative inside (there, the depth in the deepest disc).
        nearest : (m,) ndarray of int
            The disc that attains the minimum.
        """
        p = self.boundary if points is None else points
        d = np.hypot(p[:, None, 0] - xyr[None, :, 0], p[:, None, 1] - xyr[None, :, 1]) - xyr[None, :, 2]
        nearest = np.argmin(d, axis=1)
        return d[np.arange(len(p)), nearest], nearest

    def error(self, xyr: np.ndarray) -> tuple[ShapeError, np.ndarray]:
        """The errors of the union of discs ``xyr`` (k, 3), and which discs shape its outline.

        Returns
        -------
        ShapeError
        on_outline : (k,) ndarray of bool
            Discs with an arc on the union's outer outline (see
            :func:`gsmtools.clumps.discs.outer_outline`).
        """
        union, on_outline = outer_outline(xyr, self.spacing)
        to_contour, _ = self._tree.query(union)
        to_union, _ = cKDTree(union).query(self.boundary)
        error = ShapeError(ei_error=abs(self._elongation(union) - self.ei),
                           hausdorff=float(max(to_contour.max(), to_union.max())),
                           area_iou=float(self.raster.polygon_iou(union)))
        return error, on_outline
