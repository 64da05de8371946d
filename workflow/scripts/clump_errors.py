"""Rule `clump_errors`: per-body shape errors of the clumps (see gsmtools.pipeline.make_clump_error_figure)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_clump_error_figure

make_clump_error_figure(snakemake.input, snakemake.output[0])
