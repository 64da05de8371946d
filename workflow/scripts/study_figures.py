"""Rule `study_figures`: analogues of paper Figs. 13-22 (see gsmtools.pipeline.make_study_figures)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_study_figures

make_study_figures(list(snakemake.input), dict(snakemake.output.items()))
