"""The schema types, ranges and closes every knob; errors name the key."""

import copy

import pytest
import yaml

from gsmtools.config import (
    ConfigError,
    default_config_path,
    derived_seed,
    load_config,
    load_schema,
    sample_dem,
    sand_material,
    validate_config,
)
from gsmtools.dem.timestep import inertial_number


def _set(cfg, dotted, value):
    keys = dotted.split(".")
    node = cfg
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("dem.kn_particle_N_m", -5.0, "dem.kn_particle_N_m"),
        ("samples.SC10B.sand_content_percent", 140, "samples.SC10B.sand_content_percent"),
        ("shapes.ai_harmonics", "ten", "shapes.ai_harmonics"),
        ("shapes.ai_harmonics", True, "shapes.ai_harmonics"),
        ("dem.local_damping", 1.0, "dem.local_damping"),
        ("dem.local_damping", -0.1, "dem.local_damping"),
        ("dem.contact_damping_ratio", 1.0, "dem.contact_damping_ratio"),
        ("study.replicates", 0, "study.replicates"),
        ("dem.axial_strain_rate_per_s", 5.0, "dem.axial_strain_rate_per_s"),  # I = 4.3e-3 > 1e-3
        ("dem.shearing_fines_mass_scaling", "yes", "dem.shearing_fines_mass_scaling"),
        ("materials.ballast.class", "rock", "one of 'coarse', 'sand'"),
        ("materials.sand.scenes.count", 0, "materials.sand.scenes.count"),
        ("dem.scale", "huge", "'demo', 'paper'"),
        ("study.name", "demo; shell rm -rf /", "study.name"),
        ("clumps.max_ei_error_coarse", 0.0, "clumps.max_ei_error_coarse"),
        ("clumps.max_hausdorff_sand", 0.001, "clumps.max_hausdorff_sand"),  # below the measure's resolution
        ("clumps.max_hausdorff_coarse", 0.8, "clumps.max_hausdorff_coarse"),
        ("clumps.min_area_iou_sand", 1.0, "clumps.min_area_iou_sand"),
        ("clumps.sand_as_discs", "no", "clumps.sand_as_discs"),
        ("clumps.max_discs", 0, "clumps.max_discs"),
    ],
)
def test_bad_value_names_key(demo_config, key, value, needle):
    _set(demo_config, key, value)
    with pytest.raises(ConfigError, match="invalid config") as info:
        validate_config(demo_config)
    assert needle in str(info.value)


def test_a_sample_may_not_take_a_replicate_name(demo_config):
    demo_config["samples"]["SC0B_r2"] = dict(demo_config["samples"]["SC0B"])
    with pytest.raises(ConfigError, match="SC0B_r2"):
        validate_config(demo_config)


def test_a_rate_above_the_quasi_static_limit_names_the_rate_that_would_do(demo_config):
    demo_config["dem"]["axial_strain_rate_per_s"] = 5.0
    with pytest.raises(ConfigError, match=r"I = rate d sqrt\(rho / p\) = 4.28e-03.*at most 1.17 /s"):
        validate_config(demo_config)


def test_unknown_key_is_refused_with_allowed_keys(demo_config):
    demo_config["dem"]["kn_partcle_N_m"] = 1e8  # a typo
    with pytest.raises(ConfigError) as info:
        validate_config(demo_config)
    assert "'kn_partcle_N_m'" in str(info.value) and "kn_particle_N_m" in str(info.value)


def test_every_numeric_knob_is_ranged_and_has_a_unit():
    """Each number or integer in the schema has bounds and a description (its unit)."""
    schema = load_schema()
    unranged = []

    def walk(node, path):
        if isinstance(node, dict):
            if node.get("type") in ("number", "integer"):
                has_lo = "minimum" in node or "exclusiveMinimum" in node
                has_hi = "maximum" in node or "exclusiveMaximum" in node
                if not (has_lo and has_hi and node.get("description")):
                    unranged.append(path)
            for k, v in node.items():
                walk(v, f"{path}.{k}")

    walk(schema, "")
    assert unranged == []


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("dem.fine_size_m", 0.01, "dem.fine_size_m"),
        ("shapes.ai_harmonics", 200, "shapes.ai_harmonics"),
        ("samples.SC0B.coarse", "cobble", None),  # allowed: cobble is a material
        ("samples.SC0B.coarse", "sand", "material 'sand' is of class sand"),
        ("materials.cobble.class", "sand", "['cobble', 'sand'] are all of class sand"),
        ("dem.output_strain_interval", 0.5, "dem.output_strain_interval"),
        ("recognition.grains.overlap_px", 200, "recognition.grains.overlap_px"),
        ("recognition.grains.tile_px", 400, "recognition.grains.tile_px"),
        ("recognition.grains.synthetic.size_mm", [60.0, 18.0], "recognition.grains.synthetic.size_mm"),
    ],
)
def test_cross_key_rules(demo_config, key, value, needle):
    _set(demo_config, key, value)
    if needle is None:
        validate_config(demo_config)
        return
    with pytest.raises(ConfigError) as info:
        validate_config(demo_config)
    assert needle in str(info.value)


