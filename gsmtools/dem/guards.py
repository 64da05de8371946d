"""A guard that stops a DEM stage whose integration has gone wrong, naming the knob to change.

(Non-finite velocities, lost atoms and LAMMPS' own errors are caught after every run by
:meth:`~gsmtools.dem.simulation.Simulation.run`; this guard catches a run that goes on.)

Speeds. A quasi-static shearing moves its bodies at about the walls' speed; what shakes them
faster is the integration. The scale of a contact's vibration is its overlap ``sigma d / kn``
times its frequency ``sqrt(kn / m)``: ``v_c = sigma d / sqrt(kn m)`` for the lightest body
(``m``, per metre, as integrated: fines mass scaling included) under the force of the
skeleton's contacts, ``sigma d`` with ``d`` the smallest coarse body's size (the smallest
body's where there is no coarse body). Not the sand's size: a sand grain caught in a chain
of gravel carries the gravel's force, and with fines mass scaling it is as heavy as the
lightest gravel body. Measured on the converged reference (bench/results/reference_runs.md,
I = 1e-4, 8,249 intervals a run): the largest disc speed over an interval had its median at
0.3-0.6 ``v_c``, its 99th percentile at 1.7-3.3 ``v_c`` and its maximum at 3.5-15 ``v_c``
(1.1-4.6 m/s) in every sample, with sand or without; on the sand's size instead, the
sand-bearing samples' were 4.2 times higher (maximum 15-31), and SC20B_r3 tripped the guard
at 19 % strain on a grain moving at 2.3 m/s, slower than the coarse-only SC0B_r3's 4.6 m/s.
The tiny sample sheared at 1 /s (``v_c`` = 0.28 m/s): the largest disc speed at most 0.4
``v_c`` at ``dem.timestep_factor`` 0.2; at 0.6 it was 1.3-14 ``v_c`` throughout (median 3.8)
and the run finished with the lateral stress 98 % off the target (which the quasi-static
check reports); at 0.8 the stage tripped the guard after 30 steps, and at 1.2 and 2.0 LAMMPS
lost atoms after 14 and 7. A largest speed above :data:`SPEED_LIMIT` times ``v_c``, or times the axial
walls' speed where that is faster (stiff contacts make ``v_c`` small, not the bodies'
rearrangements slow), stops a shearing stage; not packing, whose walls sweep a loose sample at
several m/s.

Overlaps are no guard: at 0.8 the largest overlap over the smaller disc's radius was 42 times
``sigma / kn`` twenty steps into shearing (10-17 in sound runs), and LAMMPS lost an atom 80
steps later, which :meth:`~gsmtools.dem.simulation.Simulation.run` reports naming the same
knob; in packing a wall sweeping a loose sample overlaps discs by what its speed gives, not
the stress (2,000 times ``sigma / kn`` with contacts 100 times stiffer than Table 2's).

A packing at 0.5 never settles (the walls swing around the target, 180-212 kPa of 200, for
220,000 steps and more) with sound overlaps and speeds: no guard here sees it; it stops at
``dem.max_stage_steps`` with a message naming ``dem.timestep_factor``.
"""

from __future__ import annotations

import numpy as np

from gsmtools.dem.simulation import StageError

SPEED_LIMIT = 20.0  # most largest disc speed in shearing, in units of the contact speed v_c


def contact_speed(confining_Pa: float, kn_particle: float, lightest_mass: float, smallest_size: float) -> float:
    """``v_c = sigma d / sqrt(kn m)``, m/s: how fast a contact of the lightest body vibrates.

    ``lightest_mass`` kg/m (as integrated), ``smallest_size`` m (diameter of the smallest body's
    largest disc), ``confining_Pa`` Pa, ``kn_particle`` N/m.
    """
    return confining_Pa * smallest_size / np.sqrt(kn_particle * lightest_mass)


def check_speed(max_speed: float, speed_scale: float, step: int) -> None:
    """Raise :class:`StageError` if the largest disc speed (m/s) exceeds :data:`SPEED_LIMIT` times
    ``speed_scale`` (m/s: :func:`contact_speed`, or the walls' speed) at timestep ``step``."""
    if max_speed > SPEED_LIMIT * speed_scale:
        raise StageError(
            f"discs shake at step {step}: the fastest moves at {max_speed:.3g} m/s, {max_speed / speed_scale:.0f} "
            f"times the {speed_scale:.2g} m/s of a contact's vibration or the walls (at most {SPEED_LIMIT:.0f} times "
            f"is expected in quasi-static shearing): the integration is unstable; lower dem.timestep_factor"
        )

