"""Rules `pack_params`, `shear_params`: the stage's JSON parameters (see gsmtools.pipeline.make_stage_params)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_stage_params

make_stage_params(snakemake.rule.split("_")[0], snakemake.params.knobs, snakemake.input[0], snakemake.output[0])
