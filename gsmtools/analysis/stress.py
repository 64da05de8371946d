"""Macro quantities: stress from contacts (Eq. 13), p, q, friction angle, strains, dilatancy.

Stress is compression positive, Pa (force per metre of thickness over area, m^2 per metre).

Eq. 13 is summed over the body-level contacts (branch vector centre to centre) **and**
over the disc-wall contacts, whose branch vector runs from the contact point to the body's
centre, with V the current area inside the walls. With these boundary terms the sum is the
Love-Weber average stress of the material inside the walls: for bodies in equilibrium it
equals the stress the walls report, so the two agree on quasi-static frames and differ by
the bodies' inertia otherwise. (Particle contacts alone would leave out a layer about half
a body thick along every wall, about 2 r / W of the stress: 19 % in a 0.04 m wide box of
7.5 mm bodies.)
"""

from __future__ import annotations

import numpy as np

from gsmtools.analysis.contacts import Bodies, BodyContacts, WallContacts


def box_area(walls: np.ndarray) -> float:
    """Area inside the walls (xlo, xhi, ylo, yhi), m^2 per metre of thickness."""
    xlo, xhi, ylo, yhi = np.asarray(walls, dtype=np.float64)
    return float((xhi - xlo) * (yhi - ylo))


def contact_stress(bodies: Bodies, contacts: BodyContacts, walls: WallContacts, box: np.ndarray) -> np.ndarray:
    """Eq. 13: sigma_ij = (1/V) sum_c f_i d_j, (2, 2) ndarray, Pa (not symmetrised).

    Parameters
    ----------
    bodies, contacts, walls
        A frame's bodies, body-level contacts and disc-wall contacts.
    box : (4,) array of float
        Wall positions xlo, xhi, ylo, yhi, m; V is the area between them.
    """
    inner = contacts.force.T @ contacts.branch
    wall_branch = bodies.xy[walls.body] - walls.point
    boundary = walls.force.T @ wall_branch
    return (inner + boundary) / box_area(box)


def wall_stress_tensor(wall_stress: np.ndarray) -> np.ndarray:
    """(2, 2) diagonal stress the walls report, Pa: mean of each pair of opposite walls.

    ``wall_stress`` (4,) Pa for xlo, xhi, ylo, yhi (the run file's ``history/wall_stress``).
    """
    s = np.asarray(wall_stress, dtype=np.float64)
    return np.diag([0.5 * (s[0] + s[1]), 0.5 * (s[2] + s[3])])


def principal_stresses(sigma: np.ndarray) -> tuple[float, float]:
    """sigma_1 >= sigma_2, Pa: eigenvalues of the symmetric part of a (2, 2) stress."""
    sym = 0.5 * (sigma + sigma.T)
    low, high = np.linalg.eigvalsh(sym)
    return float(high), float(low)


def p_q(sigma: np.ndarray) -> tuple[float, float]:
    """Mean and deviatoric stress (Eqs. 14-15), Pa: (s1 + s2) / 2 and (s1 - s2) / 2."""
    s1, s2 = principal_stresses(sigma)
    return 0.5 * (s1 + s2), 0.5 * (s1 - s2)


