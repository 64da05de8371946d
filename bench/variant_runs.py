"""One sample of the study run under a variant of its config, as the workflow's rules run it; resumable.

Shared by ``bench/clump_mechanics.py`` and ``bench/trade.py``. :func:`run_variant` makes the
clump templates of the variant's ``clumps`` section from the study's libraries (kept per
clumps section, so variants with the same clumps share them), generates the sample, packs and
shears it on one rank in this process (``gsmtools.dem.driver.run_stage``, checkpointed: a
stage killed midway resumes), analyses it, and keeps the row as ``row.json`` in the run
folder: a rerun after an interruption computes only what is missing. The core-seconds are the
CPU time spent packing and shearing, summed over every attempt: a stage killed midway leaves
its time so far in ``{stage}.core_s.partial`` (:class:`StageClock`, written every
``StageClock.every_s``), which its resumption adds to (the steps redone from the last
checkpoint counted too: what the interruption cost).
"""

from __future__ import annotations

import copy
import json
import os
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gsmtools.analysis.series import read_series
from gsmtools.clumps.knobs import clump_knobs
from gsmtools.config import derived_seed, validate_config
from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.dem.sample import read_sample
from gsmtools.pipeline import make_analysis, make_clump_templates, make_sample
from gsmtools.run_digest import canonical_sha256

#: Row field -> key of the analysis summary (gsmtools.analysis.series): what every variant row reports.
SUMMARY = {"phi_p_deg": "phi_p", "phi_c_deg": "phi_c", "eps_v_end": "volumetric_strain_end", "Z_cs": "Z_cs",
           "a_c_cs": "a_c_cs", "a_n_cs": "a_n_cs", "a_t_cs": "a_t_cs", "S_CP_residual": "S_CP_residual",
           "inertial_number": "qs_inertial_number"}


#: Tolerance sets: name -> clumps knobs that replace the config's, for both classes (empty: the
#: config's own). "all discs" allows one disc per body; "demo + sand clumps" is the demo's
#: tolerances with the sand made clumps too, so it runs only for samples that have sand.
TOLERANCE_SETS = {
    "all discs": {"max_ei_error": 0.5, "max_hausdorff": 0.5, "min_area_iou": 0.5, "sand_as_discs": True,
                  "max_discs": 1},
    "loose": {"max_ei_error": 0.05, "max_hausdorff": 0.08, "min_area_iou": 0.85, "sand_as_discs": False},
    "demo": {},
    "demo + sand clumps": {"sand_as_discs": False},
    "tight": {"max_ei_error": 0.02, "max_hausdorff": 0.035, "min_area_iou": 0.93, "sand_as_discs": False},
}
SAND_ONLY_SETS = ("demo + sand clumps",)


