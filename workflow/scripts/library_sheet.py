"""Rule `library_sheet`: a picture of every contour of a library (see gsmtools.pipeline.make_library_sheet)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_library_sheet

make_library_sheet(snakemake.input[0], snakemake.output[0])
