"""The MPI launcher of the DEM rules: checked before use, and a mis-launched srun is refused."""

import sys

import pytest

from gsmtools.dem import lammps_env
from gsmtools.dem.driver import singleton_launch
from gsmtools.dem.launch import launch_command


@pytest.mark.parametrize("command", ["srun --mpi=pmi2", "srun", "mpiexec -bind-to core",
                                     str(lammps_env.mpirun()), "srun --mpi=pmi2 --cpu-bind=cores",
                                     "srun --mpi=pmi2 --kill-on-bad-exit=1"])
def test_launchers_of_the_profiles_pass(command):
    assert lammps_env.mpi_launcher(command) == command.split()


@pytest.mark.parametrize("command", ["", "bash -c mpirun", "srun; rm -rf /", "srun --mpi=pmi2 && true",
                                     "srun > /tmp/x", "bin/mpirun", "srun $(id)", "srun 'a b'"])
def test_anything_else_is_refused(command):
    with pytest.raises(ValueError, match="MPI launcher"):
        lammps_env.mpi_launcher(command)


def test_launch_command_starts_the_driver_on_n_ranks():
    cmd = launch_command(str(lammps_env.mpirun()), 2, ["shear", "pack.h5", "shear.h5"])
    assert cmd == [str(lammps_env.mpirun()), "-n", "2", sys.executable, "-m", "gsmtools.dem.driver",
                   "shear", "pack.h5", "shear.h5"]


def test_launch_command_needs_a_launcher_on_path(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(ValueError, match="not found on PATH"):
        launch_command("srun --mpi=pmi2", 2, ["pack"])


class World:
    def __init__(self, size):
        self.size = size

    def Get_size(self):  # mpi4py's name
        return self.size


def test_srun_without_pmi_is_refused():
    assert "srun --mpi=pmi2" in singleton_launch(World(1), {"SLURM_STEP_NUM_TASKS": "2"})


@pytest.mark.parametrize(("size", "environ"), [(2, {"SLURM_STEP_NUM_TASKS": "2"}), (1, {}),
                                               (1, {"SLURM_STEP_NUM_TASKS": "1"}),  # 1 rank, or Hydra's proxy
                                               (2, {"SLURM_STEP_NUM_TASKS": "1"})])
def test_right_launches_pass(size, environ):
    assert singleton_launch(World(size), environ) is None