class StageClock:
    """CPU seconds of one stage over every attempt at it, kept on disk while it runs.

    ``partial`` (JSON float) holds the seconds of the attempts so far; :meth:`__enter__` reads it,
    a daemon thread rewrites it every ``every_s`` seconds of wall time with this attempt's CPU
    time added, and :meth:`stop` returns the total and removes the file. A kill (even SIGKILL)
    loses at most ``every_s`` of CPU time; the file is replaced whole, never left half written.
    """

    every_s = 15.0

    def __init__(self, partial: Path) -> None:
        self.partial = partial
        self._halt = threading.Event()

    def seconds(self) -> float:
        return self._before + time.process_time() - self._t0

    def _write(self) -> None:
        tmp = self.partial.with_name(self.partial.name + ".tmp")
        tmp.write_text(json.dumps(self.seconds()))
        os.replace(tmp, self.partial)

    def _tick(self) -> None:
        while not self._halt.wait(self.every_s):
            self._write()

    def __enter__(self) -> StageClock:
        self._before = json.loads(self.partial.read_text()) if self.partial.exists() else 0.0
        self._t0 = time.process_time()
        self._thread = threading.Thread(target=self._tick, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._halt.set()
        self._thread.join()
        if exc[0] is not None:  # failed: keep the time spent for the next attempt
            self._write()

    def stop(self) -> float:
        """The stage's total CPU seconds; the partial file is removed."""
        total = self.seconds()
        self.partial.unlink(missing_ok=True)
        return total


def clumps_config(cfg: dict, tolerance: dict) -> dict:
    """The study's clumps section with one tolerance set's values for both classes."""
    clumps = copy.deepcopy(cfg["clumps"])
    for key, value in tolerance.items():
        if key in ("sand_as_discs", "max_discs"):
            clumps[key] = value
        else:
            clumps[f"{key}_coarse"] = clumps[f"{key}_sand"] = value
    return clumps


def shrink_to_quick(cfg: dict) -> None:
    """Make ``cfg`` the benches' ``--quick`` check in place: a 0.06 m x 0.12 m box sheared to 3 %
    (a check that a script runs, not a measurement)."""
    dem = cfg["dem"]
    dem["boxes"][dem["scale"]] = {"width_m": 0.06, "height_m": 0.12}
    dem.update(final_axial_strain=0.03, output_strain_interval=0.01, checkpoint_strain_interval=0.01)


def digest(section: Mapping[str, Any]) -> str:
    """A short digest of a config section (names a folder of what depends on it alone)."""
    return canonical_sha256(section)[:12]


def clump_files(cfg: Mapping[str, Any], libraries: Path, work: Path, materials: list[str]) -> Path:
    """The folder holding ``{material}.h5`` templates of ``materials`` for the clumps of ``cfg``
    (made from ``libraries/{material}.h5`` when missing)."""
    folder = work / f"clumps-{digest(cfg['clumps'])}"
    folder.mkdir(parents=True, exist_ok=True)
    for material in materials:
        if not (folder / f"{material}.h5").exists():
            knobs = clump_knobs(cfg["clumps"], cfg["materials"][material]["class"])
            make_clump_templates(libraries / f"{material}.h5", knobs, folder / f"{material}.h5",
                                 folder / f"{material}.png")
    return folder


def run_variant(comm, cfg: Mapping[str, Any], libraries: Path, sample: str, run_dir: Path,
                work: Path, replicate: int = 1) -> dict[str, Any]:
    """Generate, pack, shear and analyse ``sample`` of the (validated) config ``cfg`` in ``run_dir``.

    ``replicate`` k > 1 draws the sample from the seed of the study's run ``{sample}_r{k}``
    (an independent packing, as ``study.replicates`` makes them). Returns the row: the
    sample's bodies and discs, the :data:`SUMMARY` figures, the run's quasi-static verdict and
    its core-seconds; ``row.json`` of ``run_dir`` when it exists.
    """
    from gsmtools.dem.driver import run_stage

    done = run_dir / "row.json"
    if done.exists():
        row = json.loads(done.read_text())
        if not set(SUMMARY) <= set(row) and (run_dir / "analysis.h5").exists():  # a row of an older bench
            summary = read_series(run_dir / "analysis.h5").summary
            row.update({key: float(summary[src]) for key, src in SUMMARY.items()})
        return row
    cfg = validate_config(dict(cfg))
    s, dem = cfg["samples"][sample], cfg["dem"]
    sand = next(m for m, v in cfg["materials"].items() if v["class"] == "sand")
    clumps = clump_files(cfg, libraries, work, [s["coarse"], sand] if s["sand_content_percent"] > 0
                         else [s["coarse"]])
    run_dir.mkdir(parents=True, exist_ok=True)
    start = run_dir / "sample.h5"
    if not start.exists():
        seed = derived_seed(cfg, "sample", sample if replicate == 1 else f"{sample}_r{replicate}")
        make_sample(s, dem_knobs(dem, "sample"), seed, clumps / f"{s['coarse']}.h5",
                    clumps / f"{sand}.h5" if s["sand_content_percent"] > 0 else None, start, run_dir / "sample.png")
    core_s = 0.0
    for stage, begin in (("pack", start), ("shear", run_dir / "pack.h5")):
        spent_file = run_dir / f"{stage}.core_s"
        if (run_dir / f"{stage}.h5").exists():
            core_s += json.loads(spent_file.read_text())
            continue
        with StageClock(run_dir / f"{stage}.core_s.partial") as clock:
            params, _ = stage_params(stage, dem_knobs(dem, stage), start)
            (run_dir / f"{stage}.json").write_text(json.dumps(params))
            run_stage(comm, stage, begin, run_dir / f"{stage}.h5", run_dir / f"{stage}.json", run_dir / "ckpt")
        spent = clock.stop()
        spent_file.write_text(json.dumps(spent))
        core_s += spent
    make_analysis(run_dir / "shear.h5", run_dir / "pack.h5", sample, s, cfg["analysis"], run_dir / "analysis.h5")
    summary = read_series(run_dir / "analysis.h5").summary
    smp = read_sample(start)
    row = {"sample": sample, "replicate": replicate, "clumps": cfg["clumps"], "bodies": smp.n_bodies,
           "discs": smp.n_atoms, "core_s": core_s,
           **{key: float(summary[src]) for key, src in SUMMARY.items()},
           "quasi_static": bool(summary["qs_quasi_static"])}
    done.write_text(json.dumps(row))
    return row
