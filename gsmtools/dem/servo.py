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
1.75e10 for the response, 1.8e10 for their geometric mean. The two walls of an axis move
symmetrically on the mean stress of the pair: servoing each on its own lets the sample drift
as a whole. Below half the target stress (a loose sample, sparse transient contacts) the
walls close in at ``v_max``.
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


def axis_stiffness(contacts: np.ndarray, walls: np.ndarray, k_wall: float,
                   modulus_Pa: float) -> tuple[np.ndarray, np.ndarray]:
    """Geometric-mean stiffness estimate and its upper bound ``k_wall n / L`` per axis (x, y), Pa/m."""
    lengths = wall_lengths(walls)
    n = np.array([np.mean(contacts[:2]), np.mean(contacts[2:])], dtype=np.float64)
    upper = k_wall * n / lengths[[0, 2]]
    return np.sqrt(upper * modulus_Pa / lengths[[2, 0]]), upper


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
    stiffness: np.ndarray | None = None,
    approach: np.ndarray | None = None,
) -> np.ndarray:
    """Velocities (m/s, along +x or +y) of the four walls.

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
    stiffness : (2,) ndarray, Pa/m, optional
        Stiffness per axis (x, y); the geometric-mean estimate of :func:`axis_stiffness` if not given.
    approach : (2,) ndarray of bool, optional
        Axes whose walls close in at ``v_max`` while below ``APPROACH`` of the target (all if not given).
    """
    sigma = np.asarray(forces, dtype=np.float64) / wall_lengths(walls)
    sigma = np.repeat([sigma[:2].mean(), sigma[2:].mean()], 2)
    if stiffness is None:
        stiffness = axis_stiffness(np.asarray(contacts, dtype=np.float64), walls, k_wall, modulus_Pa)[0]
    stiffness = np.repeat(stiffness, 2)
    with np.errstate(divide="ignore"):
        speed = np.clip(alpha * (sigma - target_Pa) / (stiffness * tau_s), -v_max, v_max)
    approach = np.ones(4, dtype=bool) if approach is None else np.repeat(np.asarray(approach, dtype=bool), 2)
    speed = np.where(approach & (sigma < APPROACH * target_Pa), -v_max, speed)  # far below target: full speed
    return OUTWARD * speed


ADAPT_UP = 2.0  # factor on S after an overshoot
ADAPT_DOWN = 1.25  # divisor of S after a slow interval
ADAPT_WINDOW = 3  # intervals over which a one-signed error is judged slow (a response comes late)
ADAPT_SLOW = 0.5  # ... when it keeps more than this fraction of itself over them
ADAPT_FLOOR = 1e-4  # lowest S, as a fraction of k_wall n / L
ADAPT_CEILING = 10.0  # highest S, as a multiple of k_wall n / L (a late response needs a gentler loop)


