"""Servo control of the four walls (PFC-style), as pure functions of measured wall forces.

Walls are numbered ``0: xlo, 1: xhi, 2: ylo, 3: yhi``. The force a wall exerts on the
particles, summed over its contacts, is ``F`` (N per metre of thickness, positive when it
pushes into the sample); the wall stress is ``sigma = F / L`` with ``L`` the current length
of the wall inside the sample (the distance between the two walls across it).

Each servo interval of ``tau`` seconds, a wall gets the velocity that would remove a
fraction ``alpha`` of its stress error over the interval,

    v = alpha * (sigma - sigma_0) / (S * tau),

signed to move outwards when ``sigma > sigma_0`` and clipped to ``v_max``, where ``S``
(Pa/m) estimates how the wall stress grows with its displacement, as the geometric mean
of two bounds: the wall's ``n`` contacts as springs of the wall stiffness,
``k_wall n / L`` (the PFC servo's estimate, far too stiff for a sample whose contacts
are softer than the wall's), and the sample as a block of modulus ``E`` and size ``D``
across the wall, ``E / D`` (too soft: the loop then oscillates from one interval to the
next). Measured on a packing of rigid clumps: 3.7e11 and 9e8 Pa/m for the two bounds,
1.75e10 for the response, 1.8e10 for their geometric mean. The two walls of an axis move symmetrically on the mean stress
of the pair: servoing each on its own lets the sample drift as a whole. Below half the
target stress (a loose sample, sparse transient contacts) the walls close in at ``v_max``.
"""

from __future__ import annotations

import numpy as np

OUTWARD = np.array([-1.0, 1.0, -1.0, 1.0])  # direction that opens the box, per wall
APPROACH = 0.5  # below this fraction of the target stress a wall closes in at full speed


def wall_lengths(walls: np.ndarray) -> np.ndarray:
    """Length of each wall inside the sample: (height, height, width, width), m."""
    xlo, xhi, ylo, yhi = walls
    return np.array([yhi - ylo, yhi - ylo, xhi - xlo, xhi - xlo])


def wall_stresses(forces: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Stress on each wall, Pa: its force (N/m) over its length (m)."""
    return np.asarray(forces, dtype=np.float64) / wall_lengths(walls)


def servo_velocities(
    forces: np.ndarray,
    contacts: np.ndarray,
    walls: np.ndarray,
    target_Pa: float,
    k_wall: float,
    modulus_Pa: float,
    tau_s: float,
    v_max: float,
    alpha: float = 0.5,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Velocities (m/s, along +x or +y) of the walls that ``active`` marks (others 0).

    Parameters
    ----------
    forces : (4,) ndarray, N/m
        Force each wall pushes into the sample.
    contacts : (4,) ndarray
        Number of contacts of each wall.
    walls : (4,) ndarray, m
        Wall positions (xlo, xhi, ylo, yhi).
    target_Pa : float
        Target stress.
    k_wall, modulus_Pa : float
        Wall contact stiffness (N/m) and the sample modulus ``E`` (Pa) of the two estimates.
    tau_s, v_max : float
        Servo interval, s; largest wall speed, m/s.
    """
    active = np.ones(4, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    lengths = wall_lengths(walls)
    sigma = np.asarray(forces, dtype=np.float64) / lengths
    n = np.asarray(contacts, dtype=np.float64)
    sigma, n = np.repeat([sigma[:2].mean(), sigma[2:].mean()], 2), np.repeat([n[:2].mean(), n[2:].mean()], 2)
    across = lengths[[2, 2, 0, 0]]  # the sample's size normal to each wall
    stiffness = np.sqrt(k_wall * n / lengths * modulus_Pa / across)
    with np.errstate(divide="ignore"):
        speed = np.clip(alpha * (sigma - target_Pa) / (stiffness * tau_s), -v_max, v_max)
    speed = np.where(sigma < APPROACH * target_Pa, -v_max, speed)  # far below target: close in at full speed
    return np.where(active, OUTWARD * speed, 0.0)
