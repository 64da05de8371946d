"""The study report: ``results/report/index.html``, one page read top to bottom.

Sections: the study and its settings; the shape libraries (Fig. 11, library sheets,
clumps); the speed-for-accuracy choices of the run (clump tolerance, timestep factor,
loading rate and inertial number, box); the check of the contact stress against the wall
stress; the study table; the figures 13-22; the Eq. 28 check per sample, saying where and
why it fails when it does; the paper's findings, each called reproduced, not reproduced or not
resolved (:mod:`gsmtools.report.findings`); rose diagrams and force chains of every sample. Figures are
linked relative to the page (``../figures/*.png``); the page needs no server.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from gsmtools import __version__
from gsmtools.analysis.quasistatic import GAP_MAX, GAP_MEDIAN, WALL_AGREEMENT, misses
from gsmtools.analysis.replicates import group_replicates
from gsmtools.analysis.series import SampleSeries, read_series
from gsmtools.analysis.table import COLUMNS
from gsmtools.clumps.templates import read_templates
from gsmtools.config import load_schema
from gsmtools.dem.timestep import inertial_number
from gsmtools.io.atomic import atomic_path
from gsmtools.report.clump_errors import clump_error_rows
from gsmtools.report.findings import eq28_verdict, scatter_from, verdicts
from gsmtools.report.measured import read_json, reference_rows, tolerance_cost_lines, trade_points_of, trade_rows
from gsmtools.report.names import STUDY_FIGURES

EQ28_TOLERANCE = 0.10  # Eq. 28 "holds" when |half sum - q/p| <= 10 % of q/p at the critical state
QUASI_STATIC_INERTIAL_NUMBER = 1e-3

CAPTIONS = {
    "fig13_friction_angle": "Mobilised friction angle sin(phi) = q/p of the wall stresses at every servo interval "
                            "against axial strain (what a laboratory reads; on a quasi-static run Eq. 13 agrees, "
                            "section 4).",
    "fig14_peak_residual": "Peak and residual friction angle against sand content, per coarse material.",
    "fig15_volumetric_strain": "Volumetric strain from the wall positions (compression positive) against axial strain.",
    "fig16_normal_force": "Mean normal contact force of GG, GS and SS contacts at the critical state.",
    "fig17_coordination": "Coordination number Z = 2 N_c / N_p (Eq. 20, rattlers included) against axial strain.",
    "fig18_coordination_parts": "Z_GG, Z_GS, Z_SS (Eq. 21) and their strong / weak parts at the critical state.",
    "fig19_sliding": "Percentage of sliding contacts (Eq. 22) against axial strain.",
    "fig20_eq28": "q/p against (a_c + a_n + a_t + a_dn + a_dt) / 2 (Eq. 28, Eq. 25's signs), the same with each "
                  "tensor's direction against the stress's (|a_k| cos 2(theta_k - theta_sigma) / 2), and the three "
                  "main terms.",
    "fig21_anisotropy": "Anisotropy of contact normals, normal force and tangential force against axial strain.",
    "fig22_anisotropy_sc": "a_c, a_n, a_t at the critical state against sand content.",
}


def _e(value: Any) -> str:
    return html.escape(str(value))


def _num(value: float, fmt: str = ".3g") -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, fmt)


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


class _Page:
    """Sections of HTML, figures linked relative to the page's folder."""

    def __init__(self, out_dir: Path, figures: Mapping[str, Path]) -> None:
        self.out_dir, self.figures, self.parts = out_dir, figures, []

    def h(self, level: int, text: str) -> None:
        self.parts.append(f"<h{level}>{_e(text)}</h{level}>")

    def p(self, text: str) -> None:
        self.parts.append(f"<p>{_e(text)}</p>")

    def items(self, lines: Sequence[str]) -> None:
        self.parts.append("<ul>" + "".join(f"<li>{_e(line)}</li>" for line in lines) + "</ul>")

    def raw(self, markup: str) -> None:
        self.parts.append(markup)

    def figure(self, stem: str, caption: str) -> None:
        path = self.figures.get(stem)
        if path is None:
            self.p(f"(figure {stem} was not made)")
            return
        src = os.path.relpath(path, self.out_dir)
        self.parts.append(f'<figure><img src="{_e(src)}" alt="{_e(stem)}">'
                          f'<figcaption>{_e(caption)}</figcaption></figure>')


