"""The study's figures: analogues of paper Figs. 13-22, rose diagrams and force chains (PNG).

One style for the set (:data:`STYLE`): a panel per coarse material (the paper's BSM and
CSM), colour by sand content, axis labels with units. Curves against axial strain use the
frames of the analysis files; values against SC use their critical-state means. With
replicates (``study.replicates``) every curve is the mean over a sample's runs with its 95 %
confidence interval as a band, and every value against SC the mean with the interval as an
error bar (:mod:`gsmtools.analysis.replicates`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import h5py
import matplotlib
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from gsmtools.analysis.anisotropy import angular_histogram, fit
from gsmtools.analysis.contacts import TYPES, Bodies, merge_contacts
from gsmtools.analysis.frames import Frame, read_run
from gsmtools.analysis.replicates import SampleReplicates, group_replicates
from gsmtools.analysis.series import SampleSeries
from gsmtools.dem.state import read_state
from gsmtools.io.atomic import atomic_path
from gsmtools.report.names import STUDY_FIGURES  # noqa: F401  (re-exported: the stems study_figures draws)

STYLE = {"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 1.4, "lines.markersize": 4,
         "legend.fontsize": 8, "legend.frameon": False, "axes.spines.top": False, "axes.spines.right": False}
TYPE_COLOURS = {"GG": "#4c72b0", "GS": "#dd8452", "SS": "#55a868"}
DPI = 120

def _colour(sc: float, top: float) -> tuple:
    return matplotlib.colormaps["viridis"](0.85 * sc / top if top > 0 else 0.0)


def _save(fig: Figure, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")


def _by_material(groups: Sequence[SampleReplicates]) -> dict[str, list[SampleReplicates]]:
    out: dict[str, list[SampleReplicates]] = {}
    for g in sorted(groups, key=lambda g: (g.coarse, g.sand_content_percent)):
        out.setdefault(g.coarse, []).append(g)
    return out


def _label(g: SampleReplicates) -> str:
    runs = f", {g.n} runs" if g.n > 1 else ""
    return f"{g.sample} (SC {g.sand_content_percent:g} %{runs})"


def _band(ax, x: np.ndarray, mean: np.ndarray, half: np.ndarray, colour, style: str, label: str) -> None:
    """A mean curve and, where defined, its confidence band."""
    ax.plot(x, mean, style, color=colour, label=label)
    if np.isfinite(half).any():
        ax.fill_between(x, mean - half, mean + half, color=colour, alpha=0.2, linewidth=0)


def _curves(groups: Sequence[SampleReplicates], key: str, ylabel: str, title: str, scale: float = 1.0,
            source: str = "frames") -> Figure:
    """One panel per coarse material: ``key`` of every sample against axial strain (%)."""
    by_material = _by_material(groups)
    top = max(g.sand_content_percent for g in groups)
    fig = Figure(figsize=(4.2 * len(by_material), 3.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(by_material), sharey=True, squeeze=False)[0])
    for ax, (material, group) in zip(axes, by_material.items()):
        for g in group:
            x, mean, half = g.curve(key, source)
            _band(ax, 100 * x, scale * mean, scale * half, _colour(g.sand_content_percent, top),
                  "o-" if source == "frames" else "-", _label(g))
        ax.set(xlabel="axial strain $\\varepsilon_1$ (%)", title=f"{material}")
        ax.legend()
    axes[0].set_ylabel(ylabel)
    fig.suptitle(title)
    return fig


def _against_sc(groups: Sequence[SampleReplicates], keys: Sequence[tuple[str, str]], ylabel: str, title: str,
                scale: float = 1.0, per_material: bool = True) -> Figure:
    """Critical-state (or peak) values against sand content: a panel per material, a line per key;
    error bars: the 95 % confidence interval over the replicates."""
    by_material = _by_material(groups)
    panels = list(by_material.items()) if per_material else [("all", None)]
    fig = Figure(figsize=(4.2 * len(panels), 3.4), layout="constrained")
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]

    def draw(ax, group, key, style, colour, label):
        values = np.array([g.summary(key) for g in group]) * scale
        sc = [g.sand_content_percent for g in group]
        ax.errorbar(sc, values[:, 0], yerr=np.where(np.isfinite(values[:, 1]), values[:, 1], 0.0), fmt=style,
                    color=colour, label=label, capsize=3)

    for ax, (material, group) in zip(axes, panels):
        for k, (key, label) in enumerate(keys):
            if per_material:
                marker = "^--" if "strong" in label else "v:" if "weak" in label else "o-"
                draw(ax, group, key, marker, TYPE_COLOURS.get(label.split()[0], f"C{k}"), label)
            else:
                for j, (mat, g) in enumerate(by_material.items()):
                    draw(ax, g, key, "o-" if k == 0 else "s--", f"C{j}", f"{label}, {mat}")
        ax.set(xlabel="sand content SC (%)", title=material if per_material else "")
        ax.legend()
    axes[0].set_ylabel(ylabel)
    fig.suptitle(title)
    return fig


def _eq28(groups: Sequence[SampleReplicates]) -> Figure:
    n = len(groups)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = Figure(figsize=(3.4 * cols, 2.9 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, g in zip(axes, groups):
        for key, style, label in (("q_over_p", "k-", "q/p (Eq. 16)"),
                                  ("eq28_half_sum", "r--", "$(a_c+a_n+a_t+a_{dn}+a_{dt})/2$ (Eq. 28)"),
                                  ("eq28_directional_half_sum", "m-.", "the same with directions")):
            x, mean, half = g.curve(key)
            _band(ax, 100 * x, mean, half, style[0], style[1:], label)
        for key, label in (("a_c", "$a_c/2$"), ("a_n", "$a_n/2$"), ("a_t", "$a_t/2$")):
            x, mean, _ = g.curve(key)
            ax.plot(100 * x, 0.5 * mean, ":", label=label)
        ax.set(xlabel="axial strain $\\varepsilon_1$ (%)", ylabel="stress ratio (1)", title=g.sample)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3)
    fig.suptitle("Fig. 20: stress ratio against the sources of anisotropy")
    return fig


def _anisotropy_curves(groups: Sequence[SampleReplicates]) -> Figure:
    by_material = _by_material(groups)
    top = max(g.sand_content_percent for g in groups)
    fig = Figure(figsize=(11, 3.0 * len(by_material)), layout="constrained")
    axes = fig.subplots(len(by_material), 3, squeeze=False, sharex=True)
    for row, (material, group) in zip(axes, by_material.items()):
        for ax, key in zip(row, ("a_c", "a_n", "a_t")):
            for g in group:
                x, mean, half = g.curve(key)
                _band(ax, 100 * x, mean, half, _colour(g.sand_content_percent, top), "o-", g.sample)
            ax.set(ylabel=f"${key}$ (1)", title=f"{material}: ${key}$")
        row[0].legend()
    for ax in axes[-1]:
        ax.set_xlabel("axial strain $\\varepsilon_1$ (%)")
    fig.suptitle("Fig. 21: anisotropy coefficients against axial strain")
    return fig


def study_figures(samples: Sequence[SampleSeries], out_paths: dict[str, str | os.PathLike]) -> None:
    """Draw :data:`STUDY_FIGURES` for the analysed samples; ``out_paths`` maps each stem to its PNG."""
    if not samples:
        raise ValueError("no analysed samples to draw")
    samples = group_replicates(samples)
    with matplotlib.rc_context(STYLE):
        figures = {
            "fig13_friction_angle": _curves(samples, "friction_angle", "mobilised friction angle $\\varphi$ (deg)",
                                            "Fig. 13: friction angle (Eq. 16, walls, every servo interval)",
                                            source="history"),
            "fig14_peak_residual": _against_sc(samples,
                                               [("phi_p", "peak $\\varphi_p$"), ("phi_c", "residual $\\varphi_c$")],
                                               "friction angle (deg)", "Fig. 14: peak and residual friction angle",
                                               per_material=False),
            "fig15_volumetric_strain": _curves(samples, "volumetric_strain",
                                               "volumetric strain $\\varepsilon_v$ (%, compression +)",
                                               "Fig. 15: volumetric strain (walls, Eq. 18)", 100.0, "history"),
            "fig16_normal_force": _against_sc(samples, [(f"fn_{t}_cs", f"{t} contacts") for t in TYPES],
                                              "mean normal force $\\bar f^n$ (kN/m)",
                                              "Fig. 16: mean normal force by contact type, critical state", 1e-3),
            "fig17_coordination": _curves(samples, "Z", "coordination number Z (1)",
                                          "Fig. 17: coordination number (Eq. 20)"),
            "fig18_coordination_parts": _against_sc(
                samples, [("Z_GG_cs", "GG $Z_{GG}$"), ("Z_GS_cs", "GS $Z_{GS}$"), ("Z_SS_cs", "SS $Z_{SS}$"),
                          ("Z_GG_strong_cs", "GG strong"), ("Z_GG_weak_cs", "GG weak"),
                          ("Z_SS_strong_cs", "SS strong"), ("Z_SS_weak_cs", "SS weak")],
                "coordination number (1)",
                "Fig. 18: Z_GG, Z_GS, Z_SS (Eq. 21) and strong / weak parts, critical state"),
            "fig19_sliding": _curves(samples, "S_CP", "sliding contacts $S_{CP}$ (%)",
                                     "Fig. 19: sliding-contact percentage (Eq. 22)"),
            "fig20_eq28": _eq28(samples),
            "fig21_anisotropy": _anisotropy_curves(samples),
            "fig22_anisotropy_sc": _against_sc(samples,
                                               [("a_c_cs", "$a_c$"), ("a_n_cs", "$a_n$"), ("a_t_cs", "$a_t$")],
                                               "anisotropy coefficient (1)",
                                               "Fig. 22: anisotropy at the critical state"),
        }
        for stem, fig in figures.items():
            _save(fig, out_paths[stem])


# ---- one sample: rose diagrams and force chains ---------------------------------------------


def _disc_positions(f: h5py.File, frame: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Disc centres (A, 2) m, radii (A,) m and sand flags (A,) of a frame.

    The run file's final state gives every disc's place in its body; a frame's body
    positions and angles move it there: x = c_k + R(angle_k - angle_end) (x_end - c_end).
    """
    state = read_state(f["final_state"])
    atoms, rigid = state.atoms, state.bodies
    bodies = frame.bodies
    order = np.argsort(bodies["id"])
    ids = np.asarray(bodies["id"])[order]
    k = order[np.searchsorted(ids, atoms["atom_body"])]
    centre_now = np.column_stack([bodies["x"][k], bodies["y"][k]])
    turn = bodies["angle"][k].astype(np.float64).copy()
    centre_end = np.column_stack([atoms["x"], atoms["y"]])  # lone discs: the disc is the body
    is_rigid = np.isin(atoms["atom_body"], rigid["body_id"])
    r_order = np.argsort(rigid["body_id"])
    j = r_order[np.searchsorted(rigid["body_id"][r_order], atoms["atom_body"][is_rigid])]
    centre_end[is_rigid] = np.column_stack([rigid["com_x"][j], rigid["com_y"][j]])
    turn[is_rigid] -= rigid["angle"][j]
    turn[~is_rigid] = 0.0
    offset = np.column_stack([atoms["x"], atoms["y"]]) - centre_end
    c, s = np.cos(turn), np.sin(turn)
    xy = centre_now + np.column_stack([c * offset[:, 0] - s * offset[:, 1], s * offset[:, 0] + c * offset[:, 1]])
    return xy, atoms["radius"], np.asarray(bodies["class"]).astype(str)[k] == "sand"


