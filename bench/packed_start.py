"""Shared start of the DEM benchmarks: a packed sample and the shearing contact law.

Imported by ``bench/dem_throughput.py`` and ``bench/pair_style.py`` (run from the repository
root, so this folder is on ``sys.path``).
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py

from gsmtools.dem.runfile import read_final_state
from gsmtools.dem.simulation import Physics
from gsmtools.dem.stages import SERVO_INTERVAL_STEPS
from gsmtools.dem.state import AssemblyState

FRICTION = 0.5  # the paper's shearing friction
GAMMA_N = 1.0e4  # viscous normal contact damping, 1/s: the same in every benchmarked setting


def shearing_start(pack_path: Path) -> tuple[AssemblyState, dict, Physics]:
    """Final state of a packing run file, its stage parameters, and the physics of shearing.

    The timestep is shearing's, from ``shear.json`` beside the run file (packing may run
    with heavier fines and a larger timestep).
    """
    state, _ = read_final_state(pack_path)
    with h5py.File(pack_path) as f:
        params = json.loads(f.attrs["params"])
    shear_json = pack_path.with_name("shear.json")
    if not shear_json.exists():
        raise SystemExit(f"{shear_json} is missing: run the demo's shear_params rule for this sample first")
    timestep = json.loads(shear_json.read_text())["timestep_s"]
    physics = Physics(params["kn_particle_N_m"], params["kn_wall_N_m"], params["kn_ks_ratio"], FRICTION, 0.0, 0.0,
                      timestep, float(state.atoms["radius"].min()), SERVO_INTERVAL_STEPS, GAMMA_N)
    return state, params, physics
