"""Analysis of one frame and of a whole shearing run.

:func:`analyse_frame` gives every per-frame quantity as a flat dict of floats (the names and
units are in :data:`FRAME_UNITS`); :func:`analyse_run` runs it over all frames of a run
file, adds the wall-history series (strains, dilatancy, wall stresses) and the summary
figures of the sample (peak and residual values; the critical state is the last
``residual_window`` fraction of the axial-strain range, over which means are taken).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from gsmtools.analysis.anisotropy import SOURCES, major_direction, network_anisotropy, weighted_half_sum
from gsmtools.analysis.contacts import TYPES, Bodies, BodyContacts, WallContacts, merge_contacts, rattlers
from gsmtools.analysis.frames import Frame, RunFileError, read_run
from gsmtools.analysis.micro import coordination, force_statistics
from gsmtools.analysis.quasistatic import quasi_static_evidence
from gsmtools.analysis.stress import (
    binned_peak,
    contact_stress,
    dilatancy_angle_deg,
    friction_angle_deg,
    p_q,
    peak_and_residual,
    principal_stresses,
    residual_mask,
    strains_from_walls,
    wall_stress_tensor,
)

PEAK_RESOLUTION = 0.001
"""Axial strain over which the wall-history friction angle is averaged before its peak is taken."""


@dataclass(frozen=True)
class AnalysisSettings:
    """The ``analysis`` section of the config.

    residual_window : last fraction of the axial-strain range that is the critical state, (0, 1]
    sliding_threshold : Eq. 22's threshold on |f_t| / (mu f_n), (0, 1]
    dilatancy_window : width in axial strain of the line fitted for d eps_v / d eps_1 (Eq. 19), > 0
    """

    residual_window: float = 0.2
    sliding_threshold: float = 0.9999
    dilatancy_window: float = 0.01

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"analysis.{name} must be a positive number, got {value!r}")
        if self.residual_window > 1 or self.sliding_threshold > 1:
            raise ValueError("analysis.residual_window and analysis.sliding_threshold must not exceed 1")


def _units() -> dict[str, str]:
    units = {"axial_strain": "1", "volumetric_strain": "1", "time": "s", "area": "m^2",
             "sigma_xx": "Pa", "sigma_yy": "Pa", "sigma_xy": "Pa", "sigma_1": "Pa", "sigma_2": "Pa", "p": "Pa",
             "q": "Pa", "q_over_p": "1", "friction_angle": "deg", "wall_sigma_xx": "Pa", "wall_sigma_yy": "Pa",
             "stress_difference_xx": "1", "stress_difference_yy": "1", "unbalanced_force_ratio": "1",
             "n_coarse": "1", "n_sand": "1", "n_rattlers": "1", "fn_mean": "N/m", "n_contacts": "1", "S_CP": "%",
             "strong_fraction": "1", "eq28_half_sum": "1", "eq27_weighted_half_sum": "1", "eq28_residual": "1",
             "eq28_relative_residual": "1", "f0": "N/m", "d0": "m", "dilatancy_angle": "deg", "n_tensile": "1",
             "theta_sigma": "deg", "eq28_directional_half_sum": "1", "eq28_directional_residual": "1"}
    for s in ("c", "n", "t"):
        units.update({f"theta_{s}": "deg", f"dtheta_{s}": "deg"})
    for suffix in ("", "_nr"):
        units[f"Z{suffix}"] = "1"
        for t in TYPES:
            units.update({f"Z_{t}{suffix}": "1", f"Z_{t}_strong{suffix}": "1", f"Z_{t}_weak{suffix}": "1"})
    for t in TYPES:
        units.update({f"fn_{t}": "N/m", f"n_{t}": "1", f"S_CP_{t}": "%"})
    for subset in ("", *(f"_{t}" for t in TYPES)):
        units.update({f"a_{s}{subset}": "1" for s in SOURCES})
    return units


FRAME_UNITS = _units()
"""Unit of every series the analysis writes ("1" = dimensionless; stress compression positive)."""


def wall_stress_of_frame(walls: WallContacts, box: np.ndarray) -> np.ndarray:
    """(4,) stress on each wall (xlo, xhi, ylo, yhi), Pa, from the frame's disc-wall forces.

    The force each wall pushes into the sample over the wall's current length: what the
    run file's ``history/wall_stress`` records at the same instant.
    """
    xlo, xhi, ylo, yhi = box
    inward = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    push = np.einsum("wi,wi->w", walls.force, inward[walls.wall])
    total = np.bincount(walls.wall, weights=push, minlength=4)
    return total / np.array([yhi - ylo, yhi - ylo, xhi - xlo, xhi - xlo])


def unbalanced_force_ratio(bodies: Bodies, contacts: BodyContacts, walls: WallContacts) -> float:
    """Mean |net contact force| over the bodies that touch anything, over the mean contact force magnitude.

    Body-level: the net force of a body sums its body contacts and its wall contacts; the
    mean contact force is over the same contacts (body contacts and disc-wall contacts).
    The one definition of the ratio: packing's equilibrium criterion uses it too.
    """
    n = len(bodies.id)
    net = np.zeros((n, 2))
    for k in range(2):
        net[:, k] = (np.bincount(contacts.i1, contacts.force[:, k], n)
                     - np.bincount(contacts.i2, contacts.force[:, k], n)
                     + np.bincount(walls.body, walls.force[:, k], n))
    touching = np.zeros(n, dtype=bool)
    touching[contacts.i1] = touching[contacts.i2] = True
    touching[walls.body] = True
    magnitude = np.concatenate([np.hypot(*contacts.force.T), np.hypot(*walls.force.T)])
    if not touching.any() or magnitude.mean() == 0:
        return float("nan")
    return float(np.hypot(*net[touching].T).mean() / magnitude.mean())


def _wrap(angle_deg: float) -> float:
    """An angle between two axes, degrees in (-90, 90]."""
    return float(-((90.0 - angle_deg) % 180.0) + 90.0) if np.isfinite(angle_deg) else float("nan")


def frame_balance(frame: Frame, mu: float, sliding_threshold: float = 0.9999) -> dict[str, float]:
    """The equilibrium figures of one frame: contact and wall stress, their gap, the unbalanced-force ratio.

    Keys ``sigma_xx``, ``sigma_yy``, ``sigma_xy`` (Eq. 13, every contact, Pa), ``wall_sigma_xx``,
    ``wall_sigma_yy`` (Pa), ``stress_difference_xx``, ``stress_difference_yy`` (contact / wall
    - 1) and ``unbalanced_force_ratio``; what :mod:`gsmtools.analysis.quasistatic` judges.
    """
    bodies = Bodies.from_table(frame.bodies)
    contacts = merge_contacts(bodies, frame.contacts, mu, sliding_threshold)
    walls = WallContacts.from_table(frame.wall_contacts, bodies)
    return _balance(bodies, contacts, walls, frame.walls)[0]


def _balance(bodies: Bodies, contacts: BodyContacts, walls: WallContacts, box: np.ndarray) -> tuple[dict, np.ndarray]:
    sigma = contact_stress(bodies, contacts, walls, box)
    sym = 0.5 * (sigma + sigma.T)
    wall = wall_stress_tensor(wall_stress_of_frame(walls, box))
    out = {"sigma_xx": sym[0, 0], "sigma_yy": sym[1, 1], "sigma_xy": sym[0, 1],
           "wall_sigma_xx": wall[0, 0], "wall_sigma_yy": wall[1, 1],
           "stress_difference_xx": sym[0, 0] / wall[0, 0] - 1.0, "stress_difference_yy": sym[1, 1] / wall[1, 1] - 1.0,
           "unbalanced_force_ratio": unbalanced_force_ratio(bodies, contacts, walls)}
    return {k: float(v) for k, v in out.items()}, sym


def analyse_frame(frame: Frame, mu: float, sliding_threshold: float) -> dict[str, float]:
    """Every per-frame quantity of :data:`FRAME_UNITS` (except the strains) for one frame.

    The stress (Eq. 13) and the unbalanced-force ratio take every contact. The micro
    quantities (coordination, strong and weak contacts, sliding, force statistics,
    anisotropy) take the bearing contacts only, f_n > 0: a contact whose merged normal force
    is zero or tensile (only a viscous dashpot in a fast separation makes one) transmits no
    compression and would bias the counts and the fits; their number is ``n_tensile``.
    """
    bodies = Bodies.from_table(frame.bodies)
    every = merge_contacts(bodies, frame.contacts, mu, sliding_threshold)
    walls = WallContacts.from_table(frame.wall_contacts, bodies)
    balance, sym = _balance(bodies, every, walls, frame.walls)
    bearing = every.fn > 0
    contacts = every.subset(bearing)
    p, q = p_q(sym)
    s1, s2 = principal_stresses(sym)
    out = {"time": frame.time, "area": float(np.prod(np.diff(frame.walls.reshape(2, 2), axis=1))), **balance,
           "sigma_1": s1, "sigma_2": s2, "p": p, "q": q, "q_over_p": q / p,
           "friction_angle": float(friction_angle_deg(p, q)), "n_coarse": float(bodies.n_coarse),
           "n_sand": float(bodies.n_sand), "n_tensile": float(np.count_nonzero(~bearing))}
    loose = rattlers(bodies, contacts, walls)
    out["n_rattlers"] = float(np.count_nonzero(loose))
    out.update(coordination(bodies, contacts))
    out.update(coordination(bodies, contacts, keep=~loose, suffix="_nr"))
    out.update(force_statistics(contacts))
    fits = network_anisotropy(contacts, sym - 0.5 * np.trace(sym) * np.eye(2))
    for subset, result in fits.items():
        tag = "" if subset == "all" else f"_{subset}"
        out.update({f"a_{s}{tag}": result.coefficients[s] for s in SOURCES})
    theta_sigma = major_direction(sym)
    out["theta_sigma"] = theta_sigma
    for s in ("c", "n", "t"):
        out[f"theta_{s}"] = fits["all"].directions[s]
        out[f"dtheta_{s}"] = _wrap(fits["all"].directions[s] - theta_sigma)
    out.update(f0=fits["all"].f0, d0=fits["all"].d0, eq28_half_sum=fits["all"].half_sum,
               eq27_weighted_half_sum=weighted_half_sum(contacts, fits),
               eq28_directional_half_sum=fits["all"].directional_half_sum(theta_sigma))
    out["eq28_residual"] = out["eq28_half_sum"] - out["q_over_p"]
    out["eq28_directional_residual"] = out["eq28_directional_half_sum"] - out["q_over_p"]
    out["eq28_relative_residual"] = out["eq28_residual"] / out["q_over_p"] if out["q_over_p"] > 0 else float("nan")
    return {k: float(v) for k, v in out.items()}


SUMMARY_MEANS = ("Z", "Z_nr", "Z_GG", "Z_GS", "Z_SS", "Z_GG_strong", "Z_GG_weak", "Z_SS_strong", "Z_SS_weak",
                 "fn_mean", "fn_GG", "fn_GS", "fn_SS", "a_c", "a_n", "a_t", "a_dn", "a_dt", "q_over_p",
                 "eq28_half_sum", "eq27_weighted_half_sum", "eq28_residual", "eq28_relative_residual",
                 "eq28_directional_half_sum", "eq28_directional_residual", "dtheta_c", "dtheta_n", "dtheta_t",
                 "n_tensile", "p")
"""Frame series whose mean over the critical state goes into the summary (suffix ``_cs``)."""


@dataclass(frozen=True, eq=False)
class RunAnalysis:
    """The analysis of one shearing run.

    Attributes
    ----------
    frames : dict of str to (F,) ndarray
        Per-frame series (:data:`FRAME_UNITS`), with ``axial_strain`` and ``volumetric_strain``
        from the frame's walls and ``dilatancy_angle`` interpolated from the wall history.
    history : dict of str to (T,) ndarray
        ``axial_strain``, ``volumetric_strain``, ``dilatancy_angle`` (deg), ``wall_sigma_xx``,
        ``wall_sigma_yy`` (Pa) and ``friction_angle`` (deg, from the wall stresses) at every
        servo interval, the first frame prepended.
    summary : dict of str to float
        phi_p (deg: the peak of the wall-stress friction angle averaged over bins of
        :data:`PEAK_RESOLUTION` of axial strain, what a laboratory reads from its platens,
        at ``phi_p_strain``; ``phi_p_frames`` is the peak over the frames' Eq. 13 stress,
        ``output_strain_interval`` apart), phi_c (deg, Eq. 13 stress, mean over the critical
        state), psi_max (deg), volumetric_strain_end, S_CP_peak, S_CP_residual (%), the
        critical-state means of :data:`SUMMARY_MEANS` (suffix ``_cs``), the largest stress
        difference over all frames (``max_stress_difference``) and at the first, packed frame
        (``packed_stress_difference``), and the quasi-static evidence of
        :func:`gsmtools.analysis.quasistatic.quasi_static_evidence` (prefix ``qs_``).
    run : dict
        ``params`` and ``summary`` of the run file (and ``pack_summary`` when given).
    """

    frames: dict[str, np.ndarray]
    history: dict[str, np.ndarray]
    summary: dict[str, float]
    run: dict[str, Any]


def analyse_run(shear_path: str | os.PathLike, settings: AnalysisSettings,
                pack_summary: dict[str, Any] | None = None) -> RunAnalysis:
    """Analyse every frame of a shearing run file and summarise the sample."""
    run = read_run(shear_path)
    mu = run.params.get("friction")
    if mu is None:
        raise RunFileError(f"{shear_path}: run parameters lack 'friction' (not a run file of gsmtools.dem?)")
    rows, walls = [], []
    for frame in run.frames():
        try:
            rows.append({"axial_strain": frame.axial_strain, **analyse_frame(frame, mu, settings.sliding_threshold)})
        except ValueError as exc:
            raise RunFileError(f"{shear_path}: frame {frame.index}: {exc}") from None
        walls.append(frame.walls)
    if len(rows) < 2:
        raise RunFileError(f"{shear_path}: {len(rows)} frame; the analysis needs the start and at least one more")
    frames = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    walls = np.asarray(walls)
    frames["axial_strain"], frames["volumetric_strain"] = strains_from_walls(walls)
    history = _history(run.history, walls[0], frames, settings)
    frames["dilatancy_angle"] = np.interp(frames["axial_strain"], history["axial_strain"], history["dilatancy_angle"])
    summary = _summary(frames, history, settings)
    evidence = quasi_static_evidence(frames["axial_strain"], frames["stress_difference_xx"],
                                     frames["stress_difference_yy"], frames["unbalanced_force_ratio"],
                                     run.history["axial_strain"], run.history["wall_stress"],
                                     run.params.get("inertial_number", float("nan")))
    summary.update({f"qs_{k}": v for k, v in evidence.items()})
    summary["qs_gap_median"] = max(evidence["gap_xx_median"], evidence["gap_yy_median"])
    summary["qs_walls_worst_1pct"] = max(evidence["axial_walls_worst_1pct"], evidence["lateral_walls_worst_1pct"])
    info = {"params": run.params, "summary": run.summary}
    if pack_summary is not None:
        info["pack_summary"] = pack_summary
    return RunAnalysis(frames, history, summary, info)


def _history(h: dict[str, np.ndarray], reference: np.ndarray, frames: dict[str, np.ndarray],
             settings: AnalysisSettings) -> dict[str, np.ndarray]:
    walls = np.vstack([reference, h["walls"]])
    axial, volumetric = strains_from_walls(walls, reference)
    order = np.argsort(axial, kind="stable")  # a servo step can shorten the sample by round-off only
    stress = np.vstack([[frames["wall_sigma_xx"][0], frames["wall_sigma_yy"][0]],
                        np.column_stack([h["wall_stress"][:, :2].mean(axis=1), h["wall_stress"][:, 2:].mean(axis=1)])])
    axial, volumetric, stress = axial[order], volumetric[order], stress[order]
    s1, s2 = stress.max(axis=1), stress.min(axis=1)
    return {"axial_strain": axial, "volumetric_strain": volumetric,
            "dilatancy_angle": dilatancy_angle_deg(axial, volumetric, settings.dilatancy_window),
            "wall_sigma_xx": stress[:, 0], "wall_sigma_yy": stress[:, 1],
            "friction_angle": friction_angle_deg(0.5 * (s1 + s2), 0.5 * (s1 - s2))}


def _summary(frames: dict[str, np.ndarray], history: dict[str, np.ndarray],
             settings: AnalysisSettings) -> dict[str, float]:
    axial = frames["axial_strain"]
    phi_p_frames, phi_c = peak_and_residual(axial, frames["friction_angle"], settings.residual_window)
    phi_p, phi_p_strain = binned_peak(history["axial_strain"], history["friction_angle"], PEAK_RESOLUTION)
    s_peak, s_res = peak_and_residual(axial, frames["S_CP"], settings.residual_window)
    critical = residual_mask(axial, settings.residual_window)
    difference = np.maximum(np.abs(frames["stress_difference_xx"]), np.abs(frames["stress_difference_yy"]))
    out = {"phi_p": phi_p, "phi_p_strain": phi_p_strain, "phi_p_frames": phi_p_frames, "phi_c": phi_c,
           "psi_max": float(np.nanmax(history["dilatancy_angle"])),
           "volumetric_strain_end": float(history["volumetric_strain"][-1]), "S_CP_peak": s_peak,
           "S_CP_residual": s_res, "final_axial_strain": float(axial[-1]),
           "critical_state_from": float(axial[critical][0]), "critical_state_frames": float(critical.sum()),
           "max_stress_difference": float(difference.max()), "packed_stress_difference": float(difference[0]),
           "packed_unbalanced_force_ratio": float(frames["unbalanced_force_ratio"][0])}
    for key in SUMMARY_MEANS:
        values = frames[key][critical]
        out[f"{key}_cs"] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
    return out
