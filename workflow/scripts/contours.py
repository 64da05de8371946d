"""Rule `contours`: contours of the recognised particles (see gsmtools.pipeline.make_contours)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_contours

make_contours(snakemake.input.scenes, snakemake.params.contours, snakemake.output[0], snakemake.params.recognition,
              dict(snakemake.input.items()), body_class=snakemake.params.body_class)