STYLE_CSS = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45;color:#222}\n"
             "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
             "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}\n"
             "th{background:#f2f2f2}img{max-width:100%}figure{margin:1em 0}figcaption{font-size:0.9em;color:#555}\n"
             ".fail{color:#a00}.ok{color:#070}")


def write_report(cfg: Mapping[str, Any], analysis_paths: Sequence[str | os.PathLike],
                 clump_paths: Sequence[str | os.PathLike], figure_paths: Sequence[str | os.PathLike],
                 table_csv: str | os.PathLike, out_html: str | os.PathLike,
                 measured: Sequence[str | os.PathLike] = ()) -> None:
    """Write the study report (see the module docstring).

    Parameters
    ----------
    cfg : mapping
        The validated study config.
    analysis_paths : analysis files of the samples (:mod:`gsmtools.analysis.series`)
    clump_paths : clump template files of the materials
    figure_paths : every PNG the page shows, found by file stem
    table_csv : the study table (linked; the page shows the same values)
    measured : the project's bench results the page quotes, found by name (:mod:`gsmtools.report.measured`):
        ``clump_mechanics.json`` (what the clump tolerance changes, the packing scatter),
        ``reference.json`` (the converged reference) and ``trade.json`` (the knobs' trade, whose packings
        of this study's own settings give its measured error); any may be missing
    """
    out_dir = Path(out_html).parent
    samples = sorted((read_series(p) for p in analysis_paths), key=lambda s: (s.coarse, s.sand_content_percent))
    page = _Page(out_dir, {Path(p).stem: Path(p) for p in figure_paths})
    _study(page, cfg, samples)
    _libraries(page, cfg, clump_paths)
    bench = {Path(p).stem: read_json(p) for p in measured}
    _choices(page, cfg, samples, bench)
    _stress_check(page, cfg, samples)
    _results(page, samples, Path(table_csv), out_dir)
    _eq28(page, cfg, samples)
    _findings(page, cfg, samples, bench.get("clump_mechanics"))
    _per_sample(page, samples)
    body = "\n".join(page.parts)
    text = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>gsmtools study {_e(cfg['study']['name'])}</title>"
            f"<style>{STYLE_CSS}</style></head><body>\n{body}\n</body></html>\n")
    with atomic_path(out_html) as tmp:
        tmp.write_text(text)


def _study(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries]) -> None:
    dem = cfg["dem"]
    box = dem["boxes"][dem["scale"]]
    page.h(1, f"Gravel-sand mixture study '{cfg['study']['name']}'")
    page.p(f"Made by gsmtools {__version__} on {_dt.date.today().isoformat()} from the study config (seed "
           f"{cfg['study']['seed']}). Biaxial DEM tests of {len(samples)} samples after Li et al., section 4: "
           "contact stress (Eq. 13), strains (Eqs. 17-19), coordination (Eqs. 20-21), sliding (Eq. 22) and "
           "anisotropy (Eqs. 23-28). Every number below is in the analysis files results/analysis/{sample}.h5.")
    page.h(2, "1. Settings")
    page.raw(_table(["sample", "coarse material", "sand content (%)"],
                    [(name, s["coarse"], s["sand_content_percent"]) for name, s in cfg["samples"].items()]))
    schema = load_schema()["properties"]
    rows = [(f"dem.{k}", dem[k], schema["dem"]["properties"][k]["description"])
            for k in ("coarse_size_m", "fine_size_m", "density_kg_m3", "kn_particle_N_m", "kn_wall_N_m", "kn_ks_ratio",
                      "contact_damping_ratio", "local_damping", "friction_packing", "friction_shearing",
                      "wall_friction_shearing", "confining_stress_Pa", "axial_strain_rate_per_s", "final_axial_strain",
                      "timestep_factor", "output_strain_interval")]
    rows.insert(0, ("dem.scale / box", f"{dem['scale']}: {box['width_m']} m x {box['height_m']} m",
                    "W x H of the sample box"))
    rows += [(f"analysis.{k}", v, schema["analysis"]["properties"][k]["description"])
             for k, v in cfg["analysis"].items()]
    page.raw(_table(["setting", "value", "meaning"], rows))


