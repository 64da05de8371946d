"""`gsm pack` and `gsm shear` run a DEM stage by hand exactly as the rules do, and refuse bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from gsmtools.dem.runfile import read_final_state

from cli_run import files_in
from dem_stage import history

pytestmark = pytest.mark.slow


@pytest.fixture
def tiny_config(tmp_path, repo_root, tiny_stage):
    """The demo config with the tiny stage's dem knobs (short shearing)."""
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    cfg["dem"] = tiny_stage.dem
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_shear_verb_gives_the_rules_run(gsm, tmp_path, tiny_stage, tiny_config, sheared):
    out = tmp_path / "shear.h5"
    status, err = gsm("shear", tiny_stage.pack, "--sample", tiny_stage.folder / "sample.h5", "--out", out,
                      "--config", tiny_config)
    assert status == 0, err
    assert json.loads(out.with_suffix(".json").read_text()) == json.loads(tiny_stage.shear_params.read_text())
    mine = history(out)
    for key, values in sheared.items():
        np.testing.assert_array_equal(mine[key], values, err_msg=key)
    assert files_in(tmp_path) == {"shear.h5", "shear.json", "config.yaml"}  # no checkpoint, no LAMMPS inputs


def test_pack_verb_gives_the_rules_packing(gsm, tmp_path, tiny_stage, tiny_config):
    out = tmp_path / "pack.h5"
    status, err = gsm("pack", tiny_stage.folder / "sample.h5", "--out", out, "--config", tiny_config)
    assert status == 0, err
    (mine, _), (theirs, _) = read_final_state(out), read_final_state(tiny_stage.pack)
    assert mine.walls == theirs.walls
    for key in ("x", "y", "vx", "vy", "omega"):
        np.testing.assert_array_equal(mine.atoms[key], theirs.atoms[key], err_msg=key)


def test_shear_without_its_sample_is_refused(gsm, tmp_path, tiny_stage, tiny_config):
    pack = tmp_path / "pack.h5"
    pack.write_bytes(tiny_stage.pack.read_bytes())
    status, err = gsm("shear", pack, "--out", tmp_path / "shear.h5", "--config", tiny_config)
    assert status == 2 and "--sample" in err and str(tmp_path / "sample.h5") in err
    assert files_in(tmp_path) == {"pack.h5", "config.yaml"}


def test_a_failed_stage_names_its_status_and_leaves_no_run_file(gsm, tmp_path, tiny_stage, tiny_config):
    bad = tmp_path / "pack.h5"
    bad.write_bytes(b"not an HDF5 file")
    status, err = gsm("shear", bad, "--sample", tiny_stage.folder / "sample.h5", "--out", tmp_path / "shear.h5",
                      "--config", tiny_config)
    assert status == 2 and "exit status 1" in err and str(bad) in err
    assert not (tmp_path / "shear.h5").exists()


@pytest.mark.parametrize("ranks", ["0", "two"])
def test_ranks_must_be_a_whole_number(gsm, tmp_path, ranks):
    status, err = gsm("pack", tmp_path / "sample.h5", "--out", tmp_path / "pack.h5", "--ranks", ranks)
    assert status == 2 and "--ranks" in err
