"""The MPI library of the LAMMPS wheel is found once, for this process and for subprocesses."""

import subprocess
import sys
from pathlib import Path

from gsmtools.dem import lammps_env


def test_lammps_opens_with_required_packages():
    with lammps_env.open_lammps() as lmp:
        assert lmp.version() >= 20250722
        assert lmp.has_package("GRANULAR") and lmp.has_package("RIGID")
        assert lmp.has_style("fix", "damping/cundall")


def test_subprocess_env_puts_wheel_mpi_first():
    env = lammps_env.subprocess_env({"LD_LIBRARY_PATH": "/somewhere/else"})
    parts = env["LD_LIBRARY_PATH"].split(":")
    assert parts[0] == str(lammps_env.mpi_library_dir()) and "/somewhere/else" in parts
    assert (lammps_env.mpi_library_dir() / lammps_env.MPI_LIBRARY).exists()


def test_lmp_binary_runs_under_mpirun_on_two_ranks(tmp_path):
    deck = tmp_path / "in.hello"
    deck.write_text("region box block 0 1 0 1 0 1\ncreate_box 1 box\n")
    cmd = [str(lammps_env.mpirun()), "-np", "2", str(lammps_env.environment_bin("lmp")),
           "-nocite", "-log", "none", "-in", str(deck)]
    out = subprocess.run(cmd, env=lammps_env.subprocess_env(), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "1 by 1 by 2 MPI processor grid" in out.stdout


def test_mpirun_is_the_environment_one():
    assert lammps_env.mpirun().parent == Path(sys.executable).parent
