"""Rows 21-23 of issue 15: an unexpected error on one rank, a NaN velocity, an unstable timestep.

Each runs the DEM driver on the tiny sample of :mod:`dem_stage` (rows 21 and 22 with a fault
injected by :mod:`dem_faults`) and asserts its exit status, its message and that it leaves no
run file behind.
"""

import json
import time

import numpy as np
import pytest

from gsmtools.dem.driver import speed_scale
from gsmtools.dem.guards import SPEED_LIMIT, check_speed, contact_speed
from gsmtools.dem.runfile import read_final_state
from gsmtools.dem.simulation import StageError
from gsmtools.dem.stages import StageParams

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
    """At dem.timestep_factor 0.8 (four times the config's 0.2) the tiny shearing shakes its discs at 24
    times the contact speed 30 steps in (at 0.6 it ran to its end, the lateral stress 98 % off target,
    which the quasi-static check reports; at 1.2 LAMMPS lost atoms after 14 steps): the speed guard
    stops it within a few hundred steps."""
    params = json.loads(tiny_stage.shear_params.read_text())
    params["timestep_s"] *= 4.0
    (tiny_stage.folder / "fast.json").write_text(json.dumps(params))
    out, folder = tiny_stage.folder / "fast.h5", tiny_stage.folder / "ck-fast"
    run = driver("shear", tiny_stage.pack, out, tiny_stage.folder / "fast.json", folder)
    assert run.returncode != 0
    assert "failed on rank 0: discs shake at step" in run.stderr
    assert "the integration is unstable; lower dem.timestep_factor" in run.stderr
    step = int(run.stderr.split("discs shake at step ")[1].split(":")[0])
    assert step < 300  # of the ~1,000 steps the whole run would take at this timestep
    assert not out.exists() and not list(folder.glob("*.h5"))


def test_the_speed_scale_is_the_skeletons_not_the_sands(tiny_stage):
    """A sand grain in a chain of gravel carries the gravel's force: the guard's contact speed is that of
    the lightest body as integrated under the smallest coarse body's force, whatever the sand's size."""
    state, body_class = read_final_state(tiny_stage.pack)
    params = StageParams.from_json(tiny_stage.shear_params.read_text())
    height0 = state.walls[3] - state.walls[2]
    body = state.atoms["atom_body"].astype(np.int64) - 1
    coarse = body_class[body] != "sand"
    assert 0 < coarse.sum() < len(body)
    scaled = np.where(body_class == "sand", params.fines_mass_scale, 1.0)
    lightest = min(float((state.bodies["mass"] * scaled[state.bodies["body_id"].astype(np.int64) - 1]).min()),
                   float((state.atoms["mass"] * scaled[body])[state.atoms["atom_type"] == 2].min()))
    largest_disc = {}
    for b, r in zip(body[coarse], state.atoms["radius"][coarse]):
        largest_disc[b] = max(largest_disc.get(b, 0.0), r)
    expected = contact_speed(params.confining_stress_Pa, params.kn_particle_N_m, lightest,
                             2.0 * min(largest_disc.values()))
    v = speed_scale(state, body_class, params, height0)
    assert v == pytest.approx(max(expected, 0.5 * params.axial_strain_rate_per_s * height0), rel=1e-12)
    state.atoms["radius"][~coarse] *= 0.5  # smaller sand, same masses: the same scale
    assert speed_scale(state, body_class, params, height0) == v


def test_row23_the_speed_guards_limit():
    check_speed(0.99 * SPEED_LIMIT * 0.1, 0.1, 7)
    with pytest.raises(StageError, match="discs shake at step 7: .* lower dem.timestep_factor"):
        check_speed(1.01 * SPEED_LIMIT * 0.1, 0.1, 7)
