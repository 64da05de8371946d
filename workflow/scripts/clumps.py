"""Rule `clumps`: multisphere templates of a library (see gsmtools.pipeline.make_clump_templates)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_clump_templates

make_clump_templates(snakemake.input[0], snakemake.params.knobs, snakemake.output.templates,
                     snakemake.output.figure)
