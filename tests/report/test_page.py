"""The study report page (gsmtools.report.page.write_report) read back as HTML: what it says.

Two samples are analysed from the stored test run (tests/data/analysis/T10C_shear.h5): SC10C
as analysed, which misses the quasi-static median gap on yy (3.2 % against 2 %), and SC0B,
its summary edited to pass (gaps 1 %, the flag set) and to a peak angle of its own. The page
must carry each sample's values as the analysis files hold them, call SC10C not quasi-static
and say by how much, name the config's local damping, escape its text, and link only files
that exist, relative to the page.
"""

import json
from html.parser import HTMLParser

import h5py
import numpy as np
import pytest

from gsmtools.analysis.run import AnalysisSettings, analyse_run
from gsmtools.analysis.series import read_series, write_series
from gsmtools.analysis.table import write_table
from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.clumps.templates import build_templates, write_templates
from gsmtools.config import load_config, load_schema
from gsmtools.report.names import STUDY_FIGURES
from gsmtools.report.page import write_report
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

SAMPLES = {"SC0B": {"coarse": "ballast", "sand_content_percent": 0},
           "SC10C": {"coarse": "cobble", "sand_content_percent": 10}}
PASSING = {"qs_quasi_static": 1.0, "qs_gap_yy_median": 0.01, "qs_gap_yy_max": 0.01, "phi_p": 35.04}


class Page(HTMLParser):
    """Tables (rows of cell texts), list items, and the targets of every img and a."""

    def __init__(self, markup: str) -> None:
        super().__init__()
        self.tables, self.items, self.links, self.cell, self.item = [], [], [], None, None
        self.feed(markup)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = ""
        elif tag == "li":
            self.item = ""
        elif tag in ("img", "a"):
            self.links.append(attrs["src" if tag == "img" else "href"])

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self.cell)
            self.cell = None
        elif tag == "li":
            self.items.append(self.item)
            self.item = None

    def handle_data(self, data):
        self.cell = None if self.cell is None else self.cell + data
        self.item = None if self.item is None else self.item + data

    def table(self, *header: str) -> list[dict[str, str]]:
        """Rows, keyed by column, of the one table whose header starts with ``header``."""
        [rows] = [t for t in self.tables if tuple(t[0][:len(header)]) == header]
        return [dict(zip(rows[0], row, strict=True)) for row in rows[1:]]


@pytest.fixture(scope="module")
def report(tmp_path_factory, repo_root):
    tmp = tmp_path_factory.mktemp("study")
    cfg = load_config(repo_root / "config" / "config.yaml")
    cfg["samples"] = SAMPLES
    cfg["dem"]["local_damping"] = 0.55
    result = analyse_run(repo_root / "tests" / "data" / "analysis" / "T10C_shear.h5", AnalysisSettings())
    paths = []
    for name, sample in SAMPLES.items():
        paths.append(tmp / "analysis" / f"{name}.h5")
        write_series(paths[-1], name, sample, result, cfg["analysis"])
    with h5py.File(paths[0], "r+") as f:
        f.attrs["summary"] = json.dumps({**json.loads(f.attrs["summary"]), **PASSING})
    series = {name: read_series(p) for name, p in zip(SAMPLES, paths)}
    write_table(list(series.values()), tmp / "tables" / "study.csv", tmp / "tables" / "study.md")
    circle = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 200, endpoint=False)),
                              np.sin(np.linspace(0, 2 * np.pi, 200, endpoint=False))])
    templates = build_templates([circle], [1], measure([circle]), ShapeTolerance(0.03, 0.05, 0.9), 24,
                                ShapeIndexSettings(), "cobble", "L_C", discs_only=True)
    write_templates(tmp / "clumps" / "cobble.h5", templates, {})
    stems = ["fig11_shape_indexes", "clump_errors", *STUDY_FIGURES, "rose_SC0B", "force_chains_SC0B",
             "force_chains_SC10C", *(f"run_{s}" for s in SAMPLES),
             *(f"{kind}_{m}" for kind in ("library", "clumps") for m in cfg["materials"])]  # rose_SC10C left out
    figures = [tmp / "figures" / f"{stem}.png" for stem in stems]
    figures[0].parent.mkdir()
    for path in figures:
        path.write_bytes(b"")  # the page only links its figures
    out = tmp / "report" / "index.html"
    write_report(cfg, paths, [tmp / "clumps" / "cobble.h5"], figures, tmp / "tables" / "study.csv", out)
    markup = out.read_text()
    return {"markup": markup, "page": Page(markup), "series": series, "figures": figures, "out": out, "cfg": cfg,
            "paths": paths}


