"""Rule `run_figure`: wall stresses and volumetric strain of a shearing run (see gsmtools.dem.plot)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.dem.plot import plot_run

plot_run(snakemake.input[0], snakemake.output[0], title=f"sample {snakemake.wildcards.sample}")
