"""Replicates: Student-t intervals, grouping by sample, the table's means and intervals."""

import csv
import dataclasses

import numpy as np
import pytest

from gsmtools.analysis.replicates import group_replicates, t_interval
from gsmtools.analysis.series import SampleSeries
from gsmtools.analysis.table import write_table
from gsmtools.config import replicate_runs, run_sample


def series(sample: str, replicate: int, phi_c: float, qs: float = 1.0, shift: float = 0.0) -> SampleSeries:
    strain = np.linspace(0.0, 0.3, 31)
    frames = {"axial_strain": strain + shift, "friction_angle": phi_c * np.ones(31)}
    summary = {"phi_c": phi_c, "qs_quasi_static": qs}
    return SampleSeries(sample=sample, replicate=replicate, coarse="ballast", sand_content_percent=10.0,
                        frames=frames, history={"axial_strain": strain}, summary=summary, run={}, settings={})


def test_t_interval_is_students():
    # three values 1, 2, 3: mean 2, s = 1, t(0.975, 2) = 4.302653: half width 4.302653 / sqrt(3)
    mean, half = t_interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and half == pytest.approx(4.302653 / np.sqrt(3), rel=1e-6)
    assert np.isnan(t_interval([5.0])[1]) and t_interval([5.0, np.nan])[0] == 5.0
    assert np.isnan(t_interval([])[0])


def test_replicates_group_by_sample_with_their_mean_and_interval():
    runs = [series("SC10B", k, phi) for k, phi in ((2, 31.0), (1, 30.0), (3, 32.0))] + [series("SC0B", 1, 28.0)]
    groups = group_replicates(runs)
    assert [g.sample for g in groups] == ["SC0B", "SC10B"] and [g.n for g in groups] == [1, 3]
    b = groups[1]
    assert [r.replicate for r in b.runs] == [1, 2, 3]
    assert b.summary("phi_c") == pytest.approx((31.0, 4.302653 / np.sqrt(3)), rel=1e-6)
    x, mean, half = b.curve("friction_angle")
    np.testing.assert_allclose(mean, 31.0) and np.testing.assert_allclose(half, 4.302653 / np.sqrt(3), rtol=1e-6)
    with pytest.raises(ValueError, match="repeat"):
        group_replicates([series("A", 1, 1.0), series("A", 1, 2.0)])
    with pytest.raises(ValueError, match="differ"):
        group_replicates([series("A", 1, 1.0), dataclasses.replace(series("A", 2, 1.0), sand_content_percent=20.0)])


def test_the_table_gives_means_intervals_and_marks_what_is_not_quasi_static(tmp_path):
    runs = [series("SC10B", 1, 30.0), series("SC10B", 2, 32.0, qs=0.0), series("SC0B", 1, 28.0)]
    write_table(runs, tmp_path / "t.csv", tmp_path / "t.md")
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = {r["sample"]: r for r in csv.DictReader(fh)}
    assert float(rows["SC10B"]["phi_c_deg"]) == 31.0 and rows["SC10B"]["replicates"] == "2"
    assert float(rows["SC10B"]["phi_c_deg_ci95"]) == pytest.approx(12.7062 * np.sqrt(2) / np.sqrt(2), rel=1e-4)
    assert rows["SC10B"]["quasi_static"] == "1" and rows["SC0B"]["quasi_static"] == "1"
    text = (tmp_path / "t.md").read_text()
    assert "| SC10B * |" in text and "31.0 ± 12.7" in text and "SC10B (1 of 2 replicates)" in text


def test_replicate_runs_keep_replicate_1_and_its_seed_name():
    cfg = {"study": {"replicates": 3}, "samples": {"SC0B": {}, "SC10B": {}}}
    runs = replicate_runs(cfg)
    assert runs == ["SC0B", "SC0B_r2", "SC0B_r3", "SC10B", "SC10B_r2", "SC10B_r3"]
    assert [run_sample(r) for r in runs[:3]] == [("SC0B", 1), ("SC0B", 2), ("SC0B", 3)]
    assert replicate_runs({"study": {}, "samples": {"A": {}}}) == ["A"]
    assert run_sample("my_r1") == ("my_r1", 1)  # _r1 is no replicate name: replicate 1 is the sample's own
