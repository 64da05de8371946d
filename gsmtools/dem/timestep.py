"""Critical timestep and inertial number of a biaxial test (DESIGN.md section 6).

The stiffest, lightest contact sets the critical timestep of the explicit (velocity
Verlet) integration: a mass ``m`` on a spring ``k`` is stable for ``dt < 2 sqrt(m / k)``.
The code takes ``m`` the lightest body mass (per metre of thickness) and ``k`` the largest
normal stiffness (particle or wall); the safety factor (``dem.timestep_factor``, at most 1)
covers several contacts acting at once, rotation and the tangential springs.
"""

from __future__ import annotations

import math


def critical_timestep(min_mass_kg: float, max_stiffness_N_m: float) -> float:
    """``2 sqrt(m / k)``, seconds, for the lightest body mass and the stiffest contact."""
    if min_mass_kg <= 0 or max_stiffness_N_m <= 0:
        raise ValueError(f"mass {min_mass_kg} kg and stiffness {max_stiffness_N_m} N/m must be positive")
    return 2.0 * math.sqrt(min_mass_kg / max_stiffness_N_m)


def stable_timestep(min_mass_kg: float, max_stiffness_N_m: float, factor: float) -> float:
    """``factor * critical_timestep``; a factor above 1 is refused, naming the knob."""
    if not 0 < factor <= 1:
        raise ValueError(
            f"dem.timestep_factor = {factor} is above the stable limit 1 (the timestep would exceed "
            f"2 sqrt(m/k) of the stiffest, lightest contact); use a value in (0, 1], typically 0.1-0.3"
        )
    return factor * critical_timestep(min_mass_kg, max_stiffness_N_m)


def inertial_number(strain_rate_per_s: float, diameter_m: float, density_kg_m3: float, pressure_Pa: float) -> float:
    """``I = strain_rate * d * sqrt(rho / p)``: below 1e-3 the loading is quasi-static."""
    return strain_rate_per_s * diameter_m * math.sqrt(density_kg_m3 / pressure_Pa)
