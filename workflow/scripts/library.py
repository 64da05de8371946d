"""Rule `library`: shape indexes and the HDF5 shape library (see gsmtools.pipeline.make_library)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_library

make_library(snakemake.input[0], snakemake.params.shapes, snakemake.params.library_name, snakemake.output[0])
