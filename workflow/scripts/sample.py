"""Rule `sample`: bodies placed loose in the generation box (see gsmtools.pipeline.make_sample)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_sample

make_sample(snakemake.params.sample, snakemake.params.knobs, snakemake.params.seed, snakemake.input.coarse,
            snakemake.input.get("sand"), snakemake.output.sample, snakemake.output.figure)
