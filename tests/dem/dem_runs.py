"""Bodies and the MPI driver call that the DEM stage tests share (tests/dem)."""

import subprocess
import sys

import numpy as np

from gsmtools.dem.lammps_env import mpirun, subprocess_env
from gsmtools.dem.sample import BodyTemplates

ELONGATED = BodyTemplates(xyr=[np.array([[-0.3, 0.0, 0.3], [0.0, 0.0, 0.35], [0.3, 0.0, 0.3]]),
                               np.array([[-0.2, -0.1, 0.35], [0.25, 0.1, 0.35]])],
                          polar_moment=np.array([0.16, 0.12]), number=np.array([0, 1]))
ROUND = BodyTemplates(xyr=[np.array([[0.0, 0.0, 0.5]])], polar_moment=np.array([np.pi / 32]), number=np.array([0]))


def driver(stage, start, out, params, ckpt, ranks=1, timeout=600):
    """Run one stage of the MPI driver on ``ranks`` ranks; the completed process (output captured)."""
    cmd = [str(mpirun()), "-np", str(ranks), sys.executable, "-m", "gsmtools.dem.driver", stage, str(start), str(out),
           "--params", str(params), "--checkpoint", str(ckpt)]
    return subprocess.run(cmd, env=subprocess_env(), capture_output=True, text=True, timeout=timeout)
