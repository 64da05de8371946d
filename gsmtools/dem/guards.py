"""Guards that stop a DEM stage whose integration has gone wrong, naming the knob to change.

(Non-finite velocities, lost atoms and LAMMPS' own errors are caught after every run by
:meth:`~gsmtools.dem.simulation.Simulation.run`; these guards catch a run that goes on.)

Overlaps. In a Hooke contact the overlap is the normal force over ``kn``, and the contact
forces of an assembly under a stress ``sigma`` scale with ``sigma`` times a disc size, so the
largest overlap over the smaller disc's radius, ``delta / r``, is a multiple ``nu`` of
``sigma / kn`` (``sigma`` the largest wall stress, or the confining stress if larger).
Measured on the tests' tiny sample (6 cm x 12 cm, 619 discs): ``nu`` 10-17 in packing and
shearing at ``dem.timestep_factor`` 0.2 and 0.5-0.6, 42 twenty steps into shearing at 0.8,
where LAMMPS lost an atom 80 steps later. ``nu`` above :data:`OVERLAP_LIMIT` (six times the
most measured in a sound run) stops the stage.

Speeds. A quasi-static shearing moves its bodies at about the walls' speed; what shakes them
faster is the integration. The scale of a contact's vibration is its overlap ``sigma d / kn``
times its frequency ``sqrt(kn / m)``: ``v_c = sigma d / sqrt(kn m)`` for the lightest body
(``m``, per metre, as integrated: fines mass scaling included) and the smallest body size
``d``. The tiny sample sheared at 1 /s (``v_c`` = 0.089 m/s): the largest disc speed at most
1.2 ``v_c`` at ``dem.timestep_factor`` 0.2; at 0.6 it was 8 ``v_c`` after 20 steps, 30 after
370 and 270 after 720, and the run finished with the lateral stress 98 % off the target. A
largest speed above :data:`SPEED_LIMIT` ``v_c`` stops a shearing stage (not packing, whose
walls sweep a loose sample at several m/s).

A packing at 0.5 never settles (the walls swing around the target, 180-212 kPa of 200, for
220,000 steps and more) with sound overlaps and speeds: no guard here sees it; it stops at
``dem.max_stage_steps`` with a message naming ``dem.timestep_factor``.
"""

from __future__ import annotations

import numpy as np

from gsmtools.dem.simulation import Simulation, StageError

OVERLAP_LIMIT = 100.0  # most largest-overlap-over-radius allowed, in units of sigma / kn
OVERLAP_CHECK_STEPS = 1000  # timesteps between two overlap checks (each sets the run up again: ~5 steps' cost)
SPEED_LIMIT = 20.0  # most largest disc speed in shearing, in units of the contact speed v_c


def check_overlap(overlap: float, wall_stress: np.ndarray, confining_Pa: float, kn_particle: float, step: int) -> None:
    """Raise :class:`StageError` if the largest overlap is out of all proportion to the stress.

    Parameters
    ----------
    overlap : float
        Largest overlap of two touching discs over the smaller one's radius, dimensionless.
    wall_stress : (4,) array of float, Pa
        The walls' stresses now.
    confining_Pa : float
        The stage's confining stress, Pa (the stress scale while the walls carry less).
    kn_particle : float
        Disc-disc normal stiffness, N/m.
    step : int
        The timestep now, for the message.
    """
    scale = max(float(np.max(wall_stress)), confining_Pa) / kn_particle
    if overlap > OVERLAP_LIMIT * scale:
        raise StageError(
            f"disc overlaps ran away at step {step}: the largest is {overlap:.3g} of the smaller disc's radius, "
            f"{overlap / scale:.0f} times the {scale:.2g} the wall stress gives with dem.kn_particle_N_m (at most "
            f"{OVERLAP_LIMIT:.0f} times is expected): the integration is unstable; lower dem.timestep_factor"
        )


def contact_speed(confining_Pa: float, kn_particle: float, lightest_mass: float, smallest_size: float) -> float:
    """``v_c = sigma d / sqrt(kn m)``, m/s: how fast a contact of the lightest body vibrates.

    ``lightest_mass`` kg/m (as integrated), ``smallest_size`` m (diameter of the smallest body's
    largest disc), ``confining_Pa`` Pa, ``kn_particle`` N/m.
    """
    return confining_Pa * smallest_size / np.sqrt(kn_particle * lightest_mass)


def check_speed(max_speed: float, speed_scale: float, step: int) -> None:
    """Raise :class:`StageError` if the largest disc speed (m/s) exceeds :data:`SPEED_LIMIT` times
    ``speed_scale`` (:func:`contact_speed`, m/s) at timestep ``step``."""
    if max_speed > SPEED_LIMIT * speed_scale:
        raise StageError(
            f"discs shake at step {step}: the fastest moves at {max_speed:.3g} m/s, {max_speed / speed_scale:.0f} "
            f"times the {speed_scale:.2g} m/s of a contact's vibration (at most {SPEED_LIMIT:.0f} times is expected "
            f"in quasi-static shearing): the integration is unstable; lower dem.timestep_factor"
        )


class OverlapGuard:
    """:func:`check_overlap` of a stage every :data:`OVERLAP_CHECK_STEPS` timesteps, and whenever
    asked (before a checkpoint: none is written of a run that is blowing up).

    Parameters
    ----------
    confining_Pa : float
        The stage's confining stress, Pa.
    kn_particle : float
        Disc-disc normal stiffness, N/m.
    """

    def __init__(self, confining_Pa: float, kn_particle: float) -> None:
        self.confining_Pa, self.kn_particle = confining_Pa, kn_particle
        self._next = 0

    def __call__(self, sim: Simulation, wall_stress: np.ndarray, now: bool = False) -> None:
        """Check if due, or ``now`` (collective: every rank calls it alike)."""
        if now or sim.step >= self._next:
            check_overlap(sim.largest_overlap(), wall_stress, self.confining_Pa, self.kn_particle, sim.step)
            self._next = sim.step + OVERLAP_CHECK_STEPS