def sample_figures(shear_path: str | os.PathLike, sample: str, out_rose: str | os.PathLike,
                   out_chains: str | os.PathLike, bins: int = 36) -> None:
    """Rose diagrams (contact normals; mean normal force by direction) and force chains, start and end."""
    run = read_run(shear_path)
    first, last = run.frame(0), run.frame(-1)
    with matplotlib.rc_context(STYLE):
        rose = Figure(figsize=(8, 4), layout="constrained")
        ax_n, ax_f = rose.subplots(1, 2, subplot_kw={"projection": "polar"})
        chains = Figure(figsize=(8, 5.5), layout="constrained")
        axes = chains.subplots(1, 2)
        with h5py.File(shear_path, "r") as f:
            for colour, frame, ax in (("C0", first, axes[0]), ("C3", last, axes[1])):
                bodies = Bodies.from_table(frame.bodies)
                contacts = merge_contacts(bodies, frame.contacts, mu=0.0, sliding_threshold=1.0)  # sliding not drawn
                label = f"$\\varepsilon_1$ = {100 * frame.axial_strain:.1f} %"
                _rose(ax_n, ax_f, contacts, colour, label, bins)
                _chains(ax, f, frame, bodies, contacts, label)
        ax_n.set_title("contact normals: fraction per radian (1/rad)")
        ax_f.set_title("mean normal force by direction (kN/m)")
        ax_n.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.2), fontsize=7)
        rose.suptitle(f"{sample}: rose diagrams (bars: data; lines: second-order fit)")
        chains.suptitle(f"{sample}: force chains (line width proportional to normal force)")
        _save(rose, out_rose)
        _save(chains, out_chains)


