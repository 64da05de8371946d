"""Rule `sample_figures`: rose diagrams and force chains (see gsmtools.pipeline.make_sample_figures)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_sample_figures

make_sample_figures(snakemake.input[0], snakemake.wildcards.sample, snakemake.output.rose, snakemake.output.chains)
