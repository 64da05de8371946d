"""``gsm doctor``: check that every part of the stack is installed and works.

Each check returns a :class:`Check`; the command prints one line per check and exits
non-zero, with the fix, when any fails.
"""

from __future__ import annotations

import importlib
import platform
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

from gsmtools.dem import lammps_env

REINSTALL = 'python -m pip install -e ".[test]"'
MPI_HELLO = (
    "from mpi4py import MPI; c = MPI.COMM_WORLD; "
    "n = c.allreduce(1); print(f'rank {c.Get_rank()} of {c.Get_size()} sum {n}', flush=True)"
)


@dataclass(frozen=True)
class Check:
    """Outcome of one check: ``detail`` is a version or what went wrong, ``fix`` how to mend it."""

    name: str
    ok: bool
    detail: str
    fix: str = ""


def _module_version(name: str, module: str | None = None) -> Check:
    try:
        mod = importlib.import_module(module or name)
    except Exception as exc:  # an ImportError or a broken binary both mean "not usable"
        return Check(name, False, f"cannot import {module or name}: {exc}", REINSTALL)
    return Check(name, True, str(getattr(mod, "__version__", "unknown version")))


def check_python() -> Check:
    ok = sys.version_info >= (3, 11)
    return Check("python", ok, platform.python_version(), "" if ok else "use Python 3.11 or newer")


def check_lammps() -> Check:
    """LAMMPS loads with its MPI library and has the packages and styles the DEM stage uses."""
    try:
        with lammps_env.open_lammps() as lmp:
            version = lmp.version()
            missing = [p for p in ("GRANULAR", "RIGID") if not lmp.has_package(p)]
            if not lmp.has_style("fix", "damping/cundall"):
                missing.append("fix damping/cundall")
    except Exception as exc:
        return Check("lammps", False, f"cannot start LAMMPS: {exc}", 'python -m pip install "lammps[mpi]"')
    if missing:
        return Check("lammps", False, f"{version} lacks {', '.join(missing)}",
                     'python -m pip install "lammps[mpi]>=2025.7.22"')
    return Check("lammps", True, f"{version} with GRANULAR, RIGID, fix damping/cundall")


def check_mpi(timeout_s: float = 60.0) -> Check:
    """Two ranks started by the environment's ``mpirun`` sum 1 + 1 through mpi4py."""
    try:
        cmd = [str(lammps_env.mpirun()), "-np", "2", sys.executable, "-c", MPI_HELLO]
        out = subprocess.run(
            cmd, env=lammps_env.subprocess_env(), capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except (FileNotFoundError, subprocess.TimeoutExpired) as exc:
        return Check("mpi", False, str(exc), 'python -m pip install "lammps[mpi]" mpi4py')
    ranks = sorted(re.findall(r"rank (\d+) of 2 sum 2", out.stdout))  # the two ranks' lines may interleave
    if out.returncode != 0 or ranks != ["0", "1"]:
        return Check("mpi", False, f"2-rank hello failed: {out.stdout.strip()} {out.stderr.strip()[-300:]}",
                     'python -m pip install --force-reinstall "lammps[mpi]" mpi4py')
    import mpi4py

    return Check("mpi", True, f"mpi4py {mpi4py.__version__}, 2-rank hello through {lammps_env.mpirun()}")


CHECKS: tuple[Callable[[], Check], ...] = (
    check_python,
    check_lammps,
    check_mpi,
    partial(_module_version, "torch"),
    partial(_module_version, "opencv", "cv2"),
    partial(_module_version, "h5py"),
    partial(_module_version, "numpy"),
    partial(_module_version, "snakemake"),
    partial(_module_version, "ezdxf"),
)


def run_checks() -> list[Check]:
    """Run every check in :data:`CHECKS`."""
    return [check() for check in CHECKS]


def report(checks: list[Check]) -> tuple[str, int]:
    """Format the checks as lines of text; return the text and the exit status."""
    lines = []
    for c in checks:
        lines.append(f"[{'ok' if c.ok else 'FAIL':>4}] {c.name:<10} {c.detail}")
        if not c.ok and c.fix:
            lines.append(f"       fix: {c.fix}")
    failed = [c.name for c in checks if not c.ok]
    lines.append("all checks passed" if not failed else f"{len(failed)} check(s) failed: {', '.join(failed)}")
    return "\n".join(lines), 1 if failed else 0