def _libraries(page: _Page, cfg: Mapping[str, Any], clump_paths: Sequence[str | os.PathLike]) -> None:
    page.h(2, "2. Shape libraries and clumps")
    page.figure("fig11_shape_indexes", "Fig. 11: probability densities of EI, AI and Rg with normal and Lorentz fits.")
    for material, m in cfg["materials"].items():
        page.figure(f"library_{material}", f"Library {m['library']} ({material}): every contour with its indexes.")
    _clumps(page, cfg, clump_paths)


def _clumps(page: _Page, cfg: Mapping[str, Any], clump_paths: Sequence[str | os.PathLike]) -> None:
    """The DEM bodies against the library shapes: tolerances, per-body errors, simplifications."""
    c = cfg["clumps"]
    page.h(3, "Clump templates: what the DEM simulates")
    page.p("Each contour becomes the fewest overlapping discs whose union meets the tolerances of its class on "
           "elongation (|dEI|), corners (the Hausdorff distance between the union's outline and the contour, in "
           "equivalent diameters d_eq) and area IoU; a body is one disc only when its contour is round within them. "
           f"Coarse: |dEI| <= {c['max_ei_error_coarse']}, Hausdorff <= {c['max_hausdorff_coarse']} d_eq, IoU >= "
           f"{c['min_area_iou_coarse']}; sand: {c['max_ei_error_sand']}, {c['max_hausdorff_sand']} d_eq, "
           f"{c['min_area_iou_sand']}; at most {c['max_discs']} discs. Mass, centre and inertia are the polygon's. "
           "AI of a disc union counts the cusps between discs as corners, so its error is shown but not a tolerance.")
    templates = [read_templates(p) for p in clump_paths]
    rows = []
    for t in templates:
        r = clump_error_rows(t)
        rows.append((r["material"], r["library"], r["bodies"], _num(r["discs_mean"], ".2f"), r["discs_max"],
                     _num(r["single_disc_pct"], ".0f"), r["missed"],
                     f"{r['dEI_median']:.3f} / {r['dEI_p90']:.3f}",
                     f"{r['hausdorff_median']:.3f} / {r['hausdorff_p90']:.3f}",
                     f"{r['area_iou_median']:.3f} / {r['area_iou_p10']:.3f}",
                     f"{r['dAI_median']:.2f} / {r['dAI_p90']:.2f}"))
    page.raw(_table(["material", "library", "bodies", "discs per body (mean)", "max discs", "single discs (%)",
                     "missing a tolerance", "|dEI| median / p90", "Hausdorff (d_eq) median / p90",
                     "area IoU median / p10", "|dAI| median / p90"], rows))
    for t in templates:
        if t.discs_only:
            page.raw(f"<p class='fail'>Simplification: every {_e(t.material)} grain ({_e(t.library_name)}) is one "
                     "disc of its area, whatever its shape (clumps.sand_as_discs: true); its shape errors are in the "
                     "table and figure.</p>")
    page.figure("clump_errors", "Per-body shape error of the disc unions against their contours, per library; dashed: "
                "the tolerances.")
    for material in cfg["materials"]:
        page.figure(f"clumps_{material}", f"Multisphere templates of {material}.")


