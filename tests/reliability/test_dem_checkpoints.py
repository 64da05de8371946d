"""Rows 17-20 and 24 of issue 15: which checkpoint resumes, a damaged one, kill and SIGTERM, the lock.

Each runs the DEM driver on the tiny sample of :mod:`dem_stage` and asserts its exit status, its
message and what it leaves in the output and checkpoint folders.
"""

import os
import shutil
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

from gsmtools.dem.checkpoint import StageLock, identity, read_checkpoint
from gsmtools.dem.lammps_env import subprocess_env
from gsmtools.dem.runfile import read_final_state
from gsmtools.dem.stages import StageParams

from cli_run import files_in
from dem_stage import driver, driver_command, history

pytestmark = pytest.mark.slow
CKPT = "shear.ckpt.h5"


def start_shearing(tiny_stage, out, checkpoints):
    """The tiny sample's shearing on one rank, in the background (its own process group)."""
    command = driver_command("shear", tiny_stage.pack, out, tiny_stage.shear_params, checkpoints)
    return subprocess.Popen(command, env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def wait_for(path, proc, timeout=120.0):
    deadline = time.time() + timeout
    while not path.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    assert path.exists(), "no checkpoint was written"


@pytest.fixture(scope="module")
def killed(tiny_stage, sheared):
    """The checkpoint folder of a shearing killed (SIGKILL) after its first checkpoint."""
    folder, out = tiny_stage.folder / "ck-killed", tiny_stage.folder / "killed.h5"
    proc = start_shearing(tiny_stage, out, folder)
    wait_for(folder / CKPT, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert not out.exists()
    return folder


def copy_of(folder, name):
    target = folder.parent / name
    shutil.copytree(folder, target)
    return target


def test_row19_a_killed_shearing_resumes_as_if_never_stopped_on_1_and_2_ranks(tiny_stage, sheared, killed):
    """Resumed on one rank and on two, every later servo interval's wall stresses stay within 0.5 % of the
    uninterrupted run's, the steps and times run on, and the first interval matches to round-off: the
    contacts' tangential history, the servo's integral and the damping's wall state came through.

    (Round-off of the resumed set-up, 1e-11 relative, grows chaotically like any perturbation of a granular
    assembly: 4e-5 0.06 % strain after the resume, then 2e-4 to 3e-3; the shearing stops at 0.5 % strain,
    0.37 % after the first checkpoint. A 6 cm x 12 cm sample sheared on to 1 % reached 0.5 % at 0.7 % strain
    after its resume, as two uninterrupted runs on 1 and 2 ranks drift apart.)"""
    with h5py.File(killed / CKPT) as f:
        resumed_at = int(f["history/step"][-1])
    assert 0 < resumed_at < sheared["step"][-1]
    for ranks in (1, 2):
        folder, out = copy_of(killed, f"ck-resumed{ranks}"), tiny_stage.folder / f"resumed{ranks}.h5"
        run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder, ranks)
        assert run.returncode == 0, run.stderr[-3000:]
        assert f"resuming from {folder / CKPT} at step {resumed_at}" in run.stderr
        assert files_in(folder) <= {"shear.lammps/assembly.data", "shear.lammps/bodies.rigid"}  # checkpoint gone
        got = history(out)
        np.testing.assert_array_equal(got["step"], sheared["step"])  # the same intervals, the counter ran on
        np.testing.assert_allclose(got["time"], sheared["time"], rtol=1e-12)
        later = sheared["step"] > resumed_at
        deviation = np.abs(got["wall_stress"][later] / sheared["wall_stress"][later] - 1.0)
        assert deviation[0].max() < 1e-6, (ranks, deviation[0])
        assert deviation.max() < 0.005, (ranks, deviation.max(axis=1))


def test_row20_sigterm_checkpoints_and_stops_and_the_rerun_resumes(tiny_stage, sheared):
    folder, out = tiny_stage.folder / "ck-term", tiny_stage.folder / "term.h5"
    proc = start_shearing(tiny_stage, out, folder)
    # mid-run: its first checkpoint is written (the tiny stage shears for about a second, so a fixed wait
    # after its start could outlast it), three quarters of the run still to go
    wait_for(folder / CKPT, proc)
    os.killpg(proc.pid, signal.SIGTERM)  # as SLURM signals every process of a job step at its time limit
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err[-3000:]
    assert "stopped by SIGTERM at step" in err and "run the stage again to resume it" in err
    assert not out.exists()
    with h5py.File(folder / CKPT) as f:
        stopped_at = int(f["history/step"][-1])
    assert 0 < stopped_at < sheared["step"][-1]
    assert f"at step {stopped_at}:" in err  # the checkpoint is of the step it stopped at
    run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder)
    assert run.returncode == 0, run.stderr[-3000:]
    assert f"at step {stopped_at}," in run.stderr and "resuming" in run.stderr
    np.testing.assert_array_equal(history(out)["step"], sheared["step"])


