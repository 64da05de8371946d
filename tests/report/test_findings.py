"""The paper's findings called on a study's samples (gsmtools.report.findings): the verdicts follow the
differences and their uncertainties."""

from types import SimpleNamespace

from gsmtools.analysis.replicates import SampleReplicates
from gsmtools.report.findings import NOT_REPRODUCED, NOT_RESOLVED, REPRODUCED, eq28_verdict, verdicts
from gsmtools.report.measured import packing_scatter

SC = (0.0, 10.0, 20.0, 30.0)


def _group(coarse, sc, *runs):
    letter = coarse[0].upper()
    return SampleReplicates(f"SC{sc:g}{letter}", coarse, sc, [SimpleNamespace(summary=r) for r in runs])


def _summary(phi_p, phi_c, z, s_cp, a, eq28=0.02):
    return {"phi_p": phi_p, "phi_c": phi_c, "Z_cs": z, "S_CP_residual": s_cp, "a_c_cs": a, "a_n_cs": a,
            "a_t_cs": a, "eq28_relative_residual_cs": eq28}


def _study(z_cobble=(3.0, 2.95, 3.1, 3.2)):
    ballast = [_summary(45 - 2 * i, 30 - i, z, 10 + 2 * i, 0.4 - 0.05 * i)
               for i, z in enumerate((3.0, 2.5, 2.6, 2.9))]
    cobble = [_summary(35.0, 20.0 + 0.1 * i, z, 5 + 2 * i, 0.3 - 0.05 * i) for i, z in enumerate(z_cobble)]
    return ([_group("ballast", sc, s) for sc, s in zip(SC, ballast)]
            + [_group("cobble", sc, s) for sc, s in zip(SC, cobble)])


SCATTER = {"phi_p": 1.0, "phi_c": 1.0, "Z_cs": 0.1, "S_CP_residual": 1.0, "a_c_cs": 0.02, "a_n_cs": 0.02,
           "a_t_cs": 0.02}


def _by_finding(found):
    return {v.finding: v for v in found}


def test_clear_trends_are_reproduced_and_differences_within_the_scatter_are_not_resolved():
    v = _by_finding(verdicts(_study(), ["ballast", "cobble"], SCATTER))
    assert v["ballast samples are stronger than cobble samples (phi_p and phi_c, at every sand content)"].verdict \
        == REPRODUCED
    assert v["phi_p and phi_c of the ballast samples fall with the sand content"].verdict == REPRODUCED
    assert v["Z at the critical state of the ballast samples is lowest at SC 10-20 %"].verdict == REPRODUCED
    # cobble: Z 3.0 at SC 0 against 2.95 at 10 %, within sqrt(2) x 0.1
    assert v["Z at the critical state of the cobble samples is lowest at SC 10-20 %"].verdict == NOT_RESOLVED
    assert v["sliding contacts (S_CP) of the ballast samples grow with the sand content"].verdict == REPRODUCED
    assert v["ballast samples slide more than cobble samples (S_CP, at every sand content)"].verdict == REPRODUCED
    evidence = v["phi_p and phi_c of the ballast samples fall with the sand content"].evidence
    assert "phi_p (deg): SC0B - SC30B = +6 +- 1.4" in evidence


def test_a_trend_the_other_way_is_not_reproduced():
    v = _by_finding(verdicts(_study(z_cobble=(2.0, 3.0, 3.1, 3.2)), ["ballast", "cobble"], SCATTER))
    assert v["Z at the critical state of the cobble samples is lowest at SC 10-20 %"].verdict == NOT_REPRODUCED


def test_without_an_uncertainty_nothing_is_resolved_and_replicates_give_their_own():
    found = verdicts(_study(), ["ballast", "cobble"], {})
    assert {v.verdict for v in found} == {NOT_RESOLVED}
    # two replicates of every sample, 0.2 deg apart: their CI resolves the 10 deg between ballast and cobble
    groups = []
    for g in _study():
        a = g.runs[0].summary
        b = {**a, "phi_p": a["phi_p"] + 0.2, "phi_c": a["phi_c"] + 0.2}
        groups.append(_group(g.coarse, g.sand_content_percent, a, b))
    v = _by_finding(verdicts(groups, ["ballast", "cobble"], {}))
    assert v["ballast samples are stronger than cobble samples (phi_p and phi_c, at every sand content)"].verdict \
        == REPRODUCED


def test_eq28_is_judged_on_its_tolerance():
    groups = _study()
    assert eq28_verdict(groups, 0.10).verdict == REPRODUCED
    worse = [*groups[:-1], _group("cobble", 30.0, {**groups[-1].runs[0].summary, "eq28_relative_residual_cs": -0.2})]
    assert eq28_verdict(worse, 0.10).verdict == NOT_REPRODUCED


def test_the_packing_scatter_is_the_largest_difference_between_two_packings_of_the_demo():
    rows = [{"tolerance": "demo", "sample": "SC0B", "replicate": 1, "phi_p_deg": 40.0, "Z_cs": 3.1},
            {"tolerance": "demo", "sample": "SC0B", "replicate": 2, "phi_p_deg": 41.5, "Z_cs": 3.0},
            {"tolerance": "demo", "sample": "SC0C", "replicate": 1, "phi_p_deg": 38.0, "Z_cs": 3.0},
            {"tolerance": "demo", "sample": "SC0C", "replicate": 2, "phi_p_deg": 37.5, "Z_cs": 3.2},
            {"tolerance": "tight", "sample": "SC0B", "replicate": 1, "phi_p_deg": 30.0, "Z_cs": 2.0}]
    scatter = packing_scatter({"rows": rows})
    assert scatter["phi_p"] == 1.5 and abs(scatter["Z_cs"] - 0.2) < 1e-12
    assert "phi_c" not in scatter  # not in these rows
