"""The report's sentences on what the clump tolerance was measured to change (gsmtools.report.measured)."""

import json

import numpy as np
import pytest

from gsmtools.report.measured import read_json, tolerance_cost_lines

CLUMPS = {"max_ei_error_coarse": 0.03, "max_hausdorff_coarse": 0.05, "min_area_iou_coarse": 0.9,
          "max_ei_error_sand": 0.05, "max_hausdorff_sand": 0.08, "min_area_iou_sand": 0.85,
          "sand_as_discs": True, "max_discs": 24}


def _row(tolerance, sample, phi_p, phi_c, eps_v, z, core_s, clumps=CLUMPS):
    return {"tolerance": tolerance, "sample": sample, "clumps": clumps, "phi_p_deg": phi_p, "phi_c_deg": phi_c,
            "eps_v_end": eps_v, "Z_cs": z, "core_s": core_s}


RESULT = {"box_m": {"width_m": 0.17, "height_m": 0.34}, "axial_strain_rate_per_s": 0.35, "final_axial_strain": 0.3,
          "provenance": {"commit": "0123456789abcdef", "config_sha256": "ff"},
          "rows": [_row("demo", "SC0B", 40.0, 22.0, -0.020, 3.20, 100.0),
                   _row("demo", "SC20C", 33.0, 18.0, -0.010, 2.40, 200.0),
                   _row("tight", "SC0B", 41.5, 22.5, -0.025, 3.25, 150.0),
                   _row("tight", "SC20C", 33.2, 17.0, -0.012, 2.40, 500.0),
                   _row("all discs", "SC0B", 30.0, 20.0, -0.060, 3.50, 50.0)]}


def test_each_set_gets_the_demo_minus_it_over_the_samples_run_at_both():
    first, tight, discs = tolerance_cost_lines(RESULT, CLUMPS)
    assert "the tolerances of this study" in first and "commit 0123456789" in first and "SC0B, SC20C" in first
    # demo minus tight: phi_p -1.5 (SC0B) and -0.2 (SC20C); phi_c -0.5 and +1.0; core-s 1.5x and 2.5x
    assert tight.startswith("against tight (SC0B, SC20C): phi_p -1.5 to -0.2 deg, phi_c -0.5 to +1.0 deg")
    assert "eps_v end +0.002 to +0.005" in tight and "Z_cs -0.05 to +0.00" in tight
    assert tight.endswith("costs 1.50 to 2.50 times the core-seconds.")
    # one sample only: one value, no range
    assert discs == ("against all discs (SC0B): phi_p +10.0 deg, phi_c +2.0 deg, eps_v end +0.040, Z_cs -0.30; "
                     "that set costs 0.50 times the core-seconds.")


def test_a_second_packing_of_the_demo_is_stated_as_the_packing_scatter():
    second = {**_row("demo", "SC0B", 41.0, 21.0, -0.020, 3.25, 110.0), "replicate": 2}
    lines = tolerance_cost_lines({**RESULT, "rows": [*RESULT["rows"], second]}, CLUMPS)
    assert len(lines) == 4  # the second packing is no tolerance set of its own
    assert lines[-1].startswith("A second packing of the same samples at the same tolerances (SC0B) differed by "
                                "phi_p -1.0 deg, phi_c +1.0 deg")
    assert lines[1].startswith("against tight (SC0B, SC20C): phi_p -1.5 to -0.2 deg")  # still against the first


def test_a_study_with_other_tolerances_is_told_the_figures_are_not_its_own(tmp_path):
    path = tmp_path / "clump_mechanics.json"
    path.write_text(json.dumps(RESULT))
    lines = tolerance_cost_lines(read_json(path), {**CLUMPS, "max_ei_error_coarse": 0.02})
    assert "not this study's" in lines[0]


def test_no_demo_rows_no_sentences():
    assert tolerance_cost_lines({**RESULT, "rows": [r for r in RESULT["rows"] if r["tolerance"] != "demo"]},
                                CLUMPS) == []


