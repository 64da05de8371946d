"""The analysis file of one sample: every quantity as a series over axial strain (HDF5).

Layout (written atomically; provenance attributes of :func:`gsmtools.io.h5.atomic_h5`):

``frames/`` (F rows, one per frame of the shearing run file)
    one (F,) dataset per quantity of :data:`gsmtools.analysis.run.FRAME_UNITS`, attribute
    ``unit``; ``axial_strain`` is the x axis. Stress compression positive, Pa; forces N/m;
    angles in degrees; ``_nr`` = rattlers removed; ``_GG``/``_GS``/``_SS`` = type subsets.
``history/`` (T rows, every servo interval, the first frame prepended)
    ``axial_strain``, ``volumetric_strain``, ``dilatancy_angle`` (deg), ``wall_sigma_xx``,
    ``wall_sigma_yy`` (Pa), ``friction_angle`` (deg, from the wall stresses), attribute ``unit``.
Root attributes: ``sample``, ``replicate`` (1, 2, ...: the run ``{sample}_r{k}`` of
:func:`gsmtools.config.replicate_runs`), ``coarse`` (material), ``sand_content_percent``, ``summary``
(JSON of :attr:`RunAnalysis.summary`), ``run`` (JSON: the run file's params and summary,
and the packing's summary), ``settings`` (JSON of the analysis settings).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from gsmtools.analysis.run import FRAME_UNITS, RunAnalysis
from gsmtools.config import run_sample
from gsmtools.io.h5 import atomic_h5

HISTORY_UNITS = {"axial_strain": "1", "volumetric_strain": "1", "dilatancy_angle": "deg", "wall_sigma_xx": "Pa",
                 "wall_sigma_yy": "Pa", "friction_angle": "deg"}


@dataclass(frozen=True, eq=False)
class SampleSeries:
    """An analysis file read back: see the module docstring for the fields."""

    sample: str
    replicate: int
    coarse: str
    sand_content_percent: float
    frames: dict[str, np.ndarray]
    history: dict[str, np.ndarray]
    summary: dict[str, float]
    run: dict[str, Any]
    settings: dict[str, Any]


def write_series(path: str | os.PathLike, run: str, sample_cfg: dict[str, Any], result: RunAnalysis,
                 settings: dict[str, Any]) -> None:
    """Write the analysis of one run (``run``: a sample's name, or ``{sample}_r{k}`` for its replicate k;
    ``sample_cfg``: the sample's entry of ``samples`` in the config)."""
    sample, replicate = run_sample(run)
    with atomic_h5(path, {"analysis": settings, "sample": sample_cfg}) as f:
        f.attrs.update(sample=sample, replicate=replicate, coarse=str(sample_cfg["coarse"]),
                       sand_content_percent=float(sample_cfg["sand_content_percent"]),
                       summary=json.dumps(result.summary, sort_keys=True), run=json.dumps(result.run, sort_keys=True),
                       settings=json.dumps(settings, sort_keys=True))
        for group, data, units in (("frames", result.frames, FRAME_UNITS), ("history", result.history, HISTORY_UNITS)):
            for key, values in data.items():
                d = f.create_dataset(f"{group}/{key}", data=np.asarray(values, dtype=np.float64))
                d.attrs["unit"] = units[key]


def read_series(path: str | os.PathLike) -> SampleSeries:
    """Read an analysis file written by :func:`write_series`."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{path}: cannot open the analysis file ({exc})") from None
    with f:
        if "frames" not in f or "summary" not in f.attrs:
            raise ValueError(f"{path}: not an analysis file (no frames group or summary)")
        return SampleSeries(sample=str(f.attrs["sample"]), replicate=int(f.attrs.get("replicate", 1)),
                            coarse=str(f.attrs["coarse"]),
                            sand_content_percent=float(f.attrs["sand_content_percent"]),
                            frames={k: f["frames"][k][...] for k in f["frames"]},
                            history={k: f["history"][k][...] for k in f["history"]},
                            summary=json.loads(f.attrs["summary"]), run=json.loads(f.attrs["run"]),
                            settings=json.loads(f.attrs["settings"]))