def test_study_table_carries_each_samples_values_and_marks_the_late_one(report):
    rows = report["page"].table("sample", "coarse", "SC (%)")
    assert [(r["sample"], r["coarse"], r["SC (%)"], r["replicates"]) for r in rows] == [
        ("SC0B", "ballast", "0", "1"), ("SC10C *", "cobble", "10", "1")]
    for row, name in zip(rows, SAMPLES):
        m = report["series"][name].summary
        assert row["phi_p_deg"] == f"{m['phi_p']:.1f}" and row["phi_c_deg"] == f"{m['phi_c']:.1f}"
        assert row["eps_v_end_pct"] == f"{100 * m['volumetric_strain_end']:.2f}"  # a fraction shown in %
    assert rows[0]["phi_p_deg"] == "35.0" and rows[1]["phi_p_deg"] == "30.7"


def test_quasi_static_verdicts_follow_the_summaries_and_say_by_how_much(report):
    rows = {r["run"]: r for r in report["page"].table("run", "I", "gap xx median (%)")}
    assert {name: r["quasi-static"] for name, r in rows.items()} == {"SC0B": "yes", "SC10C": "NO"}
    late = report["series"]["SC10C"].summary
    assert late["qs_quasi_static"] == 0.0
    assert rows["SC10C"]["gap yy median (%)"] == f"{100 * late['qs_gap_yy_median']:.2f}"
    notes = [i for i in report["page"].items if i.startswith(("SC0B:", "SC10C:"))]
    assert notes == [f"SC10C: median gap on yy {100 * late['qs_gap_yy_median']:.1f} % (limit 2 %)."]
    assert "Every run passed." not in report["markup"]


def test_damping_line_names_the_configs_local_damping(report):
    [line] = [i for i in report["page"].items if i.startswith("Damping:")]
    assert "local (Cundall) damping 0.55 of every body's net force" in line
    assert "viscous dashpots" not in line  # contact_damping_ratio 0: none on the contacts
    settings = {r["setting"]: r["value"] for r in report["page"].table("setting", "value", "meaning")}
    assert settings["dem.local_damping"] == "0.55"


def test_text_is_escaped_and_reads_back_as_written(report):
    """Schema descriptions hold quotes (the paper's); the page's own tolerances hold '<='."""
    schema = load_schema()["properties"]
    meanings = {r["setting"]: r["meaning"] for r in report["page"].table("setting", "value", "meaning")}
    written = {f"{section}.{key}": v["description"] for section in ("dem", "analysis")
               for key, v in schema[section]["properties"].items() if f"{section}.{key}" in meanings}
    assert len(written) == len(meanings) - 1  # all but the box row
    assert written == {k: meanings[k] for k in written}
    assert "the paper&#x27;s PFC set-up" in report["markup"] and "the paper's PFC set-up" not in report["markup"]
    assert "|dEI| &lt;= 0.03" in report["markup"] and "<= 0.03" not in report["markup"]


def test_links_resolve_relative_to_the_page_and_a_missing_figure_is_named(report):
    folder = report["out"].parent
    links = report["page"].links
    assert all(link.startswith("../") for link in links)
    assert all((folder / link).resolve().is_file() for link in links), links
    shown = {(folder / link).resolve() for link in links if link.endswith(".png")}
    assert shown == {p.resolve() for p in report["figures"]}
    assert {link.rsplit("/", 1)[-1] for link in links if not link.endswith(".png")} == {"study.csv", "study.md"}
    assert "(figure rose_SC10C was not made)" in report["markup"]
    [clumps] = report["page"].table("material", "library", "bodies")
    assert (clumps["material"], clumps["library"], clumps["bodies"], clumps["discs per body (mean)"],
            clumps["single discs (%)"]) == ("cobble", "L_C", "1", "1.00", "100")


