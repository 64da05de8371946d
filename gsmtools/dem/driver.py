"""Run one DEM stage under MPI; the program that ``mpirun -np N`` (or ``srun``) starts.

::

    mpirun -np 2 python -m gsmtools.dem.driver pack  SAMPLE.h5 PACK.h5  --params pack.json  --checkpoint DIR
    mpirun -np 2 python -m gsmtools.dem.driver shear PACK.h5   SHEAR.h5 --params shear.json --checkpoint DIR

``pack`` starts from a generated sample (:mod:`gsmtools.dem.sample`), ``shear`` from the
final state of a packing run file. Every rank runs this same program; LAMMPS is shared
among them through mpi4py. A checkpoint in ``DIR`` made with the same parameters is
resumed; it is removed when the stage finishes. The run file is written by rank 0 at the
end, atomically: a crashed or unstable run leaves no run file, only its checkpoint.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gsmtools.dem import lammps_env
from gsmtools.dem.runfile import read_checkpoint, read_final_state, write_checkpoint, write_run
from gsmtools.dem.sample import read_sample
from gsmtools.dem.simulation import Physics, Simulation, StageError
from gsmtools.dem.stages import Recorder, StageParams, pack, servo_interval_steps, shear
from gsmtools.dem.state import state_from_sample

log = logging.getLogger("gsmtools")


def _start(stage: str, path: Path) -> tuple:
    """State and body classes a stage starts from: a sample (packing) or a packing run file (shearing)."""
    if stage == "pack":
        sample = read_sample(path)
        return state_from_sample(sample), np.asarray(sample.body_class)
    return read_final_state(path)


def run_stage(comm, stage: str, start: Path, out: Path, params_path: Path, checkpoint_dir: Path) -> dict:
    """Run a stage on the ranks of ``comm``; return its summary (all ranks)."""
    params_json = params_path.read_text()
    params = StageParams.from_json(params_json)
    if params.stage != stage:
        raise StageError(f"{params_path} holds parameters of stage {params.stage!r}, not {stage!r}")
    state, body_class = _start(stage, start)
    ckpt = checkpoint_dir / f"{stage}.ckpt.h5"
    resumed = read_checkpoint(ckpt, params.digest(), body_class) if comm.Get_rank() == 0 and ckpt.exists() else None
    shared = comm.bcast(None if resumed is None else (resumed[0], resumed[1].history, resumed[1].count, resumed[2]))
    extra = {"height0": state.walls[3] - state.walls[2]}
    if shared is not None:
        state, history, count, extra = shared
        recorder = resumed[1] if resumed is not None else Recorder(body_class, history, [], count)
        if comm.Get_rank() == 0:
            log.info("%s: resuming from %s at t = %.4g s", stage, ckpt, state.time)
    else:
        recorder = Recorder(body_class)
    physics = Physics(kn_particle=params.kn_particle_N_m, kn_wall=params.kn_wall_N_m, kn_ks_ratio=params.kn_ks_ratio,
                      friction=params.friction, wall_friction=params.wall_friction, local_damping=params.local_damping,
                      contact_damping_ratio=params.contact_damping_ratio, timestep=params.timestep_s,
                      skin=float(state.atoms["radius"].min()), servo_steps=servo_interval_steps(params),
                      local_damping_affine=params.local_damping_affine == 1.0)

    mass_scale = np.where(body_class == "sand", params.fines_mass_scale, 1.0)
    with Simulation(comm, state, physics, checkpoint_dir / f"{stage}.lammps", mass_scale) as sim:

        def checkpoint(rec: Recorder) -> None:
            snap = sim.snapshot()
            if comm.Get_rank() == 0:
                write_checkpoint(ckpt, params.digest(), rec, snap, extra)

        if stage == "pack":
            summary = pack(sim, state, params, recorder, checkpoint)
        else:
            summary = shear(sim, state, params, recorder, checkpoint, extra["height0"])
        final = sim.snapshot()
    summary.update(timestep_s=params.timestep_s, atoms=state.n_atoms, bodies=int(len(body_class)),
                   ranks=comm.Get_size())
    if comm.Get_rank() == 0:
        write_run(out, stage, params_json, recorder, final, body_class, summary, {"stage": stage})
        ckpt.unlink(missing_ok=True)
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
    try:
        summary = run_stage(comm, args.stage, args.start, args.out, args.params, args.checkpoint)
    except (StageError, ValueError, OSError) as exc:
        print(f"gsmtools DEM {args.stage} of {args.start} failed on rank {comm.Get_rank()}: {exc}", file=sys.stderr)
        comm.Abort(1)
        return 1
    if comm.Get_rank() == 0:
        log.info("%s finished: %s", args.stage, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