def friction_angle_deg(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Mobilised friction angle (Eq. 16), degrees: arcsin(q / p)."""
    return np.degrees(np.arcsin(np.clip(np.asarray(q) / np.asarray(p), -1.0, 1.0)))


def strains_from_walls(walls: np.ndarray, reference: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Axial and volumetric strain (Eqs. 17-18) of wall positions, dimensionless.

    Parameters
    ----------
    walls : (T, 4) ndarray of float
        xlo, xhi, ylo, yhi, m.
    reference : (4,) array of float, optional
        Walls at which both strains are zero (default: the first row).

    Returns
    -------
    axial, volumetric : (T,) ndarray
        (h0 - h) / h0 and (v0 - v) / v0 with v the area inside the walls; compression positive.
    """
    walls = np.atleast_2d(np.asarray(walls, dtype=np.float64))
    ref = walls[0] if reference is None else np.asarray(reference, dtype=np.float64)
    h, h0 = walls[:, 3] - walls[:, 2], ref[3] - ref[2]
    v, v0 = (walls[:, 1] - walls[:, 0]) * h, (ref[1] - ref[0]) * h0
    return (h0 - h) / h0, (v0 - v) / v0


def dilatancy_angle_deg(axial: np.ndarray, volumetric: np.ndarray, window: float) -> np.ndarray:
    """Dilatancy angle (Eq. 19), degrees, from the local slope of volumetric against axial strain.

    The slope d(eps_v)/d(eps_1) at each point is the least-squares line through the points
    within ``window`` / 2 of it in axial strain (the servo's jitter makes a two-point
    difference meaningless); sin(psi) = -s / (2 - s), positive when the sample dilates.
    Points closer than ``window`` / 2 to either end of the series, where the window would
    be one-sided, are NaN; so are points where |sin psi| would exceed 1 (slope above 2: the
    lateral walls closing faster than the axial ones, as in the servo's first transient).

    Parameters
    ----------
    axial, volumetric : (T,) ndarray of float, axial strain increasing
    window : float
        Width of the fitting window in axial strain, dimensionless.
    """
    x, y = np.asarray(axial, dtype=np.float64), np.asarray(volumetric, dtype=np.float64)
    if np.any(np.diff(x) < 0):
        raise ValueError("axial strain must not decrease along the series")
    lo = np.searchsorted(x, x - 0.5 * window, side="left")
    hi = np.searchsorted(x, x + 0.5 * window, side="right")
    c = [np.concatenate([[0.0], np.cumsum(a)]) for a in (np.ones_like(x), x, y, x * x, x * y)]
    n, sx, sy, sxx, sxy = (s[hi] - s[lo] for s in c)
    denominator = n * sxx - sx * sx
    inside = (x - 0.5 * window >= x[0] - 1e-12) & (x + 0.5 * window <= x[-1] + 1e-12)
    good = inside & (n >= 3) & (denominator > 1e-12 * n * sxx)
    slope = np.full(len(x), np.nan)
    slope[good] = (n * sxy - sx * sy)[good] / denominator[good]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = -slope / (2.0 - slope)
    return np.degrees(np.arcsin(np.where(np.abs(ratio) <= 1.0, ratio, np.nan)))


def residual_mask(axial: np.ndarray, window: float) -> np.ndarray:
    """(F,) bool: the last ``window`` fraction of the axial-strain range (the critical state)."""
    axial = np.asarray(axial, dtype=np.float64)
    start = axial[0] + (1.0 - window) * (axial[-1] - axial[0])
    return axial >= start - 1e-12 * max(1.0, abs(axial[-1]))


def peak_and_residual(axial: np.ndarray, values: np.ndarray, window: float) -> tuple[float, float]:
    """Peak (maximum) and residual (mean over :func:`residual_mask`) of a series."""
    values = np.asarray(values, dtype=np.float64)
    return float(np.nanmax(values)), float(np.nanmean(values[residual_mask(axial, window)]))


def binned_peak(axial: np.ndarray, values: np.ndarray, width: float) -> tuple[float, float]:
    """Peak of a densely sampled series after averaging it over bins of ``width`` in axial strain.

    Returns the largest bin mean and the bin's centre (axial strain). The wall history is
    sampled every servo interval (2e-4 of strain or less); averaging over 1e-3 takes out
    the servo's interval-to-interval jitter while keeping the peak to 0.1 % of strain.
    NaN values are left out; (NaN, NaN) when none is left.
    """
    axial, values = np.asarray(axial, dtype=np.float64), np.asarray(values, dtype=np.float64)
    keep = np.isfinite(values) & np.isfinite(axial)
    if not keep.any():
        return float("nan"), float("nan")
    bins = np.floor(axial[keep] / width).astype(np.int64)
    bins -= bins.min()
    counts = np.bincount(bins)
    means = np.bincount(bins, values[keep]) / np.maximum(counts, 1)
    means[counts == 0] = -np.inf
    best = int(np.argmax(means))
    return float(means[best]), float((best + np.floor(axial[keep].min() / width) + 0.5) * width)