def test_row17_a_checkpoint_of_another_start_parameters_or_code_is_not_resumed(tiny_stage, killed):
    """The packing changed (a knob of packing: its run file holds another assembly): the old shearing
    checkpoint is reported and removed, and the stage starts afresh; other parameters or another code
    version are refused alike."""
    folder, start, out = (copy_of(killed, "ck-other-start"), tiny_stage.folder / "repacked.h5",
                          tiny_stage.folder / "o.h5")
    shutil.copy(tiny_stage.pack, start)
    with h5py.File(start, "r+") as f:
        f["final_state/atoms/x"][0] += 1e-7  # a packing that ended elsewhere
    run = driver("shear", start, out, tiny_stage.shear_params, folder)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (f"warning: shear: checkpoint {folder / CKPT} was made from another start file (its assembly changed: "
            f"a new sample or packing); it is removed and the stage starts afresh") in run.stderr
    assert "resuming" not in run.stderr
    assert history(out)["step"][0] < 100  # from the start
    assert files_in(folder) <= {"shear.lammps/assembly.data", "shear.lammps/bodies.rigid"}

    params = StageParams.from_json(tiny_stage.shear_params.read_text())
    state, body_class = read_final_state(tiny_stage.pack)
    ours = identity(params, state, body_class)
    assert read_checkpoint(killed / CKPT, ours, body_class)[0] is not None  # the same start, parameters, code
    changed = {"params": "other stage parameters (a knob of dem changed)",
               "code": "another version of gsmtools (its DEM code or deck templates changed)"}
    for part, why in changed.items():
        found, reason = read_checkpoint(killed / CKPT, {**ours, part: "0" * 16}, body_class)
        assert found is None and reason == f"checkpoint {killed / CKPT} was made from {why}"


def test_row18_a_damaged_checkpoint_is_reported_and_the_stage_starts_afresh(tiny_stage, killed):
    folder, out = copy_of(killed, "ck-damaged"), tiny_stage.folder / "damaged.h5"
    whole = (folder / CKPT).read_bytes()
    (folder / CKPT).write_bytes(whole[: len(whole) // 2])  # cut off, as a full disk would
    run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder)
    assert run.returncode == 0, run.stderr[-3000:]
    assert f"warning: shear: checkpoint {folder / CKPT} is unreadable (" in run.stderr
    assert "it is removed and the stage starts afresh" in run.stderr and "resuming" not in run.stderr
    assert history(out)["step"][0] < 100
    assert files_in(folder) <= {"shear.lammps/assembly.data", "shear.lammps/bodies.rigid"}

    # a restart file that differs from the one the checkpoint recorded is refused as well
    folder = copy_of(killed, "ck-damaged-restart")
    restart = next(folder.glob("shear.*.restart"))
    data = bytearray(restart.read_bytes())
    data[len(data) // 2] ^= 0xFF
    restart.write_bytes(bytes(data))
    params = StageParams.from_json(tiny_stage.shear_params.read_text())
    state, body_class = read_final_state(tiny_stage.pack)
    found, reason = read_checkpoint(folder / CKPT, identity(params, state, body_class), body_class)
    assert found is None
    assert reason == (f"checkpoint {folder / CKPT}: its restart file {restart} is damaged (its SHA-256 differs "
                      f"from the one recorded)")


def test_row24_a_second_driver_on_the_same_checkpoint_folder_is_refused(tiny_stage, killed):
    folder, out = copy_of(killed, "ck-locked"), tiny_stage.folder / "locked.h5"
    before = files_in(folder) - {"shear.lock"}  # the killed driver's, unlocked since it died
    lock = StageLock(folder / "shear.lock")
    assert lock.acquire() is None  # the first driver's
    try:
        run = driver("shear", tiny_stage.pack, out, tiny_stage.shear_params, folder, ranks=2)
    finally:
        lock.release()
    assert run.returncode == 1, run.stderr[-3000:]
    assert (f"checkpoint folder {folder} is in use: {folder / 'shear.lock'} is locked by pid {os.getpid()} on"
            in run.stderr)
    assert "two drivers on one stage would overwrite each other's checkpoints" in run.stderr
    assert not out.exists()
    assert files_in(folder) == before  # the checkpoint untouched
    assert (folder / CKPT).read_bytes() == (killed / CKPT).read_bytes()
    assert not (folder / "shear.lock").exists()  # released: the file goes with the lock
