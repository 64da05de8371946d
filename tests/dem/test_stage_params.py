"""Each stage's parameters are typed: packing carries its equilibrium targets, shearing its loading, neither
the other's (no fields padded with zeros)."""

import json

import pytest
import yaml

from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.dem.sample import SampleSpec, generate_sample, write_sample
from gsmtools.dem.stages import PackParams, ShearParams, StageParams

from dem_runs import ELONGATED, ROUND

PACK_ONLY = {"stress_tolerance", "unbalanced_force_ratio", "solid_area_m2", "fast_approach_solid_fraction"}
SHEAR_ONLY = {"axial_strain_rate_per_s", "final_axial_strain", "output_strain_interval", "checkpoint_strain_interval",
              "inertial_number"}


@pytest.fixture(scope="module")
def both(tmp_path_factory, repo_root):
    """The demo config's packing and shearing parameters of a small sample."""
    tmp = tmp_path_factory.mktemp("params")
    write_sample(tmp / "sample.h5", generate_sample(SampleSpec(0.05, 0.1, sand_content=0.1, seed=2), ELONGATED, ROUND))
    dem = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["dem"]
    return {stage: stage_params(stage, dem_knobs(dem, stage), tmp / "sample.h5")[0] for stage in ("pack", "shear")}


def test_each_stage_has_its_own_fields_only(both):
    pack, shear = StageParams.from_dict(both["pack"]), StageParams.from_dict(both["shear"])
    assert isinstance(pack, PackParams) and isinstance(shear, ShearParams)
    assert PACK_ONLY <= set(both["pack"]) and not SHEAR_ONLY & set(both["pack"])
    assert SHEAR_ONLY <= set(both["shear"]) and not PACK_ONLY & set(both["shear"])
    assert pack.friction == 0.0 and shear.friction == 0.5  # the paper: frictionless packing, mu 0.5 shearing
    assert StageParams.from_json(json.dumps(both["shear"])) == shear


def test_a_field_of_the_other_stage_is_refused_by_name(both):
    with pytest.raises(ValueError, match=r"unknown pack parameters \['final_axial_strain'\]"):
        StageParams.from_dict({**both["pack"], "final_axial_strain": 0.3})
    with pytest.raises(TypeError, match="inertial_number"):  # and a missing one by its name too
        ShearParams(**{k: v for k, v in both["shear"].items() if k != "inertial_number"})


@pytest.mark.parametrize(("change", "needle"), [
    ({"stage": "relax"}, "stage must be 'pack' or 'shear'"),
    ({"timestep_s": float("nan")}, "timestep_s must be a finite number"),
    ({"stress_tolerance": -0.01}, "stress_tolerance must not be negative"),
])
def test_bad_values_are_refused(both, change, needle):
    with pytest.raises(ValueError, match=needle):
        StageParams.from_dict({**both["pack"], **change})


def test_the_class_checks_its_stage(both):
    with pytest.raises(ValueError, match="PackParams is for stage 'pack', got 'shear'"):
        PackParams(**{**both["pack"], "stage": "shear"})
