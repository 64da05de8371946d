"""Rule `report`: results/report/index.html (see gsmtools.pipeline.make_report)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_report

measured = list(snakemake.input.measured)  # bench/results/clump_mechanics.json, when the project has it
make_report(snakemake.params.config, list(snakemake.input.analysis), list(snakemake.input.clumps),
            list(snakemake.input.figures), snakemake.input.table, snakemake.output[0],
            measured[0] if measured else None)
