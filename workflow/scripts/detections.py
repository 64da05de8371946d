"""Rule `detections`: boxes and scores D_m of one material (see gsmtools.pipeline.make_detections)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.pipeline import make_detections

make_detections(snakemake.input.scenes, snakemake.input.detector, snakemake.params.detector, snakemake.output[0])
