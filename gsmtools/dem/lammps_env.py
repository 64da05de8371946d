"""Find the MPI library that the LAMMPS wheel was built against, once, for every caller.

The ``lammps`` wheel links ``liblammps.so`` against ``libmpi.so.12`` from the ``mpich``
wheel, which installs it into ``<prefix>/lib`` of the environment, a folder the dynamic
loader does not search. Two ways to make it visible, both provided here:

* in this process: :func:`preload_mpi` opens the library with ``RTLD_GLOBAL`` before
  ``lammps`` is imported (:func:`open_lammps` does it for you);
* in a subprocess (``mpirun -np N lmp ...`` or ``mpirun -np N python driver.py``):
  :func:`subprocess_env` returns an environment with ``LD_LIBRARY_PATH`` extended.

:func:`mpirun` returns the ``mpirun`` of the same environment: a system MPI earlier on
``PATH`` would not match the wheel, so callers use this absolute path. :func:`mpi_launcher`
splits and checks a launcher command from a profile (``srun --mpi=pmi2`` on SLURM) for
:mod:`gsmtools.dem.launch`.

Under SLURM no environment is needed beyond this module: the driver preloads the library
itself, and both ``srun --mpi=pmi2`` and the wheel's ``mpirun`` (whose Hydra starts its
proxies through ``srun`` inside an allocation) gave a 2-rank ``MPI.COMM_WORLD`` on the test
cluster. Plain ``srun`` where the cluster's ``MpiDefault`` is ``none`` starts every rank as
a 1-rank singleton instead.
"""

from __future__ import annotations

import ctypes
import os
import re
import shlex
import sys
from functools import cache
from pathlib import Path

MPI_LIBRARY = "libmpi.so.12"
LAUNCHERS = ("srun", "mpirun", "mpiexec")
LAUNCHER_WORD = re.compile(r"[A-Za-z0-9_.,:/+=@%-]+")  # options and their values; no shell syntax


def environment_prefixes() -> list[Path]:
    """Prefixes of the running Python environment that may hold the MPI wheel's ``lib/``."""
    prefixes = [Path(sys.prefix), Path(sys.base_prefix), Path(sys.executable).resolve().parent.parent]
    return list(dict.fromkeys(prefixes))


@cache
def mpi_library_dir() -> Path:
    """Folder holding ``libmpi.so.12`` of the mpich wheel.

    Raises
    ------
    FileNotFoundError
        With the install command that fixes it, when no prefix has the library.
    """
    for prefix in environment_prefixes():
        candidate = prefix / "lib" / MPI_LIBRARY
        if candidate.exists():
            return candidate.parent
    searched = ", ".join(str(p / "lib") for p in environment_prefixes())
    raise FileNotFoundError(
        f"{MPI_LIBRARY} not found in {searched}; install the MPI build of LAMMPS into this "
        f'environment: python -m pip install "lammps[mpi]"'
    )


@cache
def preload_mpi() -> Path:
    """Load ``libmpi.so.12`` into this process with ``RTLD_GLOBAL``; return its path."""
    path = mpi_library_dir() / MPI_LIBRARY
    ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    return path


def subprocess_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """A copy of ``base`` (default ``os.environ``) whose ``LD_LIBRARY_PATH`` finds the MPI wheel."""
    env = dict(os.environ if base is None else base)
    libdir = str(mpi_library_dir())
    parts = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    env["LD_LIBRARY_PATH"] = os.pathsep.join([libdir, *[p for p in parts if p != libdir]])
    return env


def environment_bin(name: str) -> Path:
    """Absolute path of executable ``name`` in this environment's ``bin/``."""
    path = Path(sys.executable).parent / name
    if not path.exists():
        raise FileNotFoundError(
            f"{name} not found next to {sys.executable}; install it into this environment: "
            f'python -m pip install "lammps[mpi]" mpi4py'
        )
    return path


def mpirun() -> Path:
    """The ``mpirun`` of the mpich wheel in this environment."""
    return environment_bin("mpirun")


def mpi_launcher(command: str) -> list[str]:
    """The words of ``command`` (a launcher and its options, e.g. ``srun --mpi=pmi2``), checked.

    The program must be ``srun``, ``mpirun`` or ``mpiexec`` (a bare name or an absolute
    path); every further word an option or its value (``--mpi=pmi2``, ``-bind-to core``):
    letters, digits and ``_.,:/+=@%-``, nothing a shell would read as syntax.

    Raises
    ------
    ValueError
        Naming the offending word, for anything else (a second command, a redirection, ...).
    """
    words = shlex.split(command)
    if not words:
        raise ValueError("the MPI launcher is empty; use e.g. 'srun --mpi=pmi2' or the environment's mpirun")
    program, options = words[0], words[1:]
    if Path(program).name not in LAUNCHERS or (os.sep in program and not Path(program).is_absolute()):
        raise ValueError(f"MPI launcher {program!r} is not one of {', '.join(LAUNCHERS)} (a name or an absolute path)")
    for word in options:
        if not LAUNCHER_WORD.fullmatch(word):
            raise ValueError(f"MPI launcher word {word!r} of {command!r} is not a plain option or value")
    return words


def open_lammps(cmdargs: list[str] | None = None, comm=None):
    """Return a ``lammps.lammps`` instance, MPI preloaded; screen and log off unless asked.

    Use it as ``with open_lammps() as lmp: ...``.
    """
    preload_mpi()
    from lammps import lammps

    args = ["-nocite", "-log", "none", "-screen", "none"] if cmdargs is None else cmdargs
    return lammps(cmdargs=args, comm=comm) if comm is not None else lammps(cmdargs=args)