def _choices(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries],
             bench: Mapping[str, Mapping[str, Any]]) -> None:
    dem = cfg["dem"]
    rate, d, rho, p0 = (dem["axial_strain_rate_per_s"], dem["coarse_size_m"], dem["density_kg_m3"],
                        dem["confining_stress_Pa"])
    inertial = inertial_number(rate, d, rho, p0)
    box = dem["boxes"][dem["scale"]]
    page.h(2, "3. Speed bought with accuracy")
    page.items([
        f"Clump tolerance: coarse bodies within |dEI| {cfg['clumps']['max_ei_error_coarse']}, Hausdorff "
        f"{cfg['clumps']['max_hausdorff_coarse']} d_eq and area IoU {cfg['clumps']['min_area_iou_coarse']} with "
        f"at most {cfg['clumps']['max_discs']} discs; sand "
        + ("one disc per grain whatever its shape (a simplification: clumps.sand_as_discs)"
           if cfg["clumps"]["sand_as_discs"] else
           f"{cfg['clumps']['max_ei_error_sand']}, {cfg['clumps']['max_hausdorff_sand']} d_eq, "
           f"{cfg['clumps']['min_area_iou_sand']}") + " (section 2: the discs it took and the errors left)."
        + ("" if "clump_mechanics" not in bench else
           " " + " ".join(tolerance_cost_lines(bench["clump_mechanics"], cfg["clumps"]))),
        f"Timestep: {dem['timestep_factor']} of the critical timestep 2 sqrt(m/k) of the lightest body "
        "on the stiffest contact"
        + ("; while shearing the sand bodies take the mass of the lightest coarse body "
           "(dem.shearing_fines_mass_scaling, a simplification: the timestep grows about 5x; "
           "bench/results/quasi_static.md measures what it changes)."
           if dem["shearing_fines_mass_scaling"] else "; true masses while shearing."),
        _damping_line(dem),
        f"Loading rate: {rate} /s, inertial number I = rate d sqrt(rho/p) = {inertial:.2e} "
        + ("(quasi-static: below 1e-3)." if inertial <= QUASI_STATIC_INERTIAL_NUMBER else
           "(faster than quasi-static, 1e-3: the shearing frames carry inertia, see section 4)."),
        f"Box: {box['width_m']} m x {box['height_m']} m ({dem['scale']} scale; the paper's is 0.60 m x 1.20 m), "
        f"{dem['coarse_size_m'] * 1e3:g} mm coarse and {dem['fine_size_m'] * 1e3:g} mm sand bodies.",
    ])
    rows = []
    for s in samples:
        params, summary, pack = s.run["params"], s.run["summary"], s.run.get("pack_summary", {})
        rows.append((_run_name(s), summary.get("bodies", "-"), summary.get("atoms", "-"), _num(params["timestep_s"]),
                     summary.get("steps", "-"), _num(pack.get("unbalanced_force_ratio", float("nan"))),
                     _num(100 * summary.get("worst_lateral_deviation_after_1pct", float("nan")), ".1f")))
    page.raw(_table(["run", "bodies", "discs", "timestep (s)", "shearing steps", "packing unbalanced-force ratio",
                     "worst lateral wall deviation after 1 % strain (%)"], rows))
    for s in samples:
        if s.replicate == 1:
            page.figure(f"run_{s.sample}", f"{s.sample}: wall stresses and volumetric strain of the run.")
    _speed_cost(page, cfg, samples, bench)


def _speed_cost(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries],
                bench: Mapping[str, Mapping[str, Any]]) -> None:
    """What the study's settings cost in accuracy: bench/trade.py's packings of exactly these settings,
    then the study's own runs, each against the converged reference."""
    page.h(3, "What the demo's speed costs")
    reference = bench.get("reference")
    if reference is None:
        page.p("Not measured here: the converged reference (make reference, then python bench/reference.py, which "
               "writes bench/results/reference.json) has not been run in this checkout, so the study's difference "
               "from a converged answer is unknown.")
        return
    if "trade" in bench:
        _trade_cost(page, cfg, samples, bench["trade"])
    rows = reference_rows(reference, group_replicates(samples))
    page.p(f"This study minus the converged reference (bench/results/reference.md, commit "
           f"{_e(str(reference['provenance']['commit'])[:10])}, {reference['replicates']} replicates), for the samples "
           "both have; uncertainty: the 95 % band of the difference, the reference's CI and the study's combined, "
           "or with one replicate of the study the reference's prediction interval for one run (its CI times "
           "sqrt(n + 1): a run scatters as the reference's replicates do).")
    if reference.get("missing"):
        done = ", ".join(r["sample"] for r in reference["rows"]) or "none"
        page.p(f"The reference is not complete: its samples so far are {_e(done)}; runs still to do: "
               f"{_e(', '.join(reference['missing']))} (make reference, then python bench/reference.py).")
    page.raw(_table(["sample", "quantity", "this study", "minus the reference", "uncertainty", "within it"],
                    [(s, q, _num(v), _num(d, "+.3g"), _num(u, ".2g"),
                      "-" if w is None else "yes" if w else "no") for s, q, v, d, u, w in rows]))


