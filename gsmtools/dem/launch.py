"""Start the DEM driver on N MPI ranks through a launcher given as one string.

::

    python -m gsmtools.dem.launch --mpi "srun --mpi=pmi2" --tasks 2 shear PACK.h5 SHEAR.h5 --params ...

runs ``srun --mpi=pmi2 -n 2 <this python> -m gsmtools.dem.driver shear PACK.h5 SHEAR.h5
--params ...``. The Snakemake rules pass their ``mpi`` resource (the environment's
``mpirun`` by default, ``srun --mpi=pmi2`` in ``profiles/slurm``) quoted as one word; it is
checked by :func:`gsmtools.dem.lammps_env.mpi_launcher` and never goes through a shell. The
launcher replaces this process, so its exit status is the rule's.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from collections.abc import Sequence

from gsmtools.dem.lammps_env import mpi_launcher, mpirun, subprocess_env


def launch_command(mpi: str, tasks: int, driver_args: Sequence[str]) -> list[str]:
    """The argv that starts the driver with ``driver_args`` on ``tasks`` ranks through ``mpi``."""
    if tasks < 1:
        raise ValueError(f"--tasks must be at least 1, not {tasks}")
    words = mpi_launcher(mpi)
    program = shutil.which(words[0])
    if program is None:
        raise ValueError(f"MPI launcher {words[0]!r} not found on PATH")
    return [program, *words[1:], "-n", str(tasks), sys.executable, "-m", "gsmtools.dem.driver", *driver_args]


def run_driver(tasks: int, driver_args: Sequence[str]) -> int:
    """Run the driver on ``tasks`` ranks through this environment's ``mpirun`` (``gsm pack``,
    ``gsm shear``), its messages on this process's stderr; return its exit status."""
    cmd = launch_command(str(mpirun()), tasks, driver_args)
    return subprocess.run(cmd, env=subprocess_env(), check=False).returncode


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m gsmtools.dem.launch", description=__doc__.splitlines()[0])
    parser.add_argument("--mpi", required=True, help="launcher and its options, e.g. 'srun --mpi=pmi2'")
    parser.add_argument("--tasks", type=int, required=True, help="MPI ranks")
    parser.add_argument("driver_args", nargs=argparse.REMAINDER, help="arguments of gsmtools.dem.driver")
    args = parser.parse_args(argv)
    try:
        cmd = launch_command(args.mpi, args.tasks, args.driver_args)
    except ValueError as exc:
        parser.error(str(exc))
    os.execv(cmd[0], cmd)


if __name__ == "__main__":
    main()
