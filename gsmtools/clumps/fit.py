"""A contour as the fewest overlapping discs whose union meets shape tolerances.

The tolerances are on elongation, corners (the Hausdorff distance of the outlines) and
area IoU (:mod:`gsmtools.clumps.shape_error`). Everything works in the contour's
normalised frame (centroid at the origin, ``d_eq = 1``), so a template scales to any size.

Algorithm of :func:`fit_clump` (greedy, then refine; deterministic)
--------------------------------------------------------------------
1. **One disc.** The disc of equal area (radius 0.5) at the centroid is scored first. If
   it meets every tolerance, the contour is round within them and the body is that disc
   (a lone disc in the DEM, with exactly the polygon's mass). No other single disc is
   ever returned: a body of one disc must sit on the body's centre of mass.
2. **Seed on the medial axis.** Candidate discs are the inscribed discs centred on the
   ridges of the polygon's distance transform (its medial axis, on a raster of ``pixels``
   across the polygon), radius their distance to the boundary, >= ``min_radius``. The
   largest starts the body.
3. **Add where the union is farthest from the contour.** At the contour point ``p``
   with the largest gap to the union, the disc added is the *largest* candidate that
   comes within ``min(h, gap) / 2`` of ``p`` (``h`` the distance tolerance) and overlaps
   the body by ``min_radius``: a corner gets the largest disc that reaches into it far
   enough, a lobe one that fills it.
4. **Refine.** All discs move and resize together to put the union's outline on the
   contour: Levenberg-Marquardt least squares of the signed distance
   ``min_i(|p - c_i| - r_i)`` from contour points ``p`` (every ``fit_spacing``, and every
   point farther than ``h / 2`` from the union, such as a tip between them) to the
   union, radii kept >= ``min_radius``. Two more kinds of residual bound the fit: each
   disc may bulge out of the polygon by at most ``BULGE h`` (``r - D(c)``, with ``D`` the
   polygon's signed distance at the centre; without it a large disc far outside matches a
   straight side with its arc), and the discs of a spanning tree of the body keep
   overlapping (the body stays in one piece). After each disc added a quick refinement
   (``QUICK_ITERATIONS``) runs; the full one only when the gaps are within
   ``QUICK_MARGIN h``, since otherwise another disc is needed in any case.
5. **Score** (:meth:`ShapeTarget.error`) whenever the largest gap after step 4 is within
   ``h`` (a necessary condition), dropping discs with no arc on the outer outline (they
   change nothing a neighbour can touch). Steps 3-5 repeat until every tolerance is met
   or ``max_discs`` discs are placed.
6. **Prune.** A converged body then loses discs one at a time, the one nearest to the
   fewest contour points first, each removal refined and scored and kept only if every
   tolerance still holds (at most ``prune_tries`` failed removals; a body keeps >= 2 discs).
7. **Out of reach.** If ``max_discs`` discs do not meet the tolerances, the best body
   scored (smallest worst error as a multiple of its tolerance) is returned with
   ``converged`` False; the caller warns (:func:`gsmtools.clumps.templates.build_templates`).

Placement beats the inscribed-disc greedy of :func:`gsmtools.clumps.discs.fit_discs`
because discs are not confined inside the polygon: a straight side is followed by
slightly larger discs whose cusps dip as far inside as their arcs bulge outside, which
takes fewer discs for the same error (``bench/results/clump_fidelity.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gsmtools.clumps.discs import pixel_distance
from gsmtools.clumps.shape_error import ShapeError, ShapeTarget, ShapeTolerance
from gsmtools.shapes.indexes import ShapeIndexSettings

#: Levenberg-Marquardt iterations of one refinement, and its relative-improvement stop.
REFINE_ITERATIONS, REFINE_RTOL = 12, 1e-3
#: Iterations of the quick refinement after each disc added; the full one follows when its
#: largest gap is within ``QUICK_MARGIN`` times the distance tolerance.
QUICK_ITERATIONS, QUICK_MARGIN = 5, 1.5
#: How far a disc may reach out of the polygon, as a fraction of the distance tolerance,
#: and the weight of that bound against the contour residuals.
BULGE, BULGE_WEIGHT = 0.5, 3.0
#: Weight of the links that keep the body in one piece (see :func:`_spanning_pairs`).
LINK_WEIGHT = 30.0


@dataclass(frozen=True)
class ClumpFit:
    """Discs representing one contour, in its normalised frame (d_eq = 1, centroid at 0).

    Attributes
    ----------
    xyr : (k, 3) ndarray of float, units of d_eq
        Disc centres ``x, y`` and radii ``r``; read-only.
    error : ShapeError
        Errors of the union against the contour.
    converged : bool
        Whether ``error`` meets the tolerance asked for.
    polar_moment : float, dimensionless
        Polar second moment of area of the true polygon about its centroid, ``J / d_eq^4``.
    """

    xyr: np.ndarray
    error: ShapeError
    converged: bool
    polar_moment: float

    @property
    def n_discs(self) -> int:
        return len(self.xyr)


def fit_clump(
    contour: np.ndarray,
    tolerance: ShapeTolerance,
    max_discs: int,
    settings: ShapeIndexSettings = ShapeIndexSettings(),
    min_radius: float = 0.025,
    pixels: int = 128,
    fit_spacing: float = 0.015,
    prune_tries: int = 2,
) -> ClumpFit:
    """Fit the fewest discs whose union meets ``tolerance`` (algorithm in the module docstring).

    Parameters
    ----------
    contour : (n, 2) array_like of float, any length unit
        Closed simple polygon, first point not repeated.
    tolerance : ShapeTolerance
    max_discs : int
        Most discs of the body, >= 1.
    settings : ShapeIndexSettings
        How EI is measured; the library's, so that EI compares with its records.
    min_radius : float, default 0.025
        Smallest disc radius, units of d_eq: smaller discs add contacts and neighbour-list
        work in the DEM for little shape.
    pixels : int, default 128
        Raster resolution for the seeds and the IoU, pixels across the contour's extent
        (the IoU then counts about 1e4 pixel centres; it moves by < 0.005 at 256).
    fit_spacing : float, default 0.015
        Spacing of the contour points the refinement fits, units of d_eq.
    prune_tries : int, default 2
        Failed removals after which pruning stops.

    Returns
    -------
    ClumpFit

    Raises
    ------
    ValueError
        For an invalid polygon or parameter.
    """
    if max_discs < 1:
        raise ValueError(f"max_discs must be >= 1, got {max_discs}")
    if not 0.0 <= min_radius < 0.5:
        raise ValueError(f"min_radius must be in [0, 0.5), got {min_radius}")
    target = ShapeTarget(contour, settings, pixels=pixels, reach=2.0 * tolerance.max_hausdorff)
    one = np.array([[0.0, 0.0, 0.5]])
    one_error, _ = target.error(one)
    if one_error.within(tolerance) or max_discs == 1:
        return _result(one, one_error, tolerance, target)
    return _Fitter(target, tolerance, max_discs, min_radius, fit_spacing, prune_tries).run()


def _result(xyr: np.ndarray, error: ShapeError, tolerance: ShapeTolerance, target: ShapeTarget) -> ClumpFit:
    xyr = np.array(xyr, dtype=np.float64)
    xyr.setflags(write=False)
    return ClumpFit(xyr=xyr, error=error, converged=error.within(tolerance), polar_moment=target.polar_moment)


class _Fitter:
    """Steps 2-7 of the module docstring for one contour."""

    def __init__(self, target: ShapeTarget, tolerance: ShapeTolerance, max_discs: int, min_radius: float,
                 fit_spacing: float, prune_tries: int) -> None:
        self.target, self.tol, self.max_discs = target, tolerance, max_discs
        self.min_radius, self.prune_tries = min_radius, prune_tries
        stride = max(1, round(fit_spacing / target.spacing))
        self.points = target.boundary[::stride]
        raster = target.raster
        radius = (pixel_distance(raster.inside) - 0.5) * raster.step  # inscribed: less half a pixel
        self.sdf = np.where(raster.inside, radius, -(pixel_distance(~raster.inside) - 0.5) * raster.step)
        gy, gx = np.gradient(self.sdf, raster.step)
        self.sdf_grad = np.stack([gx, gy], axis=-1)
        keep = raster.inside & _ridge(radius) & (radius >= min_radius)
        if not keep.any():  # thinner than 2 min_radius everywhere: take what there is
            keep = raster.inside & (radius > 0)
        rows, cols = np.nonzero(keep)
        self.seed_xy = raster.origin + np.column_stack([cols, rows]) * raster.step
        self.seed_r = radius[rows, cols]
        self.best: tuple[float, np.ndarray, ShapeError] | None = None

    def run(self) -> ClumpFit:
        top = int(np.argmax(self.seed_r))
        xyr = np.array([[*self.seed_xy[top], self.seed_r[top]]])
        rounds = 2 * self.max_discs  # a disc added may end up off the outline and be dropped
        for k in range(rounds):
            xyr = self._refine(self._add(xyr), QUICK_ITERATIONS)
            last = len(xyr) >= self.max_discs or k == rounds - 1
            if self.target.gaps(xyr)[0].max() > QUICK_MARGIN * self.tol.max_hausdorff and not last:
                continue  # a disc more is needed in any case
            xyr, error = self._score(self._refine(xyr), final=last)
            if error is not None and error.within(self.tol):
                self._prune(xyr)
                break
            if last:
                break
        _, xyr, error = self.best
        return _result(xyr, error, self.tol, self.target)

    def _add(self, xyr: np.ndarray) -> np.ndarray:
        """Step 3: a disc at the contour point farthest from the union."""
        gap, _ = self.target.gaps(xyr)
        worst = int(np.argmax(gap))
        p = self.target.boundary[worst]
        reach = np.hypot(*(self.seed_xy - p).T) - self.seed_r
        close = reach <= 0.5 * min(self.tol.max_hausdorff, max(gap[worst], 0.0))
        # ... and overlaps the union by min_radius at least: a body in one piece
        apart = np.hypot(self.seed_xy[:, None, 0] - xyr[None, :, 0], self.seed_xy[:, None, 1] - xyr[None, :, 1])
        joined = (apart - xyr[None, :, 2] - self.seed_r[:, None] <= -self.min_radius).any(axis=1)
        if (close & joined).any():
            close &= joined
        else:
            reach = np.where(joined, reach, np.inf) if joined.any() else reach
        pick = int(np.argmax(np.where(close, self.seed_r, -np.inf))) if close.any() else int(np.argmin(reach))
        return np.vstack([xyr, [*self.seed_xy[pick], self.seed_r[pick]]])

    def _refine(self, xyr: np.ndarray, iterations: int = REFINE_ITERATIONS) -> np.ndarray:
        """Step 4: Levenberg-Marquardt on the signed distance of the contour points.

        One more residual per disc keeps it from bulging out of the polygon by more than
        ``BULGE`` of the distance tolerance: ``r - D(c) <= BULGE h`` with ``D`` the
        polygon's signed distance at the centre (a disc reaches at most ``r - D`` outside).
        Without it a large disc far outside can match a straight side with its arc.
        """
        gap, _ = self.target.gaps(xyr)
        far = self.target.boundary[gap > 0.5 * self.tol.max_hausdorff]  # peaks between the points, such as a tip
        p, k = np.vstack([self.points, far]), len(xyr)
        m, rows, disc = len(p), np.arange(len(p)), np.arange(k)
        bulge = BULGE * self.tol.max_hausdorff
        ei, ej = _spanning_pairs(xyr)
        links = m + k + np.arange(len(ei))

        px, py = p[:, :1], p[:, 1:]

        def residual(t: np.ndarray) -> tuple[np.ndarray, tuple]:
            dx, dy = t[:, 0] - px, t[:, 1] - py
            dist = np.hypot(dx, dy)
            near = np.argmin(dist - t[:, 2], axis=1)
            depth, grad = self._signed_distance(t[:, :2])
            sep = t[ei, :2] - t[ej, :2]
            length = np.maximum(np.hypot(sep[:, 0], sep[:, 1]), 1e-12)
            res = np.concatenate([dist[rows, near] - t[near, 2],
                                  BULGE_WEIGHT * np.maximum(t[:, 2] - depth - bulge, 0.0),
                                  LINK_WEIGHT * np.maximum(length - t[ei, 2] - t[ej, 2] + self.min_radius, 0.0)])
            return res, (near, dx[rows, near], dy[rows, near], dist[rows, near], res[m:m + k] > 0, grad,
                         (res[m + k:] > 0)[:, None] * sep / length[:, None])

        def jacobian(aux: tuple) -> np.ndarray:
            near, dx, dy, dist, active, grad, unit = aux
            jac = np.zeros((m + k + len(ei), 3 * k))
            inv = 1.0 / np.maximum(dist, 1e-12)
            jac[rows, 3 * near] = dx * inv
            jac[rows, 3 * near + 1] = dy * inv
            jac[rows, 3 * near + 2] = -1.0
            w = BULGE_WEIGHT * active
            jac[m + disc, 3 * disc] = -w * grad[:, 0]
            jac[m + disc, 3 * disc + 1] = -w * grad[:, 1]
            jac[m + disc, 3 * disc + 2] = w
            on = LINK_WEIGHT * (unit != 0).any(axis=1)
            for sign, idx in ((1.0, ei), (-1.0, ej)):
                jac[links, 3 * idx] = sign * LINK_WEIGHT * unit[:, 0]
                jac[links, 3 * idx + 1] = sign * LINK_WEIGHT * unit[:, 1]
                jac[links, 3 * idx + 2] = -on
            return jac

        theta = xyr.copy()
        res, aux = residual(theta)
        cost, lam = float(res @ res), 1e-3
        jac = jacobian(aux)
        diagonal = np.arange(3 * k)
        for _ in range(iterations):
            a, g = jac.T @ jac, jac.T @ res
            a[diagonal, diagonal] += lam * (a[diagonal, diagonal] + 1e-9)
            step = np.linalg.solve(a, -g)
            trial = theta + step.reshape(k, 3)
            trial[:, 2] = np.maximum(trial[:, 2], self.min_radius)
            res_t, aux_t = residual(trial)
            cost_t = float(res_t @ res_t)
            if cost_t < cost:
                done = cost - cost_t < REFINE_RTOL * cost
                theta, res, cost, lam = trial, res_t, cost_t, lam * 0.3
                jac = jacobian(aux_t)
                if done:
                    break
            else:
                lam *= 10.0
                if lam > 1e8:
                    break
        return theta

    def _signed_distance(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance to the polygon (> 0 inside) at points ``xy`` (k, 2), and its gradient (k, 2).

        Read at the nearest pixel of the raster (off the raster: at its edge, where the
        gradient still points back to the polygon).
        """
        raster = self.target.raster
        col, row = np.rint((xy - raster.origin) / raster.step).astype(np.int64).T
        nrow, ncol = self.sdf.shape
        row, col = np.minimum(np.maximum(row, 0), nrow - 1), np.minimum(np.maximum(col, 0), ncol - 1)
        return self.sdf[row, col], self.sdf_grad[row, col]

    def _score(self, xyr: np.ndarray, final: bool) -> tuple[np.ndarray, ShapeError | None]:
        """Step 5: the errors, when the gaps allow the tolerance (or ``final``); keeps the best."""
        gap, _ = self.target.gaps(xyr)
        if gap.max() > self.tol.max_hausdorff and not final:
            return xyr, None
        error, on_outline = self.target.error(xyr)
        if not on_outline.all() and on_outline.sum() >= 2:
            xyr = xyr[on_outline]
        excess = error.excess(self.tol)
        if self.best is None or excess < self.best[0] - 1e-12 or (
                excess <= 1.0 and len(xyr) < len(self.best[1])):
            self.best = (excess, xyr, error)
        return xyr, error

    def _prune(self, xyr: np.ndarray) -> None:
        """Step 6: drop discs while every tolerance holds (the smallest body met is kept as the best)."""
        failed = 0
        tried: set[tuple[float, float, float]] = set()
        while len(xyr) > 2 and failed < self.prune_tries:
            _, near = self.target.gaps(xyr, self.points)
            load = np.bincount(near, minlength=len(xyr))
            order = [i for i in np.argsort(load, kind="stable") if tuple(xyr[i]) not in tried]
            if not order:
                break
            drop = order[0]
            tried.add(tuple(xyr[drop]))
            trial = self._refine(np.delete(xyr, drop, axis=0))
            trial, error = self._score(trial, final=False)
            if error is not None and error.within(self.tol):
                xyr, tried = trial, set()
            else:
                failed += 1


