"""The paper's findings, each called reproduced, not reproduced or not resolved by the study's samples.

Each finding (Li et al., "Results" and "Conclusions") is a set of comparisons between two
samples' critical-state (or peak) quantities: "BSM stronger than CSM" compares phi_p and
phi_c of SCxB and SCxC at every sand content both have; "phi of BSM falls with SC" compares
the lowest and highest sand content of the ballast samples; "Z has its minimum at SC 10-20 %"
compares the lower of Z at 10 and 20 % with Z at 0 and at 30 %. A comparison's difference
counts when it exceeds its uncertainty u = sqrt(u_a^2 + u_b^2), each sample's u the half
width of its 95 % CI over the study's replicates or, with one replicate, the packing scatter
the project measured (the largest difference between two packings of the same sample in
``bench/results/clump_mechanics.json``, :func:`gsmtools.report.measured.packing_scatter`).

Verdicts: **reproduced** when every comparison of the finding goes its way by more than u;
**not reproduced** when one goes the other way by more than u; **not resolved** otherwise
(a difference within u, or no uncertainty known for the quantity).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from gsmtools.analysis.replicates import SampleReplicates

REPRODUCED, NOT_REPRODUCED, NOT_RESOLVED = "reproduced", "not reproduced", "not resolved"


@dataclass(frozen=True)
class Comparison:
    """``a`` is expected above ``b`` in ``key`` (summary key): sample names and the quantity's label."""

    key: str
    label: str
    a: str
    b: str


@dataclass(frozen=True)
class Verdict:
    finding: str
    verdict: str
    evidence: str  # each comparison: "a - b = d +- u"


#: Summary key -> label, for the quantities the findings compare.
LABELS = {"phi_p": "phi_p (deg)", "phi_c": "phi_c (deg)", "Z_cs": "Z_cs", "S_CP_residual": "S_CP at cs (%)",
          "a_c_cs": "a_c", "a_n_cs": "a_n", "a_t_cs": "a_t"}


def _by_coarse(groups: Sequence[SampleReplicates]) -> dict[str, dict[float, str]]:
    out: dict[str, dict[float, str]] = {}
    for g in groups:
        out.setdefault(g.coarse, {})[g.sand_content_percent] = g.sample
    return out


def comparisons(groups: Sequence[SampleReplicates], coarse_order: Sequence[str]) -> dict[str, list[Comparison]]:
    """The findings the study's samples can test: finding -> its comparisons (empty ones left out).

    ``coarse_order``: the angular coarse material first (the paper's ballast), then the rounded
    one (cobble), as the config's materials list them.
    """
    by = _by_coarse(groups)
    angular, rounded = (list(coarse_order) + [None, None])[:2]
    ang, rnd = by.get(angular, {}), by.get(rounded, {})
    found: dict[str, list[Comparison]] = {}
    both = sorted(set(ang) & set(rnd))
    found[f"{angular} samples are stronger than {rounded} samples (phi_p and phi_c, at every sand content)"] = [
        Comparison(k, LABELS[k], ang[sc], rnd[sc]) for sc in both for k in ("phi_p", "phi_c")]
    for name, series in ((angular, ang), (rounded, rnd)):
        if len(series) >= 2:
            lo, hi = min(series), max(series)
            if name == angular:
                found[f"phi_p and phi_c of the {angular} samples fall with the sand content"] = [
                    Comparison(k, LABELS[k], series[lo], series[hi]) for k in ("phi_p", "phi_c")]
            found[f"sliding contacts (S_CP) of the {name} samples grow with the sand content"] = [
                Comparison("S_CP_residual", LABELS["S_CP_residual"], series[hi], series[lo])]
            found[f"a_c, a_n and a_t of the {name} samples fall with the sand content"] = [
                Comparison(k, LABELS[k], series[lo], series[hi]) for k in ("a_c_cs", "a_n_cs", "a_t_cs")]
        middle = [sc for sc in (10.0, 20.0) if sc in series]
        ends = [sc for sc in series if sc < 10.0 or sc > 20.0]
        if middle and len(ends) >= 2:
            # the lower of the middle Z values against each end (comparison order: end above middle)
            found[f"Z at the critical state of the {name} samples is lowest at SC 10-20 %"] = [
                Comparison("Z_cs", LABELS["Z_cs"], series[end], series[sc]) for end in ends for sc in middle]
    found[f"{angular} samples slide more than {rounded} samples (S_CP, at every sand content)"] = [
        Comparison("S_CP_residual", LABELS["S_CP_residual"], ang[sc], rnd[sc]) for sc in both]
    found[f"a_c, a_n and a_t of {angular} samples exceed those of {rounded} samples"] = [
        Comparison(k, LABELS[k], ang[sc], rnd[sc]) for sc in both for k in ("a_c_cs", "a_n_cs", "a_t_cs")]
    return {f: c for f, c in found.items() if c}


def _uncertainty(g: SampleReplicates, key: str, scatter: Mapping[str, float]) -> float:
    _, half = g.summary(key)
    return half if math.isfinite(half) else scatter.get(key, math.nan)


def verdicts(groups: Sequence[SampleReplicates], coarse_order: Sequence[str],
             scatter: Mapping[str, float]) -> list[Verdict]:
    """Each testable finding's verdict (see the module docstring), with its evidence.

    ``scatter``: summary key -> the packing scatter to take as a sample's uncertainty when it
    has one replicate.
    """
    by_name = {g.sample: g for g in groups}
    out = []
    for finding, comps in comparisons(groups, coarse_order).items():
        signs, evidence = [], []
        for c in comps:
            a, b = by_name[c.a], by_name[c.b]
            d = a.summary(c.key)[0] - b.summary(c.key)[0]
            u = math.hypot(_uncertainty(a, c.key, scatter), _uncertainty(b, c.key, scatter))
            signs.append(0 if not (math.isfinite(u) and abs(d) > u) else (1 if d > 0 else -1))
            evidence.append(f"{c.label}: {c.a} - {c.b} = {d:+.3g} +- {u:.2g}")
        verdict = NOT_REPRODUCED if -1 in signs else REPRODUCED if all(s == 1 for s in signs) else NOT_RESOLVED
        out.append(Verdict(finding, verdict, "; ".join(evidence)))
    return out


def eq28_verdict(groups: Sequence[SampleReplicates], tolerance: float) -> Verdict:
    """Eq. 28 (q/p from the anisotropies) at the critical state: reproduced when every sample's mean
    relative residual is within ``tolerance``, not reproduced when one is outside it."""
    res = {g.sample: g.summary("eq28_relative_residual_cs")[0] for g in groups}
    outside = [s for s, r in res.items() if not abs(r) <= tolerance]
    evidence = "; ".join(f"{s} {100 * r:+.1f} %" for s, r in res.items())
    return Verdict(f"Eq. 28 gives q/p at the critical state within {tolerance:.0%}",
                   NOT_REPRODUCED if outside else REPRODUCED, evidence)


def scatter_from(result: Mapping[str, Any] | None) -> dict[str, float]:
    """Summary key -> packing scatter from a clump-mechanics result (empty without one)."""
    from gsmtools.report.measured import packing_scatter

    return packing_scatter(result) if result else {}
