"""Run one DEM stage under MPI; the program that ``mpirun -np N`` (or ``srun``) starts.

::

    mpirun -np 2 python -m gsmtools.dem.driver pack  SAMPLE.h5 PACK.h5  --params pack.json  --checkpoint DIR
    mpirun -np 2 python -m gsmtools.dem.driver shear PACK.h5   SHEAR.h5 --params shear.json --checkpoint DIR

``pack`` starts from a generated sample (:mod:`gsmtools.dem.sample`), ``shear`` from the
final state of a packing run file. Every rank runs this same program; LAMMPS is shared
among them through mpi4py. The run file is written by rank 0 at the end, atomically: a
crashed or unstable run leaves no run file, only its checkpoint.

Checkpoints (:mod:`gsmtools.dem.checkpoint`): one in ``DIR`` made from the same start, with
the same parameters and the same code is resumed, the contacts' tangential history and the
lateral servo's integral included; any other, or a damaged one, is reported (a warning
naming the file) and removed, and the stage starts afresh. It is removed when the stage
finishes. The driver holds a lock on ``DIR`` while it runs: a second driver on the same
stage is refused.

Exit status: 0 done; 1 failed (the message names the knob or file), every rank aborted at
once, an unexpected error too; 143 stopped by SIGTERM (a SLURM time limit, ``scancel``):
the stage wrote a checkpoint at the end of its servo interval, and running it again resumes.
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gsmtools.dem import lammps_env
from gsmtools.dem.checkpoint import (
    StageLock,
    identity,
    read_checkpoint,
    remove_checkpoint,
    restart_path,
    write_checkpoint,
)
from gsmtools.dem.guards import check_speed, contact_speed
from gsmtools.dem.runfile import read_final_state, write_run
from gsmtools.dem.sample import read_sample
from gsmtools.dem.simulation import Physics, Resume, Simulation, StageError
from gsmtools.dem.stages import (
    Recorder,
    ShearParams,
    StageParams,
    frame_bodies,
    pack,
    servo_interval_steps,
    shear,
    smallest_body_radius,
)
from gsmtools.dem.state import state_from_sample

log = logging.getLogger("gsmtools")
SIGTERM_STATUS = 128 + signal.SIGTERM  # what a shell reports for a process ended by SIGTERM


class StageStopped(StageError):
    """A stop that every rank agrees on (a refused lock, SIGTERM): rank 0 reports it and every rank
    exits with ``status``, no abort needed."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


class StopSignal:
    """Notes SIGTERM (a SLURM time limit, ``scancel``), for the stage to checkpoint and stop at the
    end of its interval: a Python handler runs between LAMMPS runs, never inside one."""

    def __init__(self) -> None:
        self.received = False

    def install(self) -> None:
        signal.signal(signal.SIGTERM, self._note)

    def _note(self, signum, frame) -> None:
        self.received = True


def _start(stage: str, path: Path) -> tuple:
    """State and body classes a stage starts from: a sample (packing) or a packing run file (shearing)."""
    if stage == "pack":
        sample = read_sample(path)
        return state_from_sample(sample), np.asarray(sample.body_class)
    return read_final_state(path)


def speed_scale(state, body_class: np.ndarray, params: StageParams, height0: float) -> float:
    """The speed guard's scale, m/s: :func:`~gsmtools.dem.guards.contact_speed` of the stage's
    lightest body as integrated (fines mass scaling included) under the skeleton's contact force
    (the smallest coarse body's size; the smallest body's where there is no coarse body), or the
    axial walls' speed (``height0`` m the sample's height at the start of shearing) if faster."""
    bodies = frame_bodies(state, body_class)
    mass = bodies["mass"] * np.where(bodies["class"] == "sand", params.fines_mass_scale, 1.0)
    coarse = np.asarray(body_class) != "sand"
    v_c = contact_speed(params.confining_stress_Pa, params.kn_particle_N_m, float(mass.min()),
                        2.0 * smallest_body_radius(state, coarse if coarse.any() else None))
    rate = params.axial_strain_rate_per_s if isinstance(params, ShearParams) else 0.0
    return max(v_c, 0.5 * rate * height0)


def run_stage(comm, stage: str, start: Path, out: Path, params_path: Path, checkpoint_dir: Path,
              stop: StopSignal | None = None) -> dict:
    """Run a stage on the ranks of ``comm``; return its summary (all ranks).

    Holds the lock of ``checkpoint_dir`` (rank 0) throughout; ``stop``, once set on any rank,
    makes the stage checkpoint and raise :class:`StageStopped` at the end of the interval.
    """
    params_json = params_path.read_text()
    params = StageParams.from_json(params_json)
    if params.stage != stage:
        raise StageError(f"{params_path} holds parameters of stage {params.stage!r}, not {stage!r}")
    lock = StageLock(checkpoint_dir / f"{stage}.lock")
    refusal = comm.bcast(lock.acquire() if comm.Get_rank() == 0 else None, root=0)
    if refusal is not None:
        raise StageStopped(refusal, 1)
    try:
        return _run_locked(comm, stage, start, out, params_json, params, checkpoint_dir, stop)
    finally:
        lock.release()


