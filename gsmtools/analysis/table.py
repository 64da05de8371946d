"""The study table: one row per sample, CSV (full precision) and Markdown (rounded).

Critical-state values (``_cs``) are means over the frames of the last
``analysis.residual_window`` fraction of the axial-strain range; NaN (``nan`` in the CSV,
``-`` in Markdown) where a quantity does not exist (Z_SS of a sample without sand).

With replicates (``study.replicates``) every value is the mean over the sample's runs, and
the CSV's ``{column}_ci95`` the half width of its 95 % confidence interval (Student t; NaN
with one replicate); Markdown writes ``mean ± half width``. ``quasi_static`` counts the
replicates that passed the quasi-static criteria (:mod:`gsmtools.analysis.quasistatic`);
Markdown marks a sample where any did not.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence

from gsmtools.analysis.replicates import SampleReplicates, group_replicates
from gsmtools.analysis.series import SampleSeries
from gsmtools.io.atomic import atomic_path

COLUMNS = (
    # column, summary key, factor, Markdown format, meaning
    ("phi_p_deg", "phi_p", 1.0, ".1f", "peak friction angle (Eq. 16) of the wall stresses averaged over 0.1 % of "
     "axial strain, deg"),
    ("phi_c_deg", "phi_c", 1.0, ".1f", "residual friction angle: mean over the critical state, deg"),
    ("psi_max_deg", "psi_max", 1.0, ".1f", "largest dilatancy angle (Eq. 19), deg"),
    ("eps_v_end_pct", "volumetric_strain_end", 100.0, ".2f", "volumetric strain at the end, %, compression +"),
    ("Z_cs", "Z_cs", 1.0, ".2f", "coordination number 2 N_c / N_p (Eq. 20)"),
    ("Z_nr_cs", "Z_nr_cs", 1.0, ".2f", "coordination number without rattlers"),
    ("Z_GG_cs", "Z_GG_cs", 1.0, ".2f", "N_c^GG / N_G (Eq. 21)"),
    ("Z_GS_cs", "Z_GS_cs", 1.0, ".2f", "N_c^GS / N_p (Eq. 21)"),
    ("Z_SS_cs", "Z_SS_cs", 1.0, ".2f", "N_c^SS / N_S (Eq. 21)"),
    ("fn_GG_cs_kN_m", "fn_GG_cs", 1e-3, ".2f", "mean normal force of GG contacts, kN/m"),
    ("fn_GS_cs_kN_m", "fn_GS_cs", 1e-3, ".2f", "mean normal force of GS contacts, kN/m"),
    ("fn_SS_cs_kN_m", "fn_SS_cs", 1e-3, ".2f", "mean normal force of SS contacts, kN/m"),
    ("S_CP_peak_pct", "S_CP_peak", 1.0, ".1f", "largest sliding-contact percentage (Eq. 22), %"),
    ("S_CP_res_pct", "S_CP_residual", 1.0, ".1f", "sliding-contact percentage at the critical state, %"),
    ("a_c_cs", "a_c_cs", 1.0, ".3f", "anisotropy of contact normals"),
    ("a_n_cs", "a_n_cs", 1.0, ".3f", "anisotropy of normal force"),
    ("a_t_cs", "a_t_cs", 1.0, ".3f", "anisotropy of tangential force"),
    ("q_p_cs", "q_over_p_cs", 1.0, ".3f", "stress ratio q/p (Eq. 16)"),
    ("eq28_cs", "eq28_half_sum_cs", 1.0, ".3f", "(a_c + a_n + a_t + a_dn + a_dt) / 2 (Eq. 28)"),
    ("eq28_rel_res_pct", "eq28_relative_residual_cs", 100.0, ".1f", "Eq. 28 minus q/p, over q/p, %"),
    ("stress_diff_max_pct", "max_stress_difference", 100.0, ".2f",
     "largest |contact / wall stress - 1| over the frames, either axis, %"),
    ("gap_median_pct", "qs_gap_median", 100.0, ".2f",
     "median |contact / wall stress - 1| over the frames past 1 % strain, the larger axis, %"),
    ("walls_diff_pct", "qs_walls_worst_1pct", 100.0, ".2f",
     "largest difference of opposite walls' stress over 1 % of strain, past 1 %, %"),
)


def write_table(samples: Sequence[SampleSeries], out_csv: str | os.PathLike, out_md: str | os.PathLike) -> None:
    """Write the study table of the analysed runs (grouped by sample) as CSV and as a Markdown table."""
    groups = group_replicates(samples)
    with atomic_path(out_csv) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["sample", "coarse", "SC_pct", "replicates", "quasi_static",
                         *(name for c in COLUMNS for name in (c[0], f"{c[0]}_ci95"))])
        for g in groups:
            cells = []
            for _, key, factor, _, _ in COLUMNS:
                mean, half = g.summary(key)
                cells += [repr(mean * factor), repr(half * factor)]
            writer.writerow([g.sample, g.coarse, repr(g.sand_content_percent), g.n, g.quasi_static_count(), *cells])
    lines = ["| sample | coarse | SC (%) | replicates | " + " | ".join(c[0] for c in COLUMNS) + " |",
             "|---|---|---|---|" + "---|" * len(COLUMNS)]
    for g in groups:
        cells = [_cell(g, key, factor, fmt) for _, key, factor, fmt, _ in COLUMNS]
        lines.append(f"| {_name(g)} | {g.coarse} | {g.sand_content_percent:g} | {g.n} | " + " | ".join(cells) + " |")
    lines += ["", "Columns (`_cs`: mean over the critical state; with replicates, mean ± half width of the 95 % "
              "confidence interval):", ""]
    lines += [f"- `{name}`: {meaning}" for name, _, _, _, meaning in COLUMNS]
    late = [g for g in groups if g.quasi_static_count() < g.n]
    if late:
        lines += ["", "Not quasi-static (marked *): " + "; ".join(
            f"{g.sample} ({g.n - g.quasi_static_count()} of {g.n} replicates)" for g in late)
            + ". Their values carry the bodies' inertia; see the report's quasi-static section."]
    with atomic_path(out_md) as tmp:
        tmp.write_text("\n".join(lines) + "\n")


def _name(g: SampleReplicates) -> str:
    return g.sample if g.quasi_static_count() == g.n else f"{g.sample} *"


def _cell(g: SampleReplicates, key: str, factor: float, fmt: str) -> str:
    mean, half = g.summary(key)
    if math.isnan(half):
        return _fmt(mean * factor, fmt)
    return f"{_fmt(mean * factor, fmt)} ± {_fmt(half * factor, fmt)}"


def _fmt(value: float, fmt: str) -> str:
    return "-" if math.isnan(value) else format(value, fmt)
