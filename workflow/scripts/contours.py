"""Rule `contours`: contours of the fully visible particles (see gsmtools.pipeline.make_contours)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_contours

make_contours(snakemake.input[0], snakemake.params.contours, snakemake.output[0])
