"""The walls act on every disc that reaches them, although only discs near a wall are handed to them."""

import numpy as np

from gsmtools.dem import lammps_env
from gsmtools.dem.simulation import Physics, Simulation
from gsmtools.dem.state import AssemblyState

R, RHO = 1e-3, 2600.0
MASS = RHO * np.pi * R**2


def _two_discs(vx: float) -> AssemblyState:
    """Two lone discs in a 1 m box: one at rest in the middle, one 40 radii from the right wall
    heading for it at ``vx`` m/s."""
    n = 2
    atoms = {"atom_id": np.arange(1, n + 1), "atom_type": np.full(n, 2), "atom_body": np.arange(1, n + 1),
             "radius": np.full(n, R), "x": np.array([0.5, 1.0 - 41 * R]), "y": np.full(n, 0.5),
             "vx": np.array([0.0, vx]), "vy": np.zeros(n), "omega": np.zeros(n), "mass": np.full(n, MASS)}
    bodies = {k: np.zeros(0) for k in ("body_id", "mass", "com_x", "com_y", "inertia", "vx", "vy", "omega", "angle")}
    return AssemblyState(atoms, bodies, (0.0, 1.0, 0.0, 1.0))


def test_a_fast_disc_far_from_a_wall_bounces_off_it(tmp_path):
    """A disc 40 radii from a wall at 20 m/s reaches it within one run: selected for the wall at
    the start of the run from its speed, it bounces and stays in the box (unselected, it would
    leave the box and be lost)."""
    lammps_env.preload_mpi()
    from mpi4py import MPI

    dt = 0.1 * 2.0 * np.sqrt(MASS / 1e9)
    physics = Physics(kn_particle=1e8, kn_wall=1e9, kn_ks_ratio=1.25, friction=0.0, wall_friction=0.0,
                      local_damping=0.0, contact_damping_ratio=0.0, timestep=dt, skin=R, servo_steps=10)
    with Simulation(MPI.COMM_SELF, _two_discs(20.0), physics, tmp_path / "w") as sim:
        steps = int(np.ceil(2 * 40 * R / (20.0 * dt)))  # there and back
        sim.run(steps)
        state = sim.snapshot()
    assert state.atoms["vx"][1] < -19.0  # elastic wall (no damping): the speed comes back reversed
    assert state.atoms["x"][1] < 1.0 - R
