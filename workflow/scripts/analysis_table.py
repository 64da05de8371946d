"""Rule `analysis_table`: the study table (see gsmtools.pipeline.make_analysis_table)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_analysis_table

make_analysis_table(list(snakemake.input), snakemake.output.csv, snakemake.output.md)
