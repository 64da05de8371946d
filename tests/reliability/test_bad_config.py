"""Rows 1-6 of issue 15: a bad config is refused before any work, naming the key (or lines) and what is allowed."""

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from gsmtools.config import (
    MAX_BODIES,
    MAX_CONFIG_VALUES,
    ConfigError,
    estimated_bodies,
    load_config,
    read_yaml,
    validate_config,
)
from gsmtools.dem.sample import SampleSpec, body_counts

from cli_run import files_in

OUTLINES = "contour_id,x,y\na,0,0\na,4,0\na,4,3\na,0,3\n"


def _bad_config(tmp_path: Path, repo_root: Path, old: str, new: str) -> Path:
    """The demo config file with one line changed (text, so that YAML's own spellings such as .nan are tested)."""
    text = (repo_root / "config" / "config.yaml").read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


def _refused_before_work(gsm, tmp_path: Path, config: Path) -> str:
    """`gsm shapes measure` with ``config``: exit status 2, one message, no output written; the message."""
    (tmp_path / "in.csv").write_text(OUTLINES)
    before = files_in(tmp_path)
    status, err = gsm("shapes", "measure", tmp_path / "in.csv", "--out", tmp_path / "out.json", "--config", config)
    assert status == 2
    assert files_in(tmp_path) == before
    assert "Traceback" not in err and err.startswith("gsm shapes measure: error: ")
    return err


@pytest.mark.parametrize(("old", "new", "key", "value"), [
    ("confining_stress_Pa: 2.0e+5", "confining_stress_Pa: .nan", "dem.confining_stress_Pa", "nan"),
    ("confining_stress_Pa: 2.0e+5", "confining_stress_Pa: .inf", "dem.confining_stress_Pa", "inf"),
    ("fine_size_m: 1.5e-3", "fine_size_m: -.inf", "dem.fine_size_m", "-inf"),
])
def test_row1_nan_and_inf_are_refused_naming_the_key(gsm, tmp_path, repo_root, old, new, key, value):
    err = _refused_before_work(gsm, tmp_path, _bad_config(tmp_path, repo_root, old, new))
    assert f"config key '{key}': {value} is not allowed; allowed: a finite number" in err


@pytest.mark.parametrize(("old", "new", "key", "value"), [
    ("mpi_tasks: 1 ", "mpi_tasks: 2.0 ", "dem.mpi_tasks", "2.0"),
    ("scenes: {count: 6,", "scenes: {count: 6.0,", "materials.ballast.scenes.count", "6.0"),
])
def test_row2_integer_keys_refuse_non_integers(gsm, tmp_path, repo_root, old, new, key, value):
    err = _refused_before_work(gsm, tmp_path, _bad_config(tmp_path, repo_root, old, new))
    assert f"config key '{key}': {value} is not allowed; allowed: an integer (no decimal point)" in err


def test_row3_a_key_given_twice_names_both_lines(gsm, tmp_path, repo_root):
    config = _bad_config(tmp_path, repo_root, "  mpi_tasks: 1 ", "  mpi_tasks: 4\n  mpi_tasks: 1 ")
    line = next(i for i, text in enumerate(config.read_text().splitlines(), start=1) if "mpi_tasks: 4" in text)
    err = _refused_before_work(gsm, tmp_path, config)
    assert f"bad.yaml: key 'mpi_tasks' is given twice in one mapping, at lines {line} and {line + 1}" in err


