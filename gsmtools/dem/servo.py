"""Servo control of the four walls (PFC-style), as pure functions of measured wall forces.

Walls are numbered ``0: xlo, 1: xhi, 2: ylo, 3: yhi``. The force a wall exerts on the
particles, summed over its contacts, is ``F`` (N per metre of thickness, positive when it
pushes into the sample); the wall stress is ``sigma = F / L`` with ``L`` the current length
of the wall inside the sample (the distance between the two walls across it).

Each servo interval of ``tau`` seconds, a wall gets the velocity that would remove a
fraction ``alpha`` of its stress error over the interval, were its ``n`` contacts linear
springs of stiffness ``k``:

    v = alpha * L * (sigma - sigma_0) / (k * max(n, 1) * tau),

signed to move outwards when ``sigma > sigma_0``, and clipped to ``v_max``.
"""

from __future__ import annotations

import numpy as np

OUTWARD = np.array([-1.0, 1.0, -1.0, 1.0])  # direction that opens the box, per wall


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
    tau_s: float,
    v_max: float,
    alpha: float = 0.5,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Velocities (m/s, along +x or +y) of the walls that ``active`` marks (others 0)."""
    active = np.ones(4, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    lengths = wall_lengths(walls)
    sigma = np.asarray(forces, dtype=np.float64) / lengths
    gain = alpha * lengths / (k_wall * np.maximum(np.asarray(contacts, dtype=np.float64), 1.0) * tau_s)
    speed = np.clip(gain * (sigma - target_Pa), -v_max, v_max)
    return np.where(active, OUTWARD * speed, 0.0)
