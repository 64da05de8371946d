"""Rows 7, 8 and 16 of issue 15: numeric options are checked by the parser; any failure is one message, status 2."""

import pytest

from cli_run import files_in


@pytest.mark.parametrize("value", ["0", "nan", "-1", "inf", "-0.0", "1e-400", "one"])
def test_row7_8_mm_per_px_must_be_positive_and_finite(gsm, tmp_path, repo_root, value):
    """0 crashed in OpenCV (rc 1); -1 wrote negative coordinates and exited 0. 1e-400 is 0.0 as a float."""
    (tmp_path / "photos").mkdir()
    before = files_in(tmp_path)
    status, err = gsm("recognise", tmp_path / "photos", f"--mm-per-px={value}", "--out", tmp_path / "c.h5",
                      "--config", repo_root / "config" / "config.yaml")
    assert status == 2
    assert "argument --mm-per-px" in err and value in err and "Traceback" not in err
    assert files_in(tmp_path) == before


@pytest.mark.parametrize(("args", "option"), [
    (["--mm-per-px", "0.4", "--score-threshold", "1.5"], "--score-threshold"),
    (["--mm-per-px", "0.4", "--score-threshold", "nan"], "--score-threshold"),
    (["--mm-per-px", "0.4", "--size-mm", "0", "63"], "--size-mm"),
    (["--mm-per-px", "0.4", "--size-mm", "6.3", "inf"], "--size-mm"),
])
def test_row7_8_other_numeric_options_of_recognise(gsm, tmp_path, repo_root, args, option):
    (tmp_path / "photos").mkdir()
    status, err = gsm("recognise", tmp_path / "photos", *args, "--out", tmp_path / "c.h5",
                      "--config", repo_root / "config" / "config.yaml")
    assert status == 2 and f"argument {option}" in err
    assert not (tmp_path / "c.h5").exists()


@pytest.mark.parametrize("bins", ["0", "-3", "2.5", "nan"])
def test_row7_8_library_stats_bins(gsm, tmp_path, bins):
    status, err = gsm("library", "stats", tmp_path / "lib.h5", "--bins", bins, "--png", tmp_path / "f.png",
                      "--json", tmp_path / "s.json")
    assert status == 2 and "argument --bins" in err
    assert files_in(tmp_path) == set()


def test_row16_an_unexpected_exception_is_one_message_with_status_2(gsm, tmp_path, monkeypatch):
    """Any exception in a verb: one line naming the verb, the exception's type and message, and GSM_DEBUG."""
    import gsmtools.pipeline

    def broken(*args, **kwargs):
        raise KeyError("records")

    monkeypatch.setattr(gsmtools.pipeline, "make_library_stats", broken)
    args = ("library", "stats", tmp_path / "lib.h5", "--png", tmp_path / "f.png", "--json", tmp_path / "s.json")
    status, err = gsm(*args)
    assert status == 2
    assert err.strip().splitlines() == [err.strip()]  # one line, no traceback
    assert err.startswith("gsm library stats: unexpected error: KeyError: 'records'; rerun with GSM_DEBUG=1")
    monkeypatch.setenv("GSM_DEBUG", "1")
    with pytest.raises(KeyError, match="records"):
        gsm(*args)
    assert files_in(tmp_path) == set()


def test_row16_known_errors_name_the_verb(gsm, tmp_path):
    status, err = gsm("library", "query", tmp_path / "missing.h5")
    assert status == 2 and err.startswith("gsm library query: error: ") and "missing.h5 does not exist" in err