def test_row3_keys_repeated_in_other_mappings_or_by_a_merge_are_fine(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("a: &base {x: 1, y: 2}\nb: {<<: *base, x: 3}\nc: {x: 1}\n")
    assert read_yaml(path) == {"a": {"x": 1, "y": 2}, "b": {"x": 3, "y": 2}, "c": {"x": 1}}


def test_row4_a_box_of_too_many_bodies_is_refused_with_the_count_and_the_limit(gsm, tmp_path, repo_root):
    """A box given in mm instead of m (170 x 340 m): about 1e12 bodies, refused before the sample verb allocates."""
    config = _bad_config(tmp_path, repo_root, "demo: {width_m: 0.17, height_m: 0.34}",
                         "demo: {width_m: 100, height_m: 100}")
    cfg_text = config.read_text().replace("fine_size_m: 1.5e-3", "fine_size_m: 1.5e-5")
    config.write_text(cfg_text)
    before = files_in(tmp_path)
    status, err = gsm("sample", "SC30B", "--coarse", tmp_path / "none.h5", "--out", tmp_path / "s.h5",
                      "--config", config)
    assert status == 2 and files_in(tmp_path) == before
    # 0.8 x 100 m x 100 m of solid, 30 % of it in sand grains of 1.5e-5 m: 0.3 x 8000 / (pi/4 x 2.25e-10) = 1.36e13
    expected = 0.3 * 0.8 * 1e4 / (math.pi / 4 * 1.5e-5**2) + 0.7 * 0.8 * 1e4 / (math.pi / 4 * 7.5e-3**2)
    count = float(re.search(r"'samples\.SC30B': .* about ([0-9.e+]+) bodies", err).group(1))
    assert count == pytest.approx(expected, rel=0.05)
    assert f"more than the {MAX_BODIES:.0e} a sample may hold" in err


def test_row4_the_estimate_is_the_count_a_sample_gets(demo_config):
    """The validation's estimate agrees with the counts gsmtools.dem.sample.body_counts rounds
    (demo: 1,047 to 8,587)."""
    dem = demo_config["dem"]
    box = dem["boxes"][dem["scale"]]
    for name, sample in demo_config["samples"].items():
        spec = SampleSpec(box["width_m"], box["height_m"], dem["coarse_size_m"], dem["fine_size_m"],
                          sample["sand_content_percent"] / 100, dem["density_kg_m3"], dem["packed_solid_fraction"],
                          dem["loose_factor"])
        n_coarse, n_sand = estimated_bodies(demo_config, name)
        exact = body_counts(spec)
        assert abs(n_coarse - exact[0]) <= 0.5 and n_coarse + n_sand == pytest.approx(sum(exact), rel=1e-3)


def _bomb(levels: int = 9) -> str:
    """A "billion laughs": each level lists the one below 10 times; 10**levels strings from 11 lines."""
    lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 10)}]" for k in range(1, levels + 1)]
    return "\n".join(lines) + f"\nstudy: {{name: *l{levels}, seed: 1}}\n"


def test_row5_an_alias_bomb_is_refused_with_a_short_message(gsm, tmp_path):
    """10**9 strings if expanded: walking them (validating, printing) would take hours and GBs; refused on reading."""
    config = tmp_path / "bomb.yaml"
    config.write_text(_bomb())
    err = _refused_before_work(gsm, tmp_path, config)
    assert f"bomb.yaml expands to more than {MAX_CONFIG_VALUES} values" in err
    assert len(err) < 400
    config.write_text("study: &a {name: x, seed: 1, again: [*a]}\n")
    assert "contains itself" in _refused_before_work(gsm, tmp_path, config)


def test_row5_an_expanded_config_given_as_data_is_refused_too(demo_config):
    """What Snakemake hands over has the aliases already resolved into shared parts: counted, not walked."""
    demo_config["recognition"]["unet"]["photometric_materials"] = yaml.safe_load(_bomb())["l9"]
    with pytest.raises(ConfigError, match="the config expands to more than"):
        validate_config(demo_config)


def test_row5_a_long_value_is_cut_short_in_the_message(demo_config):
    demo_config["study"]["name"] = "x" * 100_000
    with pytest.raises(ConfigError) as info:
        validate_config(demo_config)
    assert "config key 'study.name'" in str(info.value) and len(str(info.value)) < 300


SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


@pytest.mark.workflow
@pytest.mark.slow
def test_row6_config_values_without_configfile_overlay_the_demo_study(tmp_path, repo_root):
    """`snakemake --config 'dem={mpi_tasks: 3}'`: the demo's eight samples, each DEM stage on 3 ranks.

    Snakemake reads nested --config values as strings ('3'); they are typed as a config file would
    type them, else validation would refuse the value.
    """
    cmd = [SNAKEMAKE, "--snakefile", str(repo_root / "Snakefile"), "--directory", str(tmp_path), "--cores", "1", "-n",
           "--config", "dem={mpi_tasks: 3}"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    text = out.stdout + out.stderr
    demo = load_config(repo_root / "config" / "config.yaml")
    assert re.search(rf"^sample\s+{len(demo['samples'])}\s*$", text, flags=re.MULTILINE)
    tasks = re.findall(r"tasks=(\d+)", text)
    assert len(tasks) == 2 * len(demo["samples"]) and set(tasks) == {"3"}  # pack and shear of every sample
    assert not (tmp_path / "results").exists()


@pytest.mark.workflow
@pytest.mark.slow
def test_row3_snakemake_refuses_a_key_given_twice_in_its_configfile(tmp_path, repo_root):
    """Snakemake reads the --configfile itself (the last key wins); common.smk reads the file again, strictly."""
    config = _bad_config(tmp_path, repo_root, "  mpi_tasks: 1 ", "  mpi_tasks: 4\n  mpi_tasks: 1 ")
    cmd = [SNAKEMAKE, "--snakefile", str(repo_root / "Snakefile"), "--directory", str(tmp_path), "--cores", "1", "-n",
           "--configfile", str(config)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode != 0
    assert "key 'mpi_tasks' is given twice in one mapping" in out.stdout + out.stderr
    assert not (tmp_path / "results").exists()
