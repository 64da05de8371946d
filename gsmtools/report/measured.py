"""What a speed-for-accuracy choice of the study was measured to cost, from the project's benches.

The report states the study's difference from the converged reference
(``bench/results/reference.json``: ``make reference``, ``bench/reference.py``) per sample and
quantity, with the combined uncertainty, and the measured effect of its clump tolerance from
``bench/results/clump_mechanics.json`` (``bench/clump_mechanics.py``: phi_p, phi_c, eps_v and
Z_cs of a few samples sheared at several tolerance sets side by side, with the core-seconds
of each), and the trade's packings of exactly the study's settings (``bench/results/trade.json``:
``bench/trade.py``; found by the digest of every setting a run depends on,
:mod:`gsmtools.run_digest`), which give the study's error over several packings where its own
single run gives one draw. A study whose clumps section is not the one the bench measured as "demo" gets the
figures with that said, since they then describe other tolerances than its own.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

from gsmtools.run_digest import run_digest

#: What the sentence reports, per row: (key of the row, label, format of a difference).
QUANTITIES = (("phi_p_deg", "phi_p", "+.1f"), ("phi_c_deg", "phi_c", "+.1f"), ("eps_v_end", "eps_v end", "+.3f"),
              ("Z_cs", "Z_cs", "+.2f"))
UNITS = {"phi_p_deg": " deg", "phi_c_deg": " deg", "eps_v_end": "", "Z_cs": ""}
BASE = "demo"


def read_json(path: str | os.PathLike) -> dict[str, Any]:
    """A bench result file (JSON)."""
    with open(path) as f:
        return json.load(f)


def _span(values: Sequence[float], fmt: str) -> str:
    lo, hi = min(values), max(values)
    return f"{lo:{fmt}}" if f"{lo:{fmt}}" == f"{hi:{fmt}}" else f"{lo:{fmt}} to {hi:{fmt}}"


def tolerance_cost_lines(result: Mapping[str, Any], clumps_cfg: Mapping[str, Any]) -> list[str]:
    """Sentences on what the bench's demo tolerance changes against each other tolerance set.

    For each set other than the base ("demo"), over the samples run at both (first packings): the
    base minus the set, per quantity (its range over the samples), and the set's core-seconds
    over the base's; then, when the bench ran a second packing of the base, the base's first minus
    its second packing: the scatter that a tolerance's effect must exceed. The first sentence
    says where the figures come from and whether the base is ``clumps_cfg``.
    """
    rows = [r for r in result["rows"] if r.get("replicate", 1) == 1]  # the first packing of every set
    base = {r["sample"]: r for r in rows if r["tolerance"] == BASE}
    if not base:
        return []
    prov = result.get("provenance", {})
    same = all(clumps_cfg.get(k) == v for k, v in next(iter(base.values()))["clumps"].items())
    lines = [f"Measured by bench/clump_mechanics.py (bench/results/clump_mechanics.md, commit "
             f"{str(prov.get('commit', 'unknown'))[:10]}; box {result['box_m']['width_m']} m x "
             f"{result['box_m']['height_m']} m, {result['axial_strain_rate_per_s']:g} /s to "
             f"{result['final_axial_strain']:.0%}): "
             + ("the tolerances of this study" if same else
                "its base tolerances (\"demo\"), not this study's (its clumps section differs)")
             + ", minus each other set, over " + ", ".join(sorted(base)) + ":"]
    sets = dict.fromkeys(r["tolerance"] for r in rows if r["tolerance"] != BASE)
    for name in sets:
        pairs = [(base[r["sample"]], r) for r in rows if r["tolerance"] == name and r["sample"] in base]
        if not pairs:
            continue
        cost = _span([r["core_s"] / b["core_s"] for b, r in pairs], ".2f")
        lines.append(f"against {name} ({_samples(pairs)}): {_differences(pairs)}; that set costs {cost} times the "
                     "core-seconds.")
    second = [(base[r["sample"]], r) for r in result["rows"]
              if r["tolerance"] == BASE and r.get("replicate", 1) == 2 and r["sample"] in base]
    if second:
        lines.append(f"A second packing of the same samples at the same tolerances ({_samples(second)}) differed by "
                     f"{_differences(second)}: differences of that size are the packing's, not the tolerance's.")
    return lines


def _samples(pairs: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]]) -> str:
    return ", ".join(r["sample"] for _, r in pairs)


def _differences(pairs: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]]) -> str:
    """First minus second of each pair, per quantity, as ranges over the pairs."""
    return ", ".join(f"{label} {_span([b[key] - r[key] for b, r in pairs], fmt)}{UNITS[key]}"
                     for key, label, fmt in QUANTITIES)


#: Row field of bench/clump_mechanics.py -> analysis summary key (gsmtools.analysis.series).
SUMMARY_KEYS = {"phi_p_deg": "phi_p", "phi_c_deg": "phi_c", "eps_v_end": "volumetric_strain_end", "Z_cs": "Z_cs",
                "a_c_cs": "a_c_cs", "a_n_cs": "a_n_cs", "a_t_cs": "a_t_cs", "S_CP_residual": "S_CP_residual"}


def packing_scatter(result: Mapping[str, Any]) -> dict[str, float]:
    """Summary key -> the largest |first - second packing| of the base ("demo") set over the samples
    the bench packed twice: how far two packings of one sample lie apart (empty without any)."""
    first = {r["sample"]: r for r in result["rows"] if r["tolerance"] == BASE and r.get("replicate", 1) == 1}
    pairs = [(first[r["sample"]], r) for r in result["rows"]
             if r["tolerance"] == BASE and r.get("replicate", 1) == 2 and r["sample"] in first]
    out = {}
    for field, key in SUMMARY_KEYS.items():
        values = [abs(a[field] - b[field]) for a, b in pairs if field in a and field in b]
        if values:
            out[key] = max(values)
    return out


#: Quantities of the reference table: its column, the analysis summary key, factor on the summary, label.
REFERENCE_QUANTITIES = (("phi_p_deg", "phi_p", 1.0, "phi_p (deg)"), ("phi_c_deg", "phi_c", 1.0, "phi_c (deg)"),
                        ("eps_v_end_pct", "volumetric_strain_end", 100.0, "eps_v end (%)"),
                        ("Z_cs", "Z_cs", 1.0, "Z_cs"), ("a_c_cs", "a_c_cs", 1.0, "a_c"),
                        ("a_n_cs", "a_n_cs", 1.0, "a_n"), ("a_t_cs", "a_t_cs", 1.0, "a_t"))


def difference_band(ref_ci95: float, ref_runs: int, own_ci95: float) -> float:
    """Half width of the 95 % band of (a setting's value - the reference's mean).

    With the setting's own CI (several replicates), the two CIs combined, sqrt(ref^2 + own^2).
    With one run of the setting its scatter is unknown, and the reference's replicates give
    it: one more run of the reference would fall within t s sqrt(1 + 1/n) of their mean (the
    prediction interval, s their standard deviation, t Student's for n - 1 degrees of
    freedom), which is ``ref_ci95 * sqrt(n + 1)``; the setting is taken to scatter as the
    reference does. NaN when neither is known.
    """
    if math.isfinite(own_ci95):
        return math.hypot(ref_ci95, own_ci95)
    return ref_ci95 * math.sqrt(ref_runs + 1) if ref_runs >= 2 else math.nan


def reference_rows(reference: Mapping[str, Any],
                   groups: Sequence[Any]) -> list[tuple[str, str, float, float, float, bool | None]]:
    """The study minus the reference, for each sample both have and each quantity.

    ``groups``: the study's samples (:class:`gsmtools.analysis.replicates.SampleReplicates`).
    Returns (sample, label, study value, difference, uncertainty, within) per row: the
    uncertainty is :func:`difference_band` of the reference's CI and the study's (its
    replicates'; with one replicate, the reference's prediction interval); ``within`` is None
    when it is unknown.
    """
    ref = {r["sample"]: r for r in reference["rows"]}
    out = []
    for g in groups:
        r = ref.get(g.sample)
        if r is None:
            continue
        for column, key, factor, label in REFERENCE_QUANTITIES:
            mean, half = g.summary(key)
            value, d = factor * mean, factor * mean - r[column]["mean"]
            u = difference_band(r[column]["ci95"], int(r.get("replicates", 0)), factor * half)
            out.append((g.sample, label, value, d, u, bool(abs(d) <= u) if math.isfinite(u) else None))
    return out


#: Quantities of a bench/trade.py point compared with the reference: its field (a variant row's, named as
#: in :data:`SUMMARY_KEYS`), the column of bench/results/reference.json, the factor from the field to that
#: column, label: :data:`REFERENCE_QUANTITIES` by the trade's field names.
TRADE_QUANTITIES = tuple(({key: field for field, key in SUMMARY_KEYS.items()}[key], column, factor, label)
                         for column, key, factor, label in REFERENCE_QUANTITIES)


def trade_points_of(trade: Mapping[str, Any], cfg: Mapping[str, Any],
                    samples: Sequence[str]) -> tuple[list[Mapping[str, Any]], list[str]]:
    """The points of bench/trade.py that measured exactly this study's settings, one per sample.

    A trade run is named ``{sample}-{digest}`` (its first packing; ``-r{k}`` for the k-th), the
    digest (:func:`gsmtools.run_digest.run_digest`, first 12 hex digits) of every setting a run of
    that sample depends on; a point whose first run bears the study's own digest of the sample is
    the study's settings measured over the point's packings. Returns those points, in the order
    of ``samples``, and the samples the trade ran but never at this study's settings.
    """
    own = {s: f"{s}-{run_digest(cfg, s)[:12]}" for s in samples if s in cfg["samples"]}
    found = {}
    for r in trade["rows"]:
        if r["sample"] in own and r["run"] == own[r["sample"]] and r["sample"] not in found:
            found[r["sample"]] = next(p for p in trade["points"] if (p["knob"], p["level"], p["sample"])
                                      == (r["knob"], r["level"], r["sample"]))
    measured = [s for s in own if s in trade["samples"]]
    return [found[s] for s in measured if s in found], [s for s in measured if s not in found]


def trade_rows(points: Sequence[Mapping[str, Any]]) -> list[tuple[str, str, float, float, int, bool | None]]:
    """(sample, label, difference from the reference, its 95 % CI over the point's packings, packings,
    within the band) per point of :func:`trade_points_of` and quantity the trade compared; ``within``
    (the difference inside the 95 % band of the reference's CI and the point's combined) is None when
    the trade could not tell."""
    out = []
    for p in points:
        for key, _, factor, label in TRADE_QUANTITIES:
            if key in p.get("diff", {}):
                out.append((p["sample"], label, p["diff"][key], factor * p[f"{key}_ci95"], p["runs"],
                            p["within_ci"].get(key)))
    return out