def _run_locked(comm, stage: str, start: Path, out: Path, params_json: str, params: StageParams,
                checkpoint_dir: Path, stop: StopSignal | None) -> dict:
    rank0 = comm.Get_rank() == 0
    state, body_class = _start(stage, start)
    ident = identity(params, state, body_class) if rank0 else None
    ckpt = checkpoint_dir / f"{stage}.ckpt.h5"
    found = None
    if rank0 and ckpt.exists():
        found, why = read_checkpoint(ckpt, ident, body_class)
        if found is None:
            log.warning("warning: %s: %s; it is removed and the stage starts afresh", stage, why)
            remove_checkpoint(ckpt)
    shared = comm.bcast(None if found is None else (found.state, found.recorder.history, found.recorder.count,
                                                   found.extra, found.carried, found.loop, found.restart_file))
    extra, loop, resume = {"height0": state.walls[3] - state.walls[2]}, None, None
    recorder = Recorder(body_class)
    if shared is not None:
        state, history, count, extra, carried, loop, restart = shared
        recorder = found.recorder if rank0 else Recorder(body_class, history, [], count)
        resume = Resume(restart, carried)
        if rank0:
            log.info("%s: resuming from %s at step %d, t = %.4g s", stage, ckpt, int(history["step"][-1]), state.time)
    physics = Physics(kn_particle=params.kn_particle_N_m, kn_wall=params.kn_wall_N_m, kn_ks_ratio=params.kn_ks_ratio,
                      friction=params.friction, wall_friction=params.wall_friction, local_damping=params.local_damping,
                      contact_damping_ratio=params.contact_damping_ratio, timestep=params.timestep_s,
                      skin=float(state.atoms["radius"].min()), servo_steps=servo_interval_steps(params),
                      local_damping_affine=params.local_damping_affine == 1.0,
                      local_damping_conserves_momentum=params.local_damping_conserves_momentum == 1.0)

    mass_scale = np.where(body_class == "sand", params.fines_mass_scale, 1.0)
    with Simulation(comm, state, physics, checkpoint_dir / f"{stage}.lammps", mass_scale, resume=resume) as sim:

        def save(rec: Recorder, loop_state: dict) -> None:
            snap, carried = sim.snapshot(), sim.resume_state()
            restart = restart_path(checkpoint_dir, stage, sim.step)
            sim.write_restart(restart)
            if rank0:
                write_checkpoint(ckpt, ident, rec, snap, extra, carried, loop_state, restart)
            comm.Barrier()

        v_c = speed_scale(state, body_class, params, extra["height0"])

        def after_interval(rec: Recorder, loop_state: dict, due: bool) -> None:
            if stage == "shear":
                check_speed(rec.history["max_speed"][-1], v_c, sim.step)
            stopping = comm.allreduce(int(stop is not None and stop.received)) > 0
            if due or stopping:
                save(rec, loop_state)
            if stopping:
                raise StageStopped(f"stopped by SIGTERM at step {sim.step}: checkpoint {ckpt} written; run the stage "
                                   f"again to resume it", SIGTERM_STATUS)

        if stage == "pack":
            summary = pack(sim, state, params, recorder, after_interval, loop)
        else:
            summary = shear(sim, state, params, recorder, after_interval, extra["height0"])
        final = sim.snapshot()
    summary.update(timestep_s=params.timestep_s, atoms=state.n_atoms, bodies=int(len(body_class)),
                   ranks=comm.Get_size())
    if rank0:
        write_run(out, stage, params_json, recorder, final, body_class, summary, {"stage": stage})
        remove_checkpoint(ckpt)
        shutil.rmtree(checkpoint_dir / f"{stage}.lammps", ignore_errors=True)
    comm.Barrier()
    return summary


def singleton_launch(comm, environ=os.environ) -> str | None:
    """Why this rank should not run, when ``srun`` started N 1-rank MPI worlds instead of one.

    That happens with plain ``srun`` where the cluster's ``MpiDefault`` is ``none``: the MPICH
    of the wheel finds no PMI and every task runs the whole stage alone, all writing one file.
    """
    step_tasks = int(environ.get("SLURM_STEP_NUM_TASKS", "1"))
    if comm.Get_size() == 1 and step_tasks > 1:
        return (f"srun started {step_tasks} tasks but MPI sees a world of 1: launch with 'srun --mpi=pmi2' "
                "(resources.mpi in profiles/slurm) or the environment's mpirun")
    return None


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m gsmtools.dem.driver", description=__doc__.splitlines()[0])
    parser.add_argument("stage", choices=("pack", "shear"))
    parser.add_argument("start", type=Path, help="sample file (pack) or packing run file (shear)")
    parser.add_argument("out", type=Path, help="run file to write")
    parser.add_argument("--params", type=Path, required=True, help="stage parameters (JSON)")
    parser.add_argument("--checkpoint", type=Path, required=True, help="folder for checkpoints and LAMMPS inputs")
    args = parser.parse_args(argv)
    lammps_env.preload_mpi()
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    refusal = singleton_launch(comm)
    if refusal is not None:
        print(f"gsmtools DEM {args.stage} of {args.start} refused: {refusal}", file=sys.stderr)
        return 1
    if comm.Get_rank() == 0:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
    stop = StopSignal()
    stop.install()
    what = f"gsmtools DEM {args.stage} of {args.start}"
    try:
        summary = run_stage(comm, args.stage, args.start, args.out, args.params, args.checkpoint, stop)
    except StageStopped as exc:  # every rank has it
        if comm.Get_rank() == 0:
            print(f"{what}: {exc}", file=sys.stderr)
        return exc.status
    except (StageError, ValueError, OSError) as exc:
        print(f"{what} failed on rank {comm.Get_rank()}: {exc}", file=sys.stderr, flush=True)
        comm.Abort(1)
        return 1
    except Exception as exc:  # a bug: the other ranks would wait in a collective until the walltime
        traceback.print_exc()
        print(f"{what} failed on rank {comm.Get_rank()}: unexpected error: {type(exc).__name__}: {exc} (a bug: "
              f"please report it with this log); every rank is stopped", file=sys.stderr, flush=True)
        comm.Abort(1)
        return 1
    if comm.Get_rank() == 0:
        log.info("%s finished: %s", args.stage, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