def _trade_cost(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries],
                trade: Mapping[str, Any]) -> None:
    """bench/trade.py's points of exactly this study's settings (:func:`trade_points_of`), as a table."""
    points, unmeasured = trade_points_of(trade, cfg, list(dict.fromkeys(s.sample for s in samples)))
    commit = _e(str(trade["provenance"]["commit"])[:10])
    if not points:
        page.p(f"bench/trade.py (bench/results/trade.md, commit {commit}) has not measured this study's settings on "
               "any of its samples" + (f" ({_e(', '.join(unmeasured))} it ran at other settings only)" if unmeasured
                                       else "") + ": their error over several packings is unknown.")
        return
    runs = "; ".join(f"{_e(p['sample'])} {p['core_s']:,.0f} core-s a run, {p['quasi_static']} of {p['runs']} "
                     "quasi-static" for p in points)
    page.p(f"Measured by bench/trade.py (bench/results/trade.md, commit {commit}): packings of each sample at exactly "
           "this study's settings (the digest of every setting a run of the sample depends on is this study's), "
           "their mean minus the converged reference, with the 95 % CI over the packings; within: inside the 95 % "
           f"band of the difference, the reference's CI and the packings' combined. {runs}."
           + (f" {_e(', '.join(unmeasured))}: run by the trade at other settings only, so not measured at these."
              if unmeasured else ""))
    page.raw(_table(["sample", "quantity", "mean minus the reference", "95 % CI", "packings", "within the band"],
                    [(s, q, _num(d, "+.3g"), _num(u, ".2g"), n, "-" if w is None else "yes" if w else "no")
                     for s, q, d, u, n, w in trade_rows(points)]))


def _run_name(s: SampleSeries) -> str:
    return s.sample if s.replicate == 1 else f"{s.sample}_r{s.replicate}"


def _damping_line(dem: Mapping[str, Any]) -> str:
    """What damped the bodies, and why (the report says which damping the run used)."""
    local, ratio = dem["local_damping"], dem["contact_damping_ratio"]
    parts = []
    if local > 0:
        frame = ("relative to the walls' homogeneous deformation" if dem["local_damping_frame"] == "affine"
                 else "in the lab frame (PFC's)")
        net = ("; its net force on the sample taken back as a uniform acceleration, so that it pushes no sample "
               "against its walls" if dem["local_damping_conserves_momentum"] else "")
        parts.append(f"local (Cundall) damping {local} of every body's net force and moment, rigid clump or lone disc "
                     "(the paper's PFC damping, 0.7; acting on the body, never disc by disc, which would lock a "
                     f"clump), opposing velocities {frame}{net}")
    if ratio > 0:
        parts.append(f"viscous dashpots of {ratio} of critical on every contact, normal and tangential, "
                     "whatever the masses")
    if not parts:
        parts.append("none (no local damping, no dashpots)")
    return ("Damping: " + " and ".join(parts) + ". Packing damps with dashpots of 0.3 of critical until the walls "
            "hold the target, then with this damping alone to equilibrium (local damping resists a sample swept by "
            "moving walls; gsmtools.dem.stages.pack).")


