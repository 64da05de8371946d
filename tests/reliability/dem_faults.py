"""The DEM driver with one fault injected, for the reliability tests (run under mpirun).

    python dem_faults.py FAULT STAGE START OUT --params P --checkpoint DIR

FAULT is one of:

``rank0-bug``
    Rank 0 raises a RuntimeError (an exception the driver does not expect) while it reads the
    checkpoint identity, with the other ranks already waiting for it in a broadcast.
``nan-velocity``
    Before the stage's fifth run, one lone disc's velocity is set to NaN, as a blow-up would:
    LAMMPS' ``reduce max`` of the speed skips it.
"""

from __future__ import annotations

import sys

import numpy as np

import gsmtools.dem.driver as driver
from gsmtools.dem.simulation import Simulation


def rank0_bug() -> None:
    def broken_identity(*args, **kwargs):
        raise RuntimeError("injected fault in rank 0")

    driver.identity = broken_identity  # the driver calls it on rank 0 only


def nan_velocity() -> None:
    run, calls = Simulation.run, [0]

    def run_with_nan(self, steps: int) -> None:
        calls[0] += 1
        if calls[0] == 5:
            nlocal = int(self.lmp.extract_global("nlocal"))
            lone = np.flatnonzero(self.lmp.numpy.extract_atom("type")[:nlocal] == 2)
            if len(lone):
                self.lmp.numpy.extract_atom("v")[lone[0], 0] = np.nan
            print(f"fault: max_speed {self.max_speed()} with a NaN velocity", file=sys.stderr, flush=True)
        run(self, steps)

    Simulation.run = run_with_nan


FAULTS = {"rank0-bug": rank0_bug, "nan-velocity": nan_velocity}

if __name__ == "__main__":
    FAULTS[sys.argv[1]]()
    sys.exit(driver.main(sys.argv[2:]))
