"""Rule `scenes`: synthetic scenes of one material (see gsmtools.pipeline.make_scenes)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_scenes

make_scenes(
    snakemake.wildcards.material,
    snakemake.params.material,
    snakemake.params.seed,
    snakemake.output.scenes,
    snakemake.output.preview,
)