def test_sample_needs_its_coarse_material(demo_config):
    del demo_config["materials"]["cobble"]
    with pytest.raises(ConfigError, match="samples.SC0C.coarse"):
        validate_config(demo_config)


def test_the_sand_is_the_material_of_class_sand(demo_config):
    """Samples take their fines from the material the config gives class sand; none, and SC > 0 is refused."""
    assert sand_material(demo_config) == "sand"
    demo_config["materials"]["sand"]["class"] = "coarse"
    assert sand_material(demo_config) is None
    with pytest.raises(ConfigError, match="samples.SC10B.sand_content_percent.*class sand"):
        validate_config(demo_config)


def test_load_config_names_the_file(tmp_path, demo_config):
    bad = copy.deepcopy(demo_config)
    bad["dem"]["timestep_factor"] = 3.0
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match=r"(?s)bad\.yaml.*dem\.timestep_factor"):
        load_config(path)
    path.write_text("study: [unclosed")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(path)


def test_derived_seeds_are_stable_and_distinct(demo_config):
    a = derived_seed(demo_config, "scenes", "ballast")
    assert a == derived_seed(copy.deepcopy(demo_config), "scenes", "ballast")
    assert a != derived_seed(demo_config, "scenes", "cobble")
    demo_config["study"]["seed"] += 1
    assert a != derived_seed(demo_config, "scenes", "ballast")


def test_schema_file_in_config_folder_is_the_package_schema(repo_root):
    assert yaml.safe_load((repo_root / "config" / "schema.yaml").read_text()) == load_schema()


def test_grain_training_sets_are_checked(demo_config):
    """A scale <= 0, a set with two scales or none, a COCO set without its file: each named by its key."""
    sets = demo_config["recognition"]["grains"]["sets"]
    sets[1]["mm_per_px"] = 0.0
    with pytest.raises(ConfigError, match=r"recognition\.grains\.sets\.1\.mm_per_px"):
        validate_config(demo_config)
    sets[1]["mm_per_px"] = 1.0
    sets[1]["mm_per_px_csv"] = "scales.csv"
    with pytest.raises(ConfigError, match=r"recognition\.grains\.sets\.1': give the scale"):
        validate_config(demo_config)
    del sets[1]["mm_per_px_csv"], sets[1]["coco"]
    with pytest.raises(ConfigError, match=r"recognition\.grains\.sets\.1\.coco'"):
        validate_config(demo_config)


def test_study_config_in_config_folder_is_the_packaged_default(repo_root):
    """config/config.yaml links to the package's copy, so `gsm` outside the repository reads the same demo study."""
    assert (repo_root / "config" / "config.yaml").resolve() == default_config_path().resolve()


def test_sweeps_expand_into_samples_named_as_the_paper_names_them(demo_config):
    demo_config["sweeps"] = {
        "sand": {"coarse": ["ballast", "cobble"], "sand_content_percent": {"from": 0, "to": 40, "step": 5}},
        "mu": {"coarse": ["cobble"], "sand_content_percent": [20], "dem": {"friction_shearing": [0.3, 0.7]}},
    }
    cfg = validate_config(demo_config)
    new = [name for name in cfg["samples"] if name not in demo_config["samples"]]
    assert new == [f"SC{sc}{m}" for m in "BC" for sc in (5, 15, 25, 35, 40)] + [
        "SC20C-friction_shearing-0p3", "SC20C-friction_shearing-0p7"]  # 0-40 % by 5: 0, 10, 20, 30 exist
    assert cfg["samples"]["SC25B"] == {"coarse": "ballast", "sand_content_percent": 25.0}
    assert cfg["samples"]["SC30B"] == demo_config["samples"]["SC30B"]  # the demo's sample kept as it is
    assert sample_dem(cfg, "SC20C-friction_shearing-0p7")["friction_shearing"] == 0.7
    assert sample_dem(cfg, "SC20C")["friction_shearing"] == demo_config["dem"]["friction_shearing"]
    assert validate_config(cfg)["samples"] == cfg["samples"]  # validating the expanded config again changes nothing


