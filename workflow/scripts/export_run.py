"""Rule `export_run`: a shearing run's frames for OVITO and ParaView (see gsmtools.dem.export)."""

import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)

from gsmtools.dem.export import export_run

done = export_run(snakemake.input[0], snakemake.output[0])
print(f"wrote {done.bodies}, {done.discs}, {done.collection} and {len(done.frames)} VTU files", file=sys.stderr)
