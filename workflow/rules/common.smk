# Config validation and the input functions of every rule.

from snakemake.exceptions import WorkflowError

from gsmtools.config import ConfigError, derived_seed, validate_config

try:
    validate_config(config)
except ConfigError as exc:
    raise WorkflowError(f"{exc}\nFix the value in config/config.yaml (or in the --configfile you gave).") from None

MATERIALS = list(config["materials"])


wildcard_constraints:
    material="|".join(MATERIALS),


def get_material(wildcards):
    """Config of one material: its library name, class, scene settings and shape model."""
    return config["materials"][wildcards.material]


def get_scene_seed(wildcards):
    """Seed of the synthetic scenes of one material, derived from the study seed."""
    return derived_seed(config, "scenes", wildcards.material)


def get_library_name(wildcards):
    """The paper's name of a material's library: L_B, L_C or L_F."""
    return config["materials"][wildcards.material]["library"]


def get_libraries(wildcards):
    """Every shape library of the study."""
    return expand("results/library/{material}.h5", material=MATERIALS)


def get_final_outputs():
    """What `snakemake` builds by default: the libraries, their sheets and Fig. 11."""
    return [
        *expand("results/library/{material}.h5", material=MATERIALS),
        *expand("results/figures/library_{material}.png", material=MATERIALS),
        *expand("results/scenes/{material}_preview.png", material=MATERIALS),
        "results/figures/fig11_shape_indexes.png",
        "results/library/stats.json",
    ]
