"""Rule `report`: results/report/index.html (see gsmtools.pipeline.make_report)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_report

make_report(snakemake.params.config, list(snakemake.input.analysis), list(snakemake.input.clumps),
            list(snakemake.input.figures), snakemake.input.table, snakemake.output[0],
            list(snakemake.input.measured))  # the project's bench results the page quotes, when it has them
