# Config validation and the input functions of every rule.

from snakemake.exceptions import WorkflowError
from snakemake.settings.types import DeploymentMethod

import sys
from pathlib import Path

from snakemake.utils import update_config

from gsmtools.config import (
    ConfigError,
    derived_seed,
    read_yaml,
    replicate_runs,
    run_sample,
    sample_dem,
    sand_material,
    typed_overrides,
    validate_config,
)
from gsmtools.dem.lammps_env import mpirun
from gsmtools.dem.params import dem_knobs
from gsmtools.clumps.knobs import clump_knobs
from gsmtools.report.names import STUDY_FIGURES
from gsmtools.recognition import shipped_weights

try:
    # what Snakemake's own reading lets through: a key given twice, alias bombs
    for path in workflow.configfiles:
        read_yaml(path)
    # --config 'dem={mpi_tasks: 2}': 2, not '2'
    update_config(config, typed_overrides(workflow.config_settings.config))
    # validated, with the samples of every sweep added (gsmtools.config.validate_config)
    config.update(validate_config(config))
except ConfigError as exc:
    raise WorkflowError(
        f"{exc}\nFix the value in config/config.yaml (or in the --configfile or --config you gave)."
    ) from None

MATERIALS = list(config["materials"])
SAMPLES = list(config["samples"])
# every sample, then its replicates {sample}_r2 ... (study.replicates)
RUNS = replicate_runs(config)
# The Python and mpirun of the environment the rules run in, which has gsmtools and the MPI
# wheel: snakemake's own, or with --use-conda the one of workflow/envs/gsmtools.yaml (on PATH
# there). profiles/slurm sets resources mpi="srun --mpi=pmi2" instead of mpirun.
IN_CONDA = DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
PYTHON = "python" if IN_CONDA else sys.executable
MPIRUN = "mpirun" if IN_CONDA else str(mpirun())


def get_material(wildcards):
    """Config of one material: its library name, class, scene settings and shape model."""
    return config["materials"][wildcards.material]


def get_scene_seed(wildcards):
    """Seed of the synthetic scenes of one material, derived from the study seed."""
    return derived_seed(config, "scenes", wildcards.material)


def get_recognition_seed(wildcards):
    """Seed of the training, validation and test scenes of one material's networks."""
    return derived_seed(config, "recognition", wildcards.material)


def _training(network):
    """The chosen recipe and one network's knobs: a changed U-Net knob retrains only the U-Nets."""
    rec = config["recognition"]
    return {
        "recipe": rec["recipe"],
        "recipes": {rec["recipe"]: rec["recipes"][rec["recipe"]]},
        network: rec[network],
    }


def get_detector_training(wildcards):
    """What train_detector reads: recipe and detector knobs."""
    return _training("detector")


def get_unet_training(wildcards):
    """What train_unet reads: recipe and U-Net knobs."""
    return _training("unet")


def _weights(kind, material):
    """Shipped weights unless recognition.retrain is set or they are missing; else the training rule's output."""
    shipped = shipped_weights(kind, material)
    if config["recognition"]["retrain"] or not shipped.exists():
        return f"results/weights/{kind}_{material}.pt"
    return str(shipped)


def get_detector_weights(wildcards):
    """Detector weights of one material (shipped or trained by rule train_detector)."""
    return _weights("detector", wildcards.material)


def get_grains_seed(wildcards):
    """Seed of the grain segmenter's training (and of its synthetic scenes)."""
    return derived_seed(config, "recognition", "grains")


def get_grain_scene_materials(wildcards):
    """The material whose synthetic scenes the grain segmenter trains on, and only that one."""
    material = config["recognition"]["grains"]["synthetic"]["material"]
    return (
        {material: config["materials"][material]}
        if material in config["materials"]
        else {}
    )


def get_contour_inputs(wildcards):
    """Scenes, and the weights (and for contours.source unet the detections) of the recogniser."""
    files = {"scenes": f"results/scenes/{wildcards.material}.h5"}
    if config["contours"]["source"] == "unet":
        files["detections"] = f"results/detections/{wildcards.material}.h5"
        files["detector"] = _weights("detector", wildcards.material)
        files["unet"] = _weights("unet", wildcards.material)
    if config["contours"]["source"] == "grains":
        shipped = shipped_weights("grains")
        retrain = config["recognition"]["retrain"] or not shipped.exists()
        files["grains"] = "results/weights/grains.pt" if retrain else str(shipped)
    return files


def get_contour_recognition(wildcards):
    """The recognition knobs the contours of contours.source read (none for ground truth)."""
    source = config["contours"]["source"]
    if source == "classical":
        return {"classical": config["recognition"]["classical"]}
    if source == "unet":
        return {"detector": config["recognition"]["detector"]}
    if source == "grains":
        grains = config["recognition"]["grains"]
        return {
            "grains": {
                k: grains[k]
                for k in (
                    "tile_px",
                    "overlap_px",
                    "interior_threshold",
                    "foreground_threshold",
                )
            }
        }
    return None


def get_library_name(wildcards):
    """The paper's name of a material's library: L_B, L_C or L_F."""
    return config["materials"][wildcards.material]["library"]


def get_body_class(wildcards):
    """DEM class of a material's bodies: coarse or sand."""
    return config["materials"][wildcards.material]["class"]


def get_clump_knobs(wildcards):
    """The clumps knobs of a material's body class: a sand knob does not refit the coarse clumps."""
    return clump_knobs(config["clumps"], get_body_class(wildcards))


