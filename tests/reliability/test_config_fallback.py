"""`gsm` outside a study folder: verbs fall back to the packaged demo config and say which config they used."""

import pytest
import yaml

from gsmtools.config import default_config_path

from cli_run import files_in


@pytest.fixture
def elsewhere(tmp_path, monkeypatch):
    """An empty working folder that is not a study (no config/config.yaml)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_validate_outside_a_study_uses_the_packaged_config(gsm, elsewhere):
    status, _ = gsm("config", "validate")
    assert status == 0
    assert f"{default_config_path()}: valid (3 materials, 8 samples)" in gsm.out


def test_init_writes_the_demo_config_and_then_the_folder_is_a_study(gsm, elsewhere):
    status, _ = gsm("config", "init")
    assert status == 0
    written = elsewhere / "config" / "config.yaml"
    assert yaml.safe_load(written.read_text()) == yaml.safe_load(default_config_path().read_text())
    status, _ = gsm("config", "validate")
    assert status == 0 and gsm.out.startswith("config/config.yaml: valid")


def test_init_does_not_overwrite(gsm, elsewhere):
    mine = elsewhere / "mine.yaml"
    mine.write_text("study: {name: mine}\n")
    status, err = gsm("config", "init", mine)
    assert status == 2 and "mine.yaml exists" in err
    assert mine.read_text() == "study: {name: mine}\n"


def test_a_verb_names_the_config_it_fell_back_to(gsm, elsewhere):
    """`gsm recognise` outside the repository failed with 'config/config.yaml does not exist' (issue 16, item 9)."""
    (elsewhere / "photos").mkdir()
    status, err = gsm("recognise", elsewhere / "photos", "--mm-per-px", "0.4", "--out", elsewhere / "c.h5")
    assert f"gsm: config {default_config_path()}" in err
    assert status == 2 and "photos" in err and "does not exist" not in err  # an empty folder: its own error
    assert files_in(elsewhere) == set()


def test_the_study_folder_config_wins_over_the_packaged_one(gsm, elsewhere):
    cfg = yaml.safe_load(default_config_path().read_text())
    cfg["samples"]["SC10B"]["sand_content_percent"] = 140
    (elsewhere / "config").mkdir()
    (elsewhere / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
    status, err = gsm("scenes", "generate", "--material", "ballast", "--out", elsewhere / "s.h5")
    assert status == 2 and "config/config.yaml" in err and "samples.SC10B.sand_content_percent" in err
