"""Rule `train_grains`: the grain segmenter (see gsmtools.pipeline.make_grain_weights)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_grain_weights

make_grain_weights(
    snakemake.params.grains,
    snakemake.params.materials,
    snakemake.params.seed,
    snakemake.output.weights,
    snakemake.output.curves,
)