def test_the_study_minus_the_reference_within_the_band_of_the_difference():
    from types import SimpleNamespace

    from gsmtools.analysis.replicates import SampleReplicates
    from gsmtools.report.measured import difference_band, reference_rows

    def runs(*phi_p):
        return [SimpleNamespace(summary={"phi_p": v, "phi_c": 24.0, "volumetric_strain_end": -0.09, "Z_cs": 3.1,
                                         "a_c_cs": 0.2, "a_n_cs": 0.3, "a_t_cs": 0.1}) for v in phi_p]

    groups = [SampleReplicates("SC0B", "ballast", 0.0, runs(41.0)),
              SampleReplicates("SC0C", "cobble", 0.0, runs(39.0, 41.0)),
              SampleReplicates("SC10B", "ballast", 10.0, runs(41.0))]
    cell = {"mean": 0.0, "ci95": 0.3}
    row = {"replicates": 3, "phi_p_deg": {"mean": 40.0, "ci95": 0.3}, "phi_c_deg": cell,
           "eps_v_end_pct": {"mean": -8.0, "ci95": 0.5}, "Z_cs": cell, "a_c_cs": cell, "a_n_cs": cell, "a_t_cs": cell}
    reference = {"rows": [{"sample": "SC0B", **row}, {"sample": "SC0C", **row}, {"sample": "SC10C", **row}]}
    rows = {(s, q): (d, u, w) for s, q, _, d, u, w in reference_rows(reference, groups)}
    assert len(rows) == 14  # SC10B is not in the reference, SC10C not in the study
    # one run: the reference's prediction interval for one more run, t s sqrt(1 + 1/3) = CI sqrt(4)
    assert rows[("SC0B", "phi_p (deg)")] == (pytest.approx(1.0), pytest.approx(0.6), False)
    assert rows[("SC0B", "eps_v end (%)")] == (pytest.approx(-1.0), pytest.approx(1.0), True)
    # two runs (39, 41): their own CI, t(0.975, 1) * sqrt(2) / sqrt(2) = 12.71, combined with the reference's
    d, u, w = rows[("SC0C", "phi_p (deg)")]
    assert d == pytest.approx(0.0) and u == pytest.approx(np.hypot(0.3, 12.706), rel=1e-3) and w is True
    assert np.isnan(difference_band(0.3, 1, float("nan")))  # a one-run reference says nothing of the scatter


def _trade_row(sample, run, level="the config's"):
    return {"knob": "loading_rate", "level": level, "sample": sample, "run": run}


def test_the_trades_points_of_the_studys_settings_are_found_by_their_digest():
    """A point counts as the study's own only when its first run bears the study's digest of that
    sample; the k-th packing (-r{k}) or another setting's run does not make it so."""
    from gsmtools.config import default_config_path, load_config
    from gsmtools.report.measured import trade_points_of, trade_rows
    from gsmtools.run_digest import run_digest

    cfg = load_config(default_config_path())
    own = {s: f"{s}-{run_digest(cfg, s)[:12]}" for s in ("SC0B", "SC0C", "SC20C")}
    points = [{"knob": "loading_rate", "level": level, "sample": s, "runs": 2, "phi_p_deg_ci95": 0.5,
               "eps_v_end_ci95": 0.01, "diff": {"phi_p_deg": -0.4, "eps_v_end": 0.7},
               "within_ci": {"phi_p_deg": True, "eps_v_end": True}}
              for s in ("SC0B", "SC0C", "SC20C") for level in ("the config's", "the base's")]
    trade = {"samples": ["SC0B", "SC0C", "SC20C"], "points": points,
             "rows": [_trade_row("SC0B", own["SC0B"] + "-r2", "the base's"), _trade_row("SC0B", own["SC0B"]),
                      _trade_row("SC0C", "SC0C-0123456789ab"), _trade_row("SC0C", own["SC0C"] + "-r2"),
                      _trade_row("SC20C", own["SC20C"], "the base's")]}
    found, unmeasured = trade_points_of(trade, cfg, ["SC20C", "SC0C", "SC0B", "SC10B"])
    assert [(p["sample"], p["level"]) for p in found] == [("SC20C", "the base's"), ("SC0B", "the config's")]
    assert unmeasured == ["SC0C"]  # SC10B: never run by the trade, so not named
    assert trade_rows(found[-1:]) == [("SC0B", "phi_p (deg)", -0.4, 0.5, 2, True),
                                      ("SC0B", "eps_v end (%)", 0.7, pytest.approx(1.0), 2, True)]
    changed = {**cfg, "dem": {**cfg["dem"], "axial_strain_rate_per_s": 0.1}}
    assert trade_points_of(trade, changed, ["SC0B"]) == ([], ["SC0B"])


def test_the_trade_in_the_repository_measured_the_demo_as_shipped():
    """bench/results/trade.json holds three packings of each trade sample at exactly the demo's settings,
    every one quasi-static: the demo config's header and the report quote them. A change to a setting
    the runs depend on needs the trade's loading-rate level "the config's" run again (README, "Using it")."""
    from pathlib import Path

    from gsmtools.config import default_config_path, load_config
    from gsmtools.report.measured import trade_points_of

    trade = read_json(Path(__file__).parents[2] / "bench" / "results" / "trade.json")
    found, unmeasured = trade_points_of(trade, load_config(default_config_path()), trade["samples"])
    assert unmeasured == [] and sorted(p["sample"] for p in found) == ["SC0B", "SC0C", "SC20B", "SC20C"]
    assert all(p["runs"] == 3 and p["quasi_static"] == 3 and all(p["within_ci"].values()) for p in found)
