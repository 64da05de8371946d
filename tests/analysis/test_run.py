"""The analysis of a real (tiny) run file: stress agreement, series file, table, and bad input."""

import csv
import shutil

import h5py
import numpy as np
import pytest
import yaml

from gsmtools.analysis.frames import RunFileError, read_run
from gsmtools.analysis.run import FRAME_UNITS, AnalysisSettings, analyse_frame, analyse_run
from gsmtools.analysis.series import read_series, write_series
from gsmtools.analysis.table import COLUMNS, write_table
from gsmtools.cli import main


def test_contact_and_wall_stress_agree_on_the_packed_frame(tiny_run):
    """Within 3 % on a quasi-static frame. The tiny run shears at 5 /s (inertial number 4e-3),
    whose frames are not quasi-static (unbalanced-force ratio 0.03-0.08); the packed frame that
    starts it is in equilibrium (ratio below 1e-3), so the agreement is tested there."""
    run = read_run(tiny_run)
    frame = run.frame(0)
    out = analyse_frame(frame, run.params["friction"], 0.9999)
    assert out["unbalanced_force_ratio"] < 1e-3
    assert abs(out["stress_difference_xx"]) < 0.03 and abs(out["stress_difference_yy"]) < 0.03
    # and the walls' stress is the run file's own record of it
    assert out["wall_sigma_xx"] == pytest.approx(200e3, rel=0.05)


def test_analysis_of_a_run_writes_every_series_with_units(tiny_run, tmp_path):
    result = analyse_run(tiny_run, AnalysisSettings(residual_window=0.5))
    path = tmp_path / "T10C.h5"
    write_series(path, "T10C", {"coarse": "cobble", "sand_content_percent": 10}, result, {"residual_window": 0.5})
    series = read_series(path)
    assert set(series.frames) >= set(FRAME_UNITS) - {"volumetric_strain"} | {"axial_strain"}
    with h5py.File(path) as f:
        assert f["frames/sigma_xx"].attrs["unit"] == "Pa" and f["frames/friction_angle"].attrs["unit"] == "deg"
    s = series.summary
    assert 0 < s["phi_c"] <= s["phi_p"] < 60
    assert s["Z_nr_cs"] > s["Z_cs"] > 0  # the sand grains between coarse bodies are rattlers
    assert np.isfinite(s["a_c_cs"]) and s["q_over_p_cs"] > 0
    write_table([series], tmp_path / "t.csv", tmp_path / "t.md")
    with open(tmp_path / "t.csv", newline="") as fh:
        row = next(csv.DictReader(fh))
    assert float(row["phi_c_deg"]) == s["phi_c"]
    assert len(row) == 5 + 2 * len(COLUMNS) and row["replicates"] == "1" and row["phi_c_deg_ci95"] == "nan"
    # the stored tiny run shears at 5 /s: not quasi-static, and the table marks it
    assert row["quasi_static"] == "0" and s["qs_quasi_static"] == 0.0
    text = (tmp_path / "t.md").read_text()
    assert "| T10C * | cobble | 10 | 1 |" in text and "Not quasi-static (marked *): T10C (1 of 1 replicates)" in text


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(RunFileError, match="nowhere.h5"):
        read_run(tmp_path / "nowhere.h5")


@pytest.mark.parametrize("remove, message",
                         [("frames/0001/contacts", r"broken\.h5.*frame /frames/0001 has no contacts"),
                          ("frames", r"broken\.h5.*no frames")])
def test_run_file_lacking_a_part_names_the_file(tiny_run, tmp_path, remove, message):
    broken = tmp_path / "broken.h5"
    shutil.copy(tiny_run, broken)
    with h5py.File(broken, "a") as f:
        del f[remove]
    with pytest.raises(RunFileError, match=message):
        analyse_run(broken, AnalysisSettings())


def test_gsm_analyse_writes_the_analysis_file(tiny_run, tmp_path, repo_root, capsys):
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    cfg["samples"] = {"T10C": {"coarse": "cobble", "sand_content_percent": 10}}
    (tmp_path / "study.yaml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "T10C.h5"
    assert main(["analyse", "T10C", str(tiny_run), "--out", str(out), "--config", str(tmp_path / "study.yaml")]) == 0
    assert read_series(out).sample == "T10C"
    assert main(["analyse", "T10C", str(tmp_path / "none.h5"), "--out", str(out),
                 "--config", str(tmp_path / "study.yaml")]) == 2
    assert "none.h5" in capsys.readouterr().err
