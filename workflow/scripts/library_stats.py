"""Rule `library_stats`: Fig. 11 and fitted distributions (see gsmtools.pipeline.make_library_stats)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_library_stats

make_library_stats(list(snakemake.input), snakemake.params.bins, snakemake.output.figure, snakemake.output.table)