def get_sample(wildcards):
    """Config of one sample of Table 1 (of a run's sample, for a replicate): coarse material and sand content."""
    return config["samples"][run_sample(wildcards.sample)[0]]


def get_sample_spec(wildcards):
    """What a sample is generated from: :func:`get_sample` without its own ``dem`` values, which are
    the packing's and shearing's knobs (the schema keeps those that make a sample out of them), so
    that changing one reruns those stages and not the sample."""
    return {k: v for k, v in get_sample(wildcards).items() if k != "dem"}


def get_sample_seed(wildcards):
    """Seed of one run's sample generation, derived from the study seed and the run's name
    (replicate 1 is the sample's own name: its seed does not change with study.replicates).
    """
    return derived_seed(config, "sample", wildcards.sample)


UPSTREAM_PRIORITY = 1000
"""Priority of the per-material jobs the samples need (scenes to clumps): above any DEM job's,
so that no sample waits for its library while the cores run other samples' DEM jobs."""


def get_dem_priority(wildcards):
    """Scheduling priority of a sample's DEM jobs: its sand content in percent.

    Sand sets the timestep and most of the bodies, so it ranks the samples by cost; the
    longest chains start first and the cores finish together (in the demo, SC30B left to
    run last held one core alone for 8 minutes).
    """
    return int(
        round(
            config["samples"][run_sample(wildcards.sample)[0]]["sand_content_percent"]
        )
    )


def get_sample_clumps(wildcards):
    """Clump templates a sample draws from: its coarse material, and sand if it has any."""
    sample = config["samples"][run_sample(wildcards.sample)[0]]
    files = {"coarse": f"results/clumps/{sample['coarse']}.h5"}
    if sample["sand_content_percent"] > 0:
        files["sand"] = f"results/clumps/{sand_material(config)}.h5"
    return files


def get_sample_knobs(wildcards):
    """The dem knobs of sample generation (box, sizes, density, packing estimate)."""
    return dem_knobs(config["dem"], "sample")


def get_pack_knobs(wildcards):
    """The dem knobs of packing only, with the sample's own values (samples.<name>.dem, sweeps)."""
    return dem_knobs(sample_dem(config, run_sample(wildcards.sample)[0]), "pack")


def get_shear_knobs(wildcards):
    """The dem knobs of shearing only, with the sample's own values (samples.<name>.dem, sweeps)."""
    return dem_knobs(sample_dem(config, run_sample(wildcards.sample)[0]), "shear")


def get_libraries(wildcards):
    """Every shape library of the study."""
    return expand("results/library/{material}.h5", material=MATERIALS)


def get_final_outputs():
    """What `snakemake` builds by default: libraries, Fig. 11, clumps, every sample sheared, and the report."""
    return [
        *expand("results/figures/run_{sample}.png", sample=RUNS),
        *expand("results/runs/{sample}/sample.png", sample=RUNS),
        *expand("results/figures/clumps_{material}.png", material=MATERIALS),
        "results/figures/clump_errors.png",
        *expand("results/library/{material}.h5", material=MATERIALS),
        *expand("results/figures/library_{material}.png", material=MATERIALS),
        *expand("results/scenes/{material}_preview.png", material=MATERIALS),
        "results/figures/fig11_shape_indexes.png",
        "results/library/stats.json",
        "results/report/index.html",
    ]


def get_analysis_settings(wildcards):
    """The analysis knobs (residual window, sliding threshold, dilatancy window)."""
    return config["analysis"]


def get_analysis_files(wildcards):
    """The analysis file of every run: every sample and its replicates."""
    return expand("results/analysis/{sample}.h5", sample=RUNS)


def get_clump_files(wildcards):
    """The clump templates of every material (the report lists their disc counts)."""
    return expand("results/clumps/{material}.h5", material=MATERIALS)


def get_measured_files(wildcards):
    """What the project's benches measured that the report quotes: bench/results/clump_mechanics.json,
    reference.json and trade.json of this checkout, those it has (a rerun of any bench remakes the report).
    """
    folder = Path(workflow.basedir) / "bench" / "results"
    return [
        str(folder / f"{name}.json")
        for name in ("clump_mechanics", "reference", "trade")
        if (folder / f"{name}.json").exists()
    ]


def get_study_figure_outputs():
    """Named outputs of the study figures: stem -> results/figures/{stem}.png, each in Snakemake's report
    (category Study, labelled by its paper figure, captioned by workflow/report/{stem}.rst).
    """
    return {
        stem: report(
            f"results/figures/{stem}.png",
            caption=f"../report/{stem}.rst",
            category="Study",
            subcategory="Figures 13-22",
            labels={"figure": f"Fig. {stem.split('_')[0].removeprefix('fig')}"},
        )
        for stem in STUDY_FIGURES
    }


def get_report_figures(wildcards):
    """Every figure the report shows: libraries, clumps, runs, the study figures, roses and force chains."""
    return [
        "results/figures/fig11_shape_indexes.png",
        *expand("results/figures/library_{material}.png", material=MATERIALS),
        *expand("results/figures/clumps_{material}.png", material=MATERIALS),
        "results/figures/clump_errors.png",
        *expand("results/figures/run_{sample}.png", sample=SAMPLES),
        *(f"results/figures/{stem}.png" for stem in STUDY_FIGURES),
        *expand("results/figures/rose_{sample}.png", sample=SAMPLES),
        *expand("results/figures/force_chains_{sample}.png", sample=SAMPLES),
    ]
