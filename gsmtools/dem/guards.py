"""A guard that stops a DEM stage whose disc overlaps run away, naming the knob to change.

(Non-finite velocities are caught after every run by :meth:`~gsmtools.dem.simulation.Simulation.run`.)

In a Hooke contact the overlap is the normal force over ``kn``, and the contact forces of an
assembly under a stress ``sigma`` scale with ``sigma`` times a disc size, so the largest
overlap over the smaller disc's radius, ``delta / r``, is a multiple ``nu`` of
``sigma / kn``. Measured with ``sigma`` the largest wall stress (or the confining stress, if
larger): ``nu`` = 7-20 at the end of the demo packings (``delta / r`` 0.014-0.040 at 200 kPa,
``kn`` 1e8 N/m), 11.6-12.8 in the tests' tiny sample packed and sheared to 2 % axial strain
(``delta / r`` 0.096 at 830 kPa). A timestep too large for the contacts lets overlaps run
away: at ``dem.timestep_factor`` 0.8 the tiny packing's ``delta / r`` went from 0.0007 to
0.24 (``nu`` about 120) within 2,000 steps, and LAMMPS lost a rigid body 70 steps later.
``nu`` above :data:`OVERLAP_LIMIT`, five times the most measured, stops the stage.
"""

from __future__ import annotations

import numpy as np

from gsmtools.dem.simulation import StageError

OVERLAP_LIMIT = 100.0  # most largest-overlap-over-radius allowed, in units of sigma / kn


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
