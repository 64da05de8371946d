"""Shared start of the DEM benchmarks: a packed sample and the shearing contact law.

Imported by ``bench/dem_throughput.py``, ``bench/pair_style.py`` and ``bench/cluster_scaling.py``
(run from the repository root, so this folder is on ``sys.path``).
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from gsmtools.dem.runfile import read_final_state
from gsmtools.dem.simulation import Physics
from gsmtools.dem.stages import SERVO_INTERVAL_STEPS
from gsmtools.dem.state import ATOM_FIELDS, BODY_FIELDS, AssemblyState

FRICTION = 0.5  # the paper's shearing friction
LOCAL_DAMPING = 0.7  # the paper's local damping, the same in every benchmarked setting unless a bench varies it


TILE_GAP = 1e-3  # gap between tiles, fraction of the box: discs of neighbouring tiles start apart


def tiled(state: AssemblyState, tiles: int) -> AssemblyState:
    """``tiles`` x ``tiles`` copies of a packed assembly side by side in one box: a packing
    ``tiles**2`` times larger at the same density, ids renumbered, walls around them all."""
    xlo, xhi, ylo, yhi = state.walls
    dx, dy = (xhi - xlo) * (1 + TILE_GAP), (yhi - ylo) * (1 + TILE_GAP)
    n_atoms, n_bodies = state.n_atoms, int(state.atoms["atom_body"].max())
    shifts = [(i, j) for j in range(tiles) for i in range(tiles)]
    atoms = {k: np.concatenate([state.atoms[k]] * len(shifts)) for k in ATOM_FIELDS}
    bodies = {k: np.concatenate([state.bodies[k]] * len(shifts)) for k in BODY_FIELDS}
    atoms["x"] = np.concatenate([state.atoms["x"] + i * dx for i, _ in shifts])
    atoms["y"] = np.concatenate([state.atoms["y"] + j * dy for _, j in shifts])
    bodies["com_x"] = np.concatenate([state.bodies["com_x"] + i * dx for i, _ in shifts])
    bodies["com_y"] = np.concatenate([state.bodies["com_y"] + j * dy for _, j in shifts])
    copy = np.repeat(np.arange(len(shifts)), n_atoms)
    atoms["atom_id"] = atoms["atom_id"] + copy * n_atoms
    atoms["atom_body"] = atoms["atom_body"] + copy * n_bodies
    bodies["body_id"] = bodies["body_id"] + np.repeat(np.arange(len(shifts)), len(state.bodies["body_id"])) * n_bodies
    walls = (xlo, xlo + (tiles - 1) * dx + (xhi - xlo), ylo, ylo + (tiles - 1) * dy + (yhi - ylo))
    return AssemblyState(atoms, bodies, walls, state.time)


def shearing_start(pack_path: Path, tiles: int = 1, local_damping: float = LOCAL_DAMPING,
                   contact_damping_ratio: float = 0.0, affine: bool = True) -> tuple[AssemblyState, dict, Physics]:
    """Final state of a packing run file (tiled ``tiles`` x ``tiles``), its stage parameters,
    and the physics of shearing (with the damping given).

    The timestep is shearing's, from ``shear.json`` beside the run file (packing may run
    with heavier fines and a larger timestep).
    """
    state, _ = read_final_state(pack_path)
    state = tiled(state, tiles) if tiles > 1 else state
    with h5py.File(pack_path) as f:
        params = json.loads(f.attrs["params"])
    shear_json = pack_path.with_name("shear.json")
    if not shear_json.exists():
        raise SystemExit(f"{shear_json} is missing: run the demo's shear_params rule for this sample first")
    timestep = json.loads(shear_json.read_text())["timestep_s"]
    physics = Physics(kn_particle=params["kn_particle_N_m"], kn_wall=params["kn_wall_N_m"],
                      kn_ks_ratio=params["kn_ks_ratio"], friction=FRICTION, wall_friction=0.0,
                      local_damping=local_damping, contact_damping_ratio=contact_damping_ratio, timestep=timestep,
                      skin=float(state.atoms["radius"].min()), servo_steps=SERVO_INTERVAL_STEPS,
                      local_damping_affine=affine)
    return state, params, physics