def _rose(ax_n, ax_f, contacts, colour: str, label: str, bins: int) -> None:
    centres, density, mean_fn = angular_histogram(contacts.normal, contacts.fn, bins)
    width = 2 * np.pi / bins
    ax_n.bar(centres, density, width=width, color=colour, alpha=0.35, edgecolor=colour, label=label)
    ax_f.bar(centres, np.nan_to_num(mean_fn) / 1e3, width=width, color=colour, alpha=0.35, edgecolor=colour)
    result = fit(contacts.normal, contacts.fn, contacts.ft, contacts.branch, np.diag([-1.0, 1.0]))
    theta = np.linspace(0, 2 * np.pi, 361)
    n = np.column_stack([np.cos(theta), np.sin(theta)])
    nn = np.einsum("ij,ci,cj->c", result.tensors["c"], n, n)
    ax_n.plot(theta, (1 + nn) / (2 * np.pi), color=colour, label=f"fit, $a_c$ = {result.coefficients['c']:.2f}")
    fn_fit = result.f0 * (1 + np.einsum("ij,ci,cj->c", result.tensors["n"], n, n)) / 1e3
    ax_f.plot(theta, fn_fit, color=colour)


def _chains(ax, f: h5py.File, frame: Frame, bodies: Bodies, contacts, label: str) -> None:
    xy, radius, sand = _disc_positions(f, frame)
    discs = PatchCollection([Circle(p, r) for p, r in zip(xy, radius)],
                            facecolor=np.where(sand, "#e6c88c", "#c8c8c8").tolist(), edgecolor="none")
    ax.add_collection(discs)
    push = contacts.fn > 0
    segments = np.stack([bodies.xy[contacts.i1[push]], bodies.xy[contacts.i2[push]]], axis=1)
    top = contacts.fn[push].max() if push.any() else 1.0
    ax.add_collection(LineCollection(segments, linewidths=0.2 + 3.0 * contacts.fn[push] / top, colors="k"))
    xlo, xhi, ylo, yhi = frame.walls
    ax.plot([xlo, xhi, xhi, xlo, xlo], [ylo, ylo, yhi, yhi, ylo], color="0.3", lw=1.0)
    ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"{label}, max $f_n$ = {top / 1e3:.1f} kN/m")
    ax.grid(False)
    ax.autoscale_view()