def _stress_check(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries]) -> None:
    page.h(2, "4. Is the test quasi-static?")
    page.p("Eq. 13 is summed over the body contacts and the disc-wall contacts (branch from the contact point to "
           "the body centre) with V the area inside the walls; for bodies in equilibrium it equals the stress the "
           "walls report, and the gap is the bodies' unbalanced forces weighted by position: inertia. Opposite walls "
           "of a quasi-static test carry the same stress. Over the frames past 1 % of axial strain a run is called "
           f"quasi-static when every frame's gap is within {100 * GAP_MAX:.0f} % on both axes and the median within "
           f"{100 * GAP_MEDIAN:.0f} %, and when top and bottom, and left and right, agree within "
           f"{100 * WALL_AGREEMENT:.0f} % on every 1 %-strain mean (gsmtools.analysis.quasistatic). "
           "Gap = contact / wall stress - 1.")
    rows, notes = [], []
    for s in samples:
        m = s.summary
        ok = m.get("qs_quasi_static", 0.0) == 1.0
        rows.append((_run_name(s), _num(m.get("qs_inertial_number", float("nan")), ".2e"),
                     _num(100 * m.get("qs_gap_xx_median", float("nan")), ".2f"),
                     _num(100 * m.get("qs_gap_xx_max", float("nan")), ".2f"),
                     _num(100 * m.get("qs_gap_yy_median", float("nan")), ".2f"),
                     _num(100 * m.get("qs_gap_yy_max", float("nan")), ".2f"),
                     _num(100 * m.get("qs_axial_walls_worst_1pct", float("nan")), ".2f"),
                     _num(100 * m.get("qs_lateral_walls_worst_1pct", float("nan")), ".2f"),
                     _num(m.get("qs_unbalanced_median", float("nan"))), _num(m.get("qs_unbalanced_max", float("nan"))),
                     _num(100 * m["packed_stress_difference"], ".2f"), "yes" if ok else "NO"))
        if not ok:
            found = misses({k[3:]: v for k, v in m.items() if k.startswith("qs_")}) if "qs_gap_xx_max" in m else [
                "no quasi-static evidence in its analysis file"]
            notes.append(f"{_run_name(s)}: " + "; ".join(found) + ".")
    page.raw(_table(["run", "I", "gap xx median (%)", "gap xx max (%)", "gap yy median (%)", "gap yy max (%)",
                     "top vs bottom, worst 1 % (%)", "left vs right, worst 1 % (%)", "unbalanced ratio median",
                     "unbalanced ratio max", "packed frame gap (%)", "quasi-static"], rows))
    if notes:
        page.h(3, "Not quasi-static: by how much")
        page.items(notes)
        page.p("Their table values carry the bodies' inertia (marked * in the study table); a slower loading rate "
               "(dem.axial_strain_rate_per_s) brings the gap down (bench/results/quasi_static.md).")
    else:
        page.p("Every run passed.")


def _results(page: _Page, samples: Sequence[SampleSeries], table_csv: Path, out_dir: Path) -> None:
    page.h(2, "5. Results")
    link = Path(os.path.relpath(table_csv, out_dir))
    markdown = link.with_suffix(".md")
    page.raw(f"<p>The study table (<a href='{_e(link)}'>CSV</a>, <a href='{_e(markdown)}'>Markdown</a>); "
             "<code>_cs</code> = mean over the critical state (the last analysis.residual_window of the strain "
             "range).</p>")
    rows = []
    for g in group_replicates(samples):
        cells = []
        for _, key, factor, fmt, _ in COLUMNS:
            mean, half = g.summary(key)
            cells.append(_num(mean * factor, fmt) + ("" if math.isnan(half) else f" ± {_num(half * factor, fmt)}"))
        mark = "" if g.quasi_static_count() == g.n else " *"
        rows.append((g.sample + mark, g.coarse, f"{g.sand_content_percent:g}", g.n, *cells))
    page.raw(_table(["sample", "coarse", "SC (%)", "replicates", *(c[0] for c in COLUMNS)], rows))
    page.p("With replicates: mean ± half width of the 95 % confidence interval (Student t). * = not quasi-static "
           "in every replicate (section 4).")
    page.items([f"{name}: {meaning}" for name, _, _, _, meaning in COLUMNS])
    for stem in STUDY_FIGURES:
        page.figure(stem, CAPTIONS[stem])


def _eq28(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries]) -> None:
    dem = cfg["dem"]
    inertial = inertial_number(dem["axial_strain_rate_per_s"], dem["coarse_size_m"], dem["density_kg_m3"],
                               dem["confining_stress_Pa"])
    page.h(2, "6. Eq. 28 at the critical state")
    page.p("q/p from the contact stress against (a_c + a_n + a_t + a_dn + a_dt) / 2, means over the critical state; "
           f"Eq. 28 is taken to hold when they agree within {EQ28_TOLERANCE:.0%} of q/p.")
    rows, notes = [], []
    for s in samples:
        m = s.summary
        residual = m["eq28_relative_residual_cs"]
        holds = abs(residual) <= EQ28_TOLERANCE
        rows.append((_run_name(s), _num(m["q_over_p_cs"]), _num(m["eq28_half_sum_cs"]),
                     _num(m.get("eq28_directional_half_sum_cs", float("nan"))), _num(m["eq27_weighted_half_sum_cs"]),
                     _num(m.get("dtheta_c_cs", float("nan")), ".1f"), _num(m.get("dtheta_n_cs", float("nan")), ".1f"),
                     _num(100 * residual, "+.1f"), "holds" if holds else "FAILS"))
        if not holds:
            notes.append(_why_eq28_fails(s, inertial))
    page.raw(_table(["run", "q/p", "Eq. 28 half sum", "with directions", "Eq. 27 (subsets weighted)",
                     "theta_c - theta_sigma (deg)", "theta_n - theta_sigma (deg)", "residual (% of q/p)", "verdict"],
                    rows))
    page.p("'With directions' projects each tensor on the stress's principal axes, |a_k| cos 2(theta_k - theta_sigma) "
           "/ 2, where Eq. 25 keeps only the sign; it equals Eq. 28 when the fabric is coaxial with the stress. Eq. 27 "
           "weights each contact type by its share of the mean stress, N_m f_m d_m (its mean branch length included).")
    if notes:
        page.h(3, "Where and why it fails")
        page.items(notes)


