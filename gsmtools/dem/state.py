"""The state of a DEM assembly between LAMMPS runs: discs, rigid bodies, walls, time.

It is what a stage starts from (the generated sample, or the end of packing) and what a
checkpoint stores. Units SI, 2D quantities per metre of thickness.

Atoms (A,): ``atom_id`` (1-based), ``atom_type`` (LAMMPS type: 1 disc of a rigid clump,
2 lone disc, whatever the body's class; the sample file's ``atom_type`` is the class code
instead), ``atom_body`` (body id), ``radius`` m, ``x``, ``y`` m, ``vx``, ``vy`` m/s,
``omega`` rad/s, ``mass`` kg/m (a lone disc: its body's mass; a clump's discs: the body
mass shared evenly, used only for bookkeeping since LAMMPS takes the body's mass from the
rigid-body file).

Rigid bodies (R,), the coarse bodies: ``body_id``, ``mass`` kg/m, ``com_x``, ``com_y`` m,
``inertia`` kg m (polar, about the centre of mass, per metre), ``vx``, ``vy`` m/s,
``omega`` rad/s, ``angle`` rad (orientation against the clump template).

Walls: ``walls`` = (xlo, xhi, ylo, yhi) m; ``time`` s.
"""

from __future__ import annotations

from dataclasses import dataclass

import h5py
import numpy as np

ATOM_FIELDS = ("atom_id", "atom_type", "atom_body", "radius", "x", "y", "vx", "vy", "omega", "mass")
BODY_FIELDS = ("body_id", "mass", "com_x", "com_y", "inertia", "vx", "vy", "omega", "angle")


@dataclass(frozen=True, eq=False)
class AssemblyState:
    """Discs, rigid bodies and walls at one instant (see the module docstring)."""

    atoms: dict[str, np.ndarray]
    bodies: dict[str, np.ndarray]
    walls: tuple[float, float, float, float]
    time: float = 0.0

    def __post_init__(self) -> None:
        missing = [k for k in ATOM_FIELDS if k not in self.atoms] + [k for k in BODY_FIELDS if k not in self.bodies]
        if missing:
            raise ValueError(f"assembly state lacks {missing}")
        n, r = len(self.atoms["atom_id"]), len(self.bodies["body_id"])
        if any(len(self.atoms[k]) != n for k in ATOM_FIELDS) or any(len(self.bodies[k]) != r for k in BODY_FIELDS):
            raise ValueError("assembly state arrays differ in length")
        for k in ("radius", "x", "y", "vx", "vy", "omega"):
            if not np.all(np.isfinite(self.atoms[k])):
                raise ValueError(f"assembly state: non-finite atom {k} (a blown-up run?)")
        xlo, xhi, ylo, yhi = self.walls
        if not (xlo < xhi and ylo < yhi):
            raise ValueError(f"walls {self.walls} do not enclose a box")

    @property
    def n_atoms(self) -> int:
        return len(self.atoms["atom_id"])


def write_state(group: h5py.Group, state: AssemblyState) -> None:
    """Store ``state`` under an HDF5 group (``atoms/``, ``bodies/``, attrs ``walls``, ``time``)."""
    for name, table in (("atoms", state.atoms), ("bodies", state.bodies)):
        g = group.create_group(name)
        for key, values in table.items():
            g.create_dataset(key, data=values)
    group.attrs["walls"] = np.asarray(state.walls, dtype=np.float64)
    group.attrs["time"] = state.time


def read_state(group: h5py.Group) -> AssemblyState:
    """Inverse of :func:`write_state`."""
    atoms = {k: group["atoms"][k][...] for k in group["atoms"]}
    bodies = {k: group["bodies"][k][...] for k in group["bodies"]}
    return AssemblyState(atoms, bodies, tuple(float(w) for w in group.attrs["walls"]), float(group.attrs["time"]))


def with_body_mass_scale(state: AssemblyState, scale: np.ndarray) -> AssemblyState:
    """``state`` with the mass (and polar inertia) of body ``b`` multiplied by ``scale[b - 1]``.

    Positions and velocities are kept. Packing uses it to make the fines heavier (see
    :func:`gsmtools.dem.params.stage_params`), and shearing may (``dem.shearing_fines_mass_scaling``).
    """
    scale = np.asarray(scale, dtype=np.float64)
    atoms, bodies = dict(state.atoms), dict(state.bodies)
    atoms["mass"] = state.atoms["mass"] * scale[state.atoms["atom_body"].astype(np.int64) - 1]
    factor = scale[state.bodies["body_id"].astype(np.int64) - 1]
    bodies["mass"], bodies["inertia"] = state.bodies["mass"] * factor, state.bodies["inertia"] * factor
    return AssemblyState(atoms, bodies, state.walls, state.time)


def state_from_sample(sample) -> AssemblyState:
    """The state at rest of a generated :class:`~gsmtools.dem.sample.Sample`.

    A body of several discs becomes a rigid body (atom type 1) with the mass, centre of
    mass and polar inertia of its true polygon; a body of one disc stays a lone disc
    (atom type 2) whose mass is the polygon's (the disc has the polygon's area by
    construction) and whose inertia LAMMPS takes as a disc's, m r^2 / 2.
    """
    n_discs = np.asarray(sample.n_discs)
    rigid = n_discs > 1
    body_index = np.asarray(sample.atom_body) - 1  # body ids are 1..B in order
    if not np.array_equal(np.asarray(sample.body_id), np.arange(1, len(n_discs) + 1)):
        raise ValueError("sample body ids must run 1..B")
    atom_rigid = rigid[body_index]
    mass = np.asarray(sample.mass)[body_index] / n_discs[body_index]
    zeros = np.zeros(len(sample.atom_id))
    atoms = {
        "atom_id": np.asarray(sample.atom_id), "atom_type": np.where(atom_rigid, 1, 2),
        "atom_body": np.asarray(sample.atom_body), "radius": np.asarray(sample.atom_radius, dtype=np.float64),
        "x": np.asarray(sample.atom_x, dtype=np.float64), "y": np.asarray(sample.atom_y, dtype=np.float64),
        "vx": zeros, "vy": zeros, "omega": zeros, "mass": mass,
    }
    nb = int(rigid.sum())
    bodies = {
        "body_id": np.asarray(sample.body_id)[rigid], "mass": np.asarray(sample.mass)[rigid],
        "com_x": np.asarray(sample.x)[rigid], "com_y": np.asarray(sample.y)[rigid],
        "inertia": np.asarray(sample.inertia)[rigid], "vx": np.zeros(nb), "vy": np.zeros(nb),
        "omega": np.zeros(nb), "angle": np.asarray(sample.angle)[rigid],
    }
    return AssemblyState(atoms, bodies, tuple(float(v) for v in sample.box), 0.0)
