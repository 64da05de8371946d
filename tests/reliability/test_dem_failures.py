"""Rows 21-23 of issue 15: an unexpected error on one rank, a NaN velocity, an unstable timestep.

Each runs the DEM driver on the tiny sample of :mod:`dem_stage` (rows 21 and 22 with a fault
injected by :mod:`dem_faults`) and asserts its exit status, its message and that it leaves no
run file behind.
"""

import json
import time

import numpy as np
import pytest

from gsmtools.dem.guards import SPEED_LIMIT, check_speed
from gsmtools.dem.simulation import StageError

from cli_run import files_in
from dem_stage import driver

pytestmark = pytest.mark.slow


def test_row21_an_unexpected_error_on_rank_0_stops_every_rank_at_once(tiny_stage):
    """Rank 1 waits in a broadcast while rank 0 fails: without the abort it would wait until the walltime."""
    out, folder = tiny_stage.folder / "bug.h5", tiny_stage.folder / "ck-bug"
    started = time.monotonic()
    run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder, ranks=2, fault="rank0-bug",
                 timeout=120)
    assert time.monotonic() - started < 60
    assert run.returncode != 0
    assert (f"gsmtools DEM shear of {tiny_stage.pack} failed on rank 0: unexpected error: RuntimeError: injected "
            f"fault in rank 0 (a bug: please report it with this log); every rank is stopped") in run.stderr
    assert not out.exists() and files_in(folder) == set()  # nothing written, the lock gone with its holder


def test_row22_a_nan_velocity_is_caught_after_the_run_it_appears_in(tiny_stage):
    out, folder = tiny_stage.folder / "nan.h5", tiny_stage.folder / "ck-nan"
    run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder, fault="nan-velocity")
    assert run.returncode != 0
    speed = float(run.stderr.split("fault: max_speed ")[1].split()[0])
    assert np.isfinite(speed)  # what the speed check alone saw
    assert "failed on rank 0: non-finite velocities at step" in run.stderr
    assert "discs): the run blew up; lower dem.timestep_factor" in run.stderr
    assert not out.exists() and not list(folder.glob("*.h5"))


def test_row23_an_unstable_timestep_stops_shearing_early_naming_the_knob(tiny_stage):
    """At dem.timestep_factor 0.6 (three times the config's 0.2) the tiny shearing ran to its end with the
    lateral stress 98 % off target and discs at 10-270 times the contact speed; the speed guard stops it
    within a few hundred steps."""
    params = json.loads(tiny_stage.shear_params.read_text())
    params["timestep_s"] *= 3.0
    (tiny_stage.folder / "fast.json").write_text(json.dumps(params))
    out, folder = tiny_stage.folder / "fast.h5", tiny_stage.folder / "ck-fast"
    run = driver("shear", tiny_stage.pack, out, tiny_stage.folder / "fast.json", folder)
    assert run.returncode != 0
    assert "failed on rank 0: discs shake at step" in run.stderr
    assert "the integration is unstable; lower dem.timestep_factor" in run.stderr
    step = int(run.stderr.split("discs shake at step ")[1].split(":")[0])
    assert step < 1000  # of the ~1,300 steps the whole run would take at this timestep
    assert not out.exists() and not list(folder.glob("*.h5"))


def test_row23_the_speed_guards_limit():
    check_speed(0.99 * SPEED_LIMIT * 0.1, 0.1, 7)
    with pytest.raises(StageError, match="discs shake at step 7: .* lower dem.timestep_factor"):
        check_speed(1.01 * SPEED_LIMIT * 0.1, 0.1, 7)