class AdaptiveServo:
    """The servo of :func:`servo_velocities` with per-axis stiffness learnt from the response.

    Parameters
    ----------
    k_wall, modulus_Pa : float
        As for :func:`servo_velocities` (they give the starting estimate and the bounds).
    dead_band : float
        Relative stress errors below this do not adapt the stiffness.
    stiffness : (2,) ndarray, Pa/m, optional
        Starting estimate (for instance what an earlier stage learnt).
    """

    def __init__(self, k_wall: float, modulus_Pa: float, dead_band: float,
                 stiffness: np.ndarray | None = None) -> None:
        self.k_wall, self.modulus, self.dead_band = k_wall, modulus_Pa, dead_band
        self.stiffness = None if stiffness is None else np.asarray(stiffness, dtype=np.float64).copy()
        self._errors: list[np.ndarray] = []  # the last ADAPT_WINDOW + 1 errors per axis
        self.engaged = np.zeros(2, dtype=bool)  # axes that have reached APPROACH of the target once

    def state(self) -> dict:
        """What the servo has learnt so far (JSON-able), for a checkpoint."""
        return {"stiffness": None if self.stiffness is None else self.stiffness.tolist(),
                "errors": [e.tolist() for e in self._errors], "engaged": self.engaged.tolist()}

    def restore(self, state: dict) -> None:
        """Continue from :meth:`state` of a servo of a checkpoint."""
        self.stiffness = None if state["stiffness"] is None else np.array(state["stiffness"], dtype=np.float64)
        self._errors = [np.array(e, dtype=np.float64) for e in state["errors"]]
        self.engaged = np.array(state["engaged"], dtype=bool)

    def velocities(self, forces: np.ndarray, contacts: np.ndarray, walls: np.ndarray, target_Pa: float,
                   tau_s: float, v_max: float) -> np.ndarray:
        """Wall velocities (m/s), as :func:`servo_velocities`, after adapting the stiffness."""
        sigma = wall_stresses(forces, walls)
        error = np.array([sigma[:2].mean(), sigma[2:].mean()]) / target_Pa - 1.0
        start, upper = axis_stiffness(np.asarray(contacts, dtype=np.float64), walls, self.k_wall, self.modulus)
        if self.stiffness is None:
            self.stiffness = start
        s = self.stiffness
        self.engaged |= error > APPROACH - 1.0
        self._errors = (self._errors + [error])[-(ADAPT_WINDOW + 1):]
        past = np.array(self._errors)
        if len(past) >= 2:
            outside = self.engaged & (np.abs(past[-2]) > self.dead_band)
            overshoot = outside & (past[-1] * past[-2] < 0)
            one_sided = len(past) > ADAPT_WINDOW and np.all(past * past[-1] > 0, axis=0)
            slow = self.engaged & one_sided & (np.abs(past[-1]) > self.dead_band) & (
                np.abs(past[-1]) > ADAPT_SLOW * np.abs(past[0]))
            s = np.where(overshoot, s * ADAPT_UP, np.where(slow, s / ADAPT_DOWN, s))
        with np.errstate(invalid="ignore"):
            s = np.where(upper > 0, np.clip(s, ADAPT_FLOOR * upper, ADAPT_CEILING * upper), s)
        self.stiffness = s
        return servo_velocities(forces, contacts, walls, target_Pa, self.k_wall, self.modulus, tau_s, v_max,
                                stiffness=s, approach=~self.engaged)


LATERAL_RESPONSE = 0.6  # shearing: fraction of a lateral wall's stress error that the servo removes in one step
LATERAL_INTEGRAL = 0.6  # shearing: the lateral servo's integral rate, in units of 1 / timestep
# Demo packings sheared at 5 /s to 8 %: mean |error| of a wall after 1 % strain, worst mean of one wall over
# 1 % of strain: SC0B 0.74 %, 0.60 %; SC10C 0.12 %, 0.19 %; SC20B 0.11 %, 0.07 % (integral 0.4: SC0B 1.2 %, 2.4 %;
# response 0.8: SC0B 0.9 %, 1.1 %). The Python servo of 10-100-step intervals it replaced: 4-9 % and 5-29 %.


def lateral_gains(contacts: np.ndarray, dashpots: np.ndarray, walls: np.ndarray, k_wall: float,
                  timestep_s: float, max_speed: float, target_Pa: float) -> np.ndarray:
    """Gains ``g`` (m/s per Pa) of the lateral walls' servo inside LAMMPS, (xlo, xhi).

    A wall moving at ``v`` changes the force of its ``n`` contacts in one step by
    ``k_wall n v dt`` (springs) and at once by ``eta v`` (``eta`` the summed dashpots of its
    contacts, N s/m per m; 0 without viscous contact damping). Moving at
    ``g (sigma - sigma_0)`` with

        g = LATERAL_RESPONSE L / (k_wall n dt + eta)

    removes ``LATERAL_RESPONSE`` of the stress error through both in one step; more makes the
    wall chatter from step to step. The dashpot term matters where dashpots are used: with
    the viscous damping of earlier versions it was 0.5-2.3 times the spring term in the
    samples with sand, and a spring-only gain at 0.4 blew them up. A wall without contacts
    counts one; no gain exceeds ``max_speed / target_Pa``, so that a wall that has lost its
    contacts closes in no faster than ``max_speed`` (m/s).
    """
    n = np.maximum(np.asarray(contacts, dtype=np.float64)[:2], 1.0)
    eta = np.asarray(dashpots, dtype=np.float64)[:2]
    gains = LATERAL_RESPONSE * wall_lengths(walls)[:2] / (k_wall * n * timestep_s + eta)
    return np.minimum(gains, max_speed / target_Pa)
