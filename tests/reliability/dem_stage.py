"""A tiny DEM sample packed once, and the MPI driver run on it, for the reliability tests of the stages.

The sample (5 cm x 10 cm of three-disc clumps and 10 % sand discs, the demo's sizes) packs in
about 20 s on one core; a shearing run to :data:`FINAL_STRAIN` takes a few seconds.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import yaml

from gsmtools.dem.lammps_env import mpirun, subprocess_env
from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.dem.sample import BodyTemplates, SampleSpec, generate_sample, write_sample

TRIO = BodyTemplates(xyr=[np.array([[-0.22, -0.12, 0.32], [0.22, -0.12, 0.32], [0.0, 0.24, 0.3]])],
                     polar_moment=np.array([0.13]), number=np.array([0]))
DISC = BodyTemplates(xyr=[np.array([[0.0, 0.0, 0.5]])], polar_moment=np.array([np.pi / 32]), number=np.array([0]))
FINAL_STRAIN = 0.005  # shearing: short enough that round-off stays far below 0.5 % (see test_dem_checkpoints)
CHECKPOINT_STRAIN = 0.00125  # shearing: the first checkpoint at 0.125 % strain
FAULTS = Path(__file__).with_name("dem_faults.py")


@dataclass(frozen=True)
class TinyStage:
    """Where the tiny sample's files are: the sample, its packing, the stages' parameter files."""

    folder: Path
    dem: dict

    @property
    def pack(self) -> Path:
        return self.folder / "pack.h5"

    @property
    def shear_params(self) -> Path:
        return self.folder / "shear.json"


def driver(stage: str, start: Path, out: Path, params: Path, checkpoints: Path, ranks: int = 1,
           fault: str | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the DEM driver (or, with ``fault``, :mod:`dem_faults` around it) on ``ranks`` MPI ranks."""
    program = ["-m", "gsmtools.dem.driver"] if fault is None else [str(FAULTS), fault]
    return subprocess.run(driver_command(stage, start, out, params, checkpoints, ranks, program), env=subprocess_env(),
                          capture_output=True, text=True, timeout=timeout)


def driver_command(stage: str, start: Path, out: Path, params: Path, checkpoints: Path, ranks: int = 1,
                   program: list[str] | None = None) -> list[str]:
    program = ["-m", "gsmtools.dem.driver"] if program is None else program
    return [str(mpirun()), "-np", str(ranks), sys.executable, *program, stage, str(start), str(out),
            "--params", str(params), "--checkpoint", str(checkpoints)]


def history(path: Path) -> dict[str, np.ndarray]:
    """The wall history of a run file or checkpoint."""
    with h5py.File(path) as f:
        return {k: f[f"history/{k}"][...] for k in ("step", "time", "axial_strain", "wall_stress")}


def make_tiny_stage(folder: Path, repo_root: Path) -> TinyStage:
    """Generate, and pack on one rank, the tiny sample in ``folder`` with the demo config's knobs."""
    dem = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["dem"]
    dem.update(final_axial_strain=FINAL_STRAIN, output_strain_interval=FINAL_STRAIN / 2,
               checkpoint_strain_interval=CHECKPOINT_STRAIN, axial_strain_rate_per_s=1.0)
    spec = SampleSpec(width_m=0.05, height_m=0.10, sand_content=0.1, seed=11)
    write_sample(folder / "sample.h5", generate_sample(spec, TRIO, DISC))
    for stage in ("pack", "shear"):
        params, _ = stage_params(stage, dem_knobs(dem, stage), folder / "sample.h5")
        (folder / f"{stage}.json").write_text(json.dumps(params))
    out = driver("pack", folder / "sample.h5", folder / "pack.h5", folder / "pack.json", folder / "ck-pack")
    assert out.returncode == 0, out.stderr[-3000:]
    return TinyStage(folder, dem)