def _spanning_pairs(xyr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs ``(i, j)`` of a minimum spanning tree of the discs, by pair separation.

    The separation of two discs is ``|c_i - c_j| - r_i - r_j`` (negative: they overlap).
    When the union is in one piece every pair of this tree overlaps (a minimum spanning
    tree has the smallest possible largest edge), so keeping each pair overlapping by
    ``min_radius`` in the refinement keeps the body in one piece. Prim's algorithm; k <= a few dozen.
    """
    k = len(xyr)
    sep = np.hypot(xyr[:, None, 0] - xyr[None, :, 0], xyr[:, None, 1] - xyr[None, :, 1])
    sep -= xyr[:, None, 2] + xyr[None, :, 2]
    best, parent = sep[0].copy(), np.zeros(k, dtype=np.int64)
    free = np.ones(k, dtype=bool)
    free[0] = False
    ei, ej = [], []
    for _ in range(k - 1):
        j = int(np.argmin(np.where(free, best, np.inf)))
        ei.append(j)
        ej.append(int(parent[j]))
        free[j] = False
        closer = free & (sep[j] < best)
        best[closer], parent[closer] = sep[j][closer], j
    return np.array(ei, dtype=np.int64), np.array(ej, dtype=np.int64)


def _ridge(dist: np.ndarray) -> np.ndarray:
    """Pixels on the ridges of a distance transform: the medial axis, a pixel or two wide.

    A pixel is on a ridge when neither neighbour along one of the four lines through it
    (horizontal, vertical, two diagonals) is farther from the boundary.
    """
    d = np.pad(dist, 1, constant_values=-np.inf)
    centre = d[1:-1, 1:-1]
    ridge = np.zeros(dist.shape, dtype=bool)
    for (r0, c0), (r1, c1) in (((1, 0), (1, 2)), ((0, 1), (2, 1)), ((0, 0), (2, 2)), ((0, 2), (2, 0))):
        a = d[r0:r0 + dist.shape[0], c0:c0 + dist.shape[1]]
        b = d[r1:r1 + dist.shape[0], c1:c1 + dist.shape[1]]
        ridge |= (centre >= a) & (centre >= b)
    return ridge