@pytest.mark.parametrize(("change", "needle"), [
    ({"sweeps": {"s": {"coarse": ["cobble"], "sand_content_percent": {"from": 10, "to": 0, "step": 5}}}},
     "'sweeps.s': 0 samples"),
    ({"sweeps": {"s": {"coarse": ["cobble"], "sand_content_percent": {"from": 0, "to": 100, "step": 0.01}}}},
     "'sweeps.s': 10001 samples"),
    ({"sweeps": {"s": {"coarse": ["cobble"], "sand_content_percent": [10], "dem": {"friction_shearing": [-1]}}}},
     "samples.SC10C-friction_shearing-m1.dem.friction_shearing"),
    ({"samples": {"X": {"coarse": "cobble", "sand_content_percent": 10, "dem": {"boxes": {}}}}},
     "'samples.X.dem': ['boxes'] make the sample"),
    ({"samples": {"X": {"coarse": "cobble", "sand_content_percent": 10, "dem": {"frction_shearing": 0.3}}}},
     "under samples.X.dem"),
])
def test_bad_sweeps_and_sample_values_name_their_key(demo_config, change, needle):
    for section, value in change.items():
        demo_config[section] = {**demo_config.get(section, {}), **value}
    with pytest.raises(ConfigError) as info:
        validate_config(demo_config)
    assert needle in str(info.value)


def test_a_sweep_may_not_redefine_a_sample(demo_config):
    demo_config["samples"]["SC5C"] = {"coarse": "ballast", "sand_content_percent": 5}
    demo_config["sweeps"] = {"s": {"coarse": ["cobble"], "sand_content_percent": [5]}}
    with pytest.raises(ConfigError, match="it makes sample SC5C, which samples holds with other values"):
        validate_config(demo_config)


def test_the_reference_is_the_demo_with_only_its_stated_knobs_changed(repo_root):
    """config/reference.yaml (issue 13's converged reference) differs from the demo in the knobs its
    header names and nothing else, so the trade curves measure those knobs and no hidden change."""
    demo = load_config(repo_root / "config" / "config.yaml")
    ref = load_config(repo_root / "config" / "reference.yaml")
    assert ref["study"] == {**demo["study"], "name": "reference", "replicates": 3}
    assert ref["samples"] == {k: demo["samples"][k] for k in ("SC0B", "SC20B", "SC0C", "SC20C")}
    assert ref["clumps"] == {**demo["clumps"], "sand_as_discs": False, "max_ei_error_coarse": 0.02,
                             "max_hausdorff_coarse": 0.035, "min_area_iou_coarse": 0.93, "max_ei_error_sand": 0.02,
                             "max_hausdorff_sand": 0.035, "min_area_iou_sand": 0.93}
    assert ref["dem"] == {**demo["dem"], "axial_strain_rate_per_s": 0.117, "timestep_factor": 0.15}
    assert inertial_number(0.117, demo["dem"]["coarse_size_m"], demo["dem"]["density_kg_m3"],
                           demo["dem"]["confining_stress_Pa"]) == pytest.approx(1.0e-4, rel=0.01)
    rest = set(demo) - {"study", "samples", "clumps", "dem"}
    assert {k: ref[k] for k in rest} == {k: demo[k] for k in rest}


def test_the_accurate_preset_is_the_reference_settings_on_the_demo_samples(repo_root):
    """config/accurate.yaml (issue 13's preset): the reference's physics, the demo's eight samples, one packing."""
    demo = load_config(repo_root / "config" / "config.yaml")
    ref = load_config(repo_root / "config" / "reference.yaml")
    acc = load_config(repo_root / "config" / "accurate.yaml")
    assert acc["study"] == {**ref["study"], "name": "accurate", "replicates": 1}
    # the demo's samples, none with a rate of its own: every sample at the reference's I = 1e-4
    assert acc["samples"] == {k: {f: v for f, v in s.items() if f != "dem"} for k, s in demo["samples"].items()}
    assert not any("dem" in s for s in acc["samples"].values())
    rest = set(ref) - {"study", "samples"}
    assert {k: acc[k] for k in rest} == {k: ref[k] for k in rest}


@pytest.mark.parametrize("preset", ["config.yaml", "accurate.yaml", "paper.yaml", "reference.yaml"])
def test_every_preset_keeps_the_sand_grains_shapes_in_the_dem(repo_root, preset):
    """One-disc sand lowered SC20B's and SC20C's peak by 3.7 and 4.4 deg against the reference
    (bench/results/trade.md, sand_shape): no preset simulates a body class as discs only."""
    from gsmtools.clumps.knobs import clump_knobs

    cfg = load_config(repo_root / "config" / preset)
    assert not any(clump_knobs(cfg["clumps"], cls)["discs_only"] for cls in ("coarse", "sand"))
