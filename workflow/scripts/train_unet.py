"""Rule `train_unet`: the U-Net of one material (see gsmtools.pipeline.make_unet_weights)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_unet_weights

make_unet_weights(
    snakemake.wildcards.material,
    snakemake.params.material,
    snakemake.params.recognition,
    snakemake.params.seed,
    snakemake.output.weights,
    snakemake.output.curves,
)
