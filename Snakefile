# gsmtools: from scene images to shape libraries (and, stage by stage, to DEM micromechanics).
#
#   snakemake --cores 2                     the embedded demo study (config/config.yaml)
#   snakemake --cores 2 --configfile my.yaml   a study of your own (a complete config: copy the demo's)
#   snakemake --cores 2 --config 'dem={mpi_tasks: 2}'   the demo study with some values changed
#   snakemake --profile profiles/slurm      the same DAG on a SLURM cluster
#   snakemake --cores 2 export              every shearing run for OVITO and ParaView (results/export/)
#   snakemake --report report.zip           after a run: Snakemake's report of it (unzip, open report/report.html)
#
# The config is validated against config/schema.yaml before any rule runs.

from snakemake.utils import min_version

min_version("9.0")


if (
    not workflow.overwrite_configfiles
):  # the demo study (and any --config on top), unless --configfile gave one

    configfile: f"{workflow.basedir}/config/config.yaml"


report: "workflow/report/workflow.rst"  # the description of `snakemake --report`; the captions sit beside it


include: "workflow/rules/common.smk"


wildcard_constraints:
    material="|".join(MATERIALS),
    sample="|".join(RUNS),


include: "workflow/rules/scenes.smk"
include: "workflow/rules/recognition.smk"
include: "workflow/rules/contours.smk"
include: "workflow/rules/library.smk"
include: "workflow/rules/clumps.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/export.smk"


rule all:
    default_target: True
    input:
        get_final_outputs(),