def test_the_bench_results_it_quotes_reach_the_page(report, tmp_path):
    """With bench/results' reference and clump-mechanics files the page tables the study against the
    reference and uses the second packing as the scatter; without them it says what is not measured."""
    assert "Not measured here: the converged reference" in report["markup"]
    s = report["series"]["SC0B"].summary
    cell = {"mean": 0.0, "ci95": 0.1}
    reference = {"replicates": 3, "provenance": {"commit": "abcdef1234567"}, "missing": ["SC20B", "SC20B_r2"],
                 "rows": [{"sample": "SC0B", "replicates": 3, "phi_p_deg": {"mean": s["phi_p"] - 2.0, "ci95": 0.5},
                           "phi_c_deg": cell, "eps_v_end_pct": cell, "Z_cs": cell, "a_c_cs": cell, "a_n_cs": cell,
                           "a_t_cs": cell}]}
    row = {"tolerance": "demo", "sample": "SC0B", "clumps": {}, "core_s": 1.0, "phi_p_deg": 40.0, "phi_c_deg": 20.0,
           "eps_v_end": -0.05, "Z_cs": 3.0}
    mechanics = {"box_m": {"width_m": 0.17, "height_m": 0.34}, "axial_strain_rate_per_s": 0.35,
                 "final_axial_strain": 0.3, "provenance": {"commit": "c0ffee"},
                 "rows": [{**row, "replicate": 1}, {**row, "replicate": 2, "phi_p_deg": 41.2}]}
    for name, data in (("reference", reference), ("clump_mechanics", mechanics)):
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    out = tmp_path / "index.html"
    study = report["out"].parents[1]
    write_report(report["cfg"], report["paths"], [study / "clumps" / "cobble.h5"], report["figures"],
                 study / "tables" / "study.csv", out, [tmp_path / "reference.json", tmp_path / "clump_mechanics.json"])
    page = Page(out.read_text())
    rows = page.table("sample", "quantity", "this study", "minus the reference", "uncertainty", "within it")
    phi_p = next(r for r in rows if r["quantity"] == "phi_p (deg)")
    assert phi_p["sample"] == "SC0B" and phi_p["minus the reference"] == "+2"
    assert float(phi_p["uncertainty"]) == pytest.approx(0.5 * 2.0, abs=0.01)  # one run: CI x sqrt(3 + 1)
    assert phi_p["within it"] == "no"
    assert "commit abcdef1234" in out.read_text()
    assert "its samples so far are SC0B; runs still to do: SC20B, SC20B_r2" in out.read_text()


def test_the_trades_packings_of_the_studys_own_settings_reach_the_page(report, tmp_path):
    """bench/results/trade.json's point whose runs bear this study's settings digest for a sample is
    tabled as the study's measured error; a sample the trade ran at other settings only is named as
    not measured at these."""
    from gsmtools.run_digest import run_digest

    cfg = report["cfg"]
    cell = {"mean": 0.0, "ci95": 0.1}
    reference = {"replicates": 3, "provenance": {"commit": "abcdef1234567"},
                 "rows": [{"sample": "SC0B", "replicates": 3, "phi_p_deg": cell, "phi_c_deg": cell,
                           "eps_v_end_pct": cell, "Z_cs": cell, "a_c_cs": cell, "a_n_cs": cell, "a_t_cs": cell}]}
    point = {"knob": "loading_rate", "level": "the config's", "sample": "SC0B", "runs": 3, "core_s": 475.0,
             "quasi_static": 3, "phi_p_deg_ci95": 1.5, "eps_v_end_ci95": 0.026,
             "diff": {"phi_p_deg": 0.2, "eps_v_end": 1.0}, "within_ci": {"phi_p_deg": True, "eps_v_end": False}}
    other = {**point, "level": "the base's", "sample": "SC10C", "diff": {}, "within_ci": {}}
    trade = {"samples": ["SC0B", "SC10C"], "provenance": {"commit": "fedcba9876543"}, "points": [point, other],
             "rows": [{"knob": "loading_rate", "level": "the config's", "sample": "SC0B",
                       "run": f"SC0B-{run_digest(cfg, 'SC0B')[:12]}"},
                      {"knob": "loading_rate", "level": "the base's", "sample": "SC10C", "run": "SC10C-0123456789ab"}]}
    for name, data in (("reference", reference), ("trade", trade)):
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    out = tmp_path / "index.html"
    study = report["out"].parents[1]
    write_report(cfg, report["paths"], [study / "clumps" / "cobble.h5"], report["figures"],
                 study / "tables" / "study.csv", out, [tmp_path / "reference.json", tmp_path / "trade.json"])
    markup = out.read_text()
    rows = Page(markup).table("sample", "quantity", "mean minus the reference", "95 % CI", "packings",
                              "within the band")
    assert [(r["sample"], r["quantity"], r["mean minus the reference"], r["95 % CI"], r["packings"],
             r["within the band"]) for r in rows] == [("SC0B", "phi_p (deg)", "+0.2", "1.5", "3", "yes"),
                                                      ("SC0B", "eps_v end (%)", "+1", "2.6", "3", "no")]
    assert "commit fedcba9876" in markup and "SC0B 475 core-s a run, 3 of 3 quasi-static" in markup
    assert "SC10C: run by the trade at other settings only" in markup
