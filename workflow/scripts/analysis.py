"""Rule `analysis`: macro and micro quantities of one sample (see gsmtools.pipeline.make_analysis)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_analysis

make_analysis(snakemake.input.shear, snakemake.input.pack, snakemake.wildcards.sample, snakemake.params.sample,
              snakemake.params.settings, snakemake.output[0])