def _findings(page: _Page, cfg: Mapping[str, Any], samples: Sequence[SampleSeries],
              measured: Mapping[str, Any] | None) -> None:
    """The paper's findings, each with its verdict on this study (gsmtools.report.findings)."""
    groups = group_replicates(samples)
    coarse = [m for m, v in cfg["materials"].items() if v["class"] == "coarse"]
    scatter = scatter_from(measured)
    page.h(2, "7. The paper's findings: reproduced here?")
    page.p("Each finding of the paper is a set of comparisons between samples; a difference counts when it exceeds "
           "its uncertainty, the 95 % CI over the replicates or, with one replicate, the largest difference between "
           "two packings of one sample that bench/clump_mechanics.py measured"
           + (f" ({', '.join(f'{k} {v:.3g}' for k, v in scatter.items())})" if scatter else
              " (not available here: such findings stay not resolved)")
           + ". Reproduced: every comparison goes the paper's way by more than that; not reproduced: one goes the "
           "other way by more; not resolved: otherwise.")
    rows = [(v.finding, v.verdict, v.evidence)
            for v in [*verdicts(groups, coarse, scatter), eq28_verdict(groups, EQ28_TOLERANCE)]]
    page.raw(_table(["finding (Li et al.)", "verdict", "evidence: first minus second sample +- uncertainty"], rows))


def _why_eq28_fails(s: SampleSeries, inertial: float) -> str:
    m, f = s.summary, s.frames
    contacts = float(f["n_contacts"][-1])
    cross = 0.5 * m["a_c_cs"] * (m["a_n_cs"] + m["a_t_cs"])
    reasons = [f"cross products the relation drops, of order a_c (a_n + a_t) / 2 = {cross:.3f} against q/p = "
               f"{m['q_over_p_cs']:.3f}"]
    if contacts < 1000:
        reasons.append(f"only {contacts:.0f} contacts: each coefficient of so few directions scatters by about "
                       f"sqrt(2/N) = {math.sqrt(2 / contacts):.2f} and, being a magnitude, is biased upwards (one that "
                       "is truly zero reads about that much), which inflates the half sum of five")
    if abs(m["a_dn_cs"]) + abs(m["a_dt_cs"]) > 0.1:
        reasons.append(f"branch-vector terms a_dn + a_dt = {m['a_dn_cs'] + m['a_dt_cs']:.3f} are not negligible "
                       "(elongated clumps: branch length depends on direction)")
    if inertial > QUASI_STATIC_INERTIAL_NUMBER or s.summary.get("qs_quasi_static", 0.0) != 1.0:
        reasons.append(f"the loading is not quasi-static (I = {inertial:.1e}; section 4)")
    return (f"{s.sample}: residual {100 * m['eq28_relative_residual_cs']:+.1f} % over "
            f"{int(m['critical_state_frames'])} frames from {100 * m['critical_state_from']:.1f} % strain; "
            "likely causes: "
            + "; ".join(reasons) + ".")


def _per_sample(page: _Page, samples: Sequence[SampleSeries]) -> None:
    page.h(2, "8. Fabric and force chains of each sample")
    for s in (s for s in samples if s.replicate == 1):
        page.h(3, s.sample)
        page.figure(f"rose_{s.sample}",
                    "Contact normals and mean normal force by direction, start and end of shearing.")
        page.figure(f"force_chains_{s.sample}",
                    "Bodies and force chains (lines between body centres, width by normal force).")
