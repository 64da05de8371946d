"""The extremes of DESIGN.md section 8: each packs to the target and shears without blowing up.

A small sample (3 cm x 6 cm) per case, packed and then sheared to 1 % axial strain at a
quasi-static 1 /s. Every case must pack within the stress tolerance and the unbalanced-force
ratio of the config, and shear to the final strain with finite wall stresses and its lateral
walls held to the target on average (a blown-up or lost-atom run stops the driver with an
error, which fails the case).
"""

import json

import h5py
import numpy as np
import pytest
import yaml

from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.dem.sample import BodyTemplates, SampleSpec, generate_sample, write_sample

from dem_runs import ELONGATED, ROUND, driver

pytestmark = pytest.mark.slow

NEEDLE = BodyTemplates(  # five discs in a row: EI about 0.25
    xyr=[np.array([[x, 0.0, 0.13] for x in (-0.4, -0.2, 0.0, 0.2, 0.4)])],
    polar_moment=np.array([0.45]), number=np.array([0]))

CASES = {
    "stiffest contacts (100x Table 2)": ({"kn_particle_N_m": 1e10, "kn_wall_N_m": 1e11}, {}, ELONGATED),
    "smallest sand (0.1 of the gravel)": ({}, {"fine_size_m": 0.75e-3, "sand_content": 0.2}, ELONGATED),
    "no friction": ({"friction_shearing": 0.0}, {}, ELONGATED),
    "high friction (2.0, walls 0.5)": ({"friction_shearing": 2.0, "wall_friction_shearing": 0.5}, {}, ELONGATED),
    "very elongated bodies (EI 0.25)": ({}, {}, NEEDLE),
    "largest timestep (factor 0.35)": ({"timestep_factor": 0.35}, {}, ELONGATED),
}


@pytest.mark.parametrize("case", list(CASES))
def test_extreme_packs_and_shears(case, tmp_path, repo_root):
    knobs, spec_extra, coarse = CASES[case]
    dem = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["dem"]
    dem.update(final_axial_strain=0.01, output_strain_interval=0.005, checkpoint_strain_interval=0.005,
               axial_strain_rate_per_s=1.0, **knobs)
    spec = SampleSpec(width_m=0.03, height_m=0.06, **{"sand_content": 0.1, "seed": 5, **spec_extra})
    write_sample(tmp_path / "sample.h5", generate_sample(spec, coarse, ROUND))
    for stage in ("pack", "shear"):
        params, _ = stage_params(stage, dem_knobs(dem, stage), tmp_path / "sample.h5")
        (tmp_path / f"{stage}.json").write_text(json.dumps(params))
    for stage, start in (("pack", "sample.h5"), ("shear", "pack.h5")):
        out = driver(stage, tmp_path / start, tmp_path / f"{stage}.h5", tmp_path / f"{stage}.json", tmp_path / "ck")
        assert out.returncode == 0, f"{case}, {stage}: {out.stderr[-2000:]}"
    target = dem["confining_stress_Pa"]
    with h5py.File(tmp_path / "pack.h5") as f:
        packed = json.loads(f.attrs["summary"])
    assert packed["worst_wall_deviation"] <= dem["stress_tolerance"]
    assert packed["unbalanced_force_ratio"] <= dem["unbalanced_force_ratio"]
    with h5py.File(tmp_path / "shear.h5") as f:
        strain, stress = f["history/axial_strain"][...], f["history/wall_stress"][...]
    assert strain[-1] >= dem["final_axial_strain"] - 1e-9 and np.isfinite(stress).all()
    settled = strain >= 0.005
    assert abs(stress[settled, :2].mean() / target - 1.0) < 0.1


def test_too_large_a_timestep_never_settles_and_says_so(tmp_path, repo_root):
    """At half the critical timestep nothing blows up, but the integration noise keeps the
    unbalanced-force ratio near 7e-2: packing stops at its step limit naming dem.timestep_factor."""
    dem = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["dem"]
    dem.update(timestep_factor=0.5, max_stage_steps=100_000)
    write_sample(tmp_path / "sample.h5", generate_sample(SampleSpec(width_m=0.03, height_m=0.06, sand_content=0.1,
                                                                    seed=5), ELONGATED, ROUND))
    params, _ = stage_params("pack", dem_knobs(dem, "pack"), tmp_path / "sample.h5")
    (tmp_path / "pack.json").write_text(json.dumps(params))
    out = driver("pack", tmp_path / "sample.h5", tmp_path / "pack.h5", tmp_path / "pack.json", tmp_path / "ck")
    assert out.returncode != 0 and "dem.timestep_factor" in out.stderr
    assert not (tmp_path / "pack.h5").exists()
