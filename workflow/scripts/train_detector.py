"""Rule `train_detector`: the detector of one material (see gsmtools.pipeline.make_detector_weights)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_detector_weights

make_detector_weights(
    snakemake.wildcards.material,
    snakemake.params.material,
    snakemake.params.recognition,
    snakemake.params.seed,
    snakemake.output.weights,
    snakemake.output.loss,
    snakemake.output.metrics,
)
