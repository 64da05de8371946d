"""Critical timestep, the refusal of unstable factors, and the inertial number."""

import math

import pytest

from gsmtools.dem.timestep import critical_timestep, inertial_number, stable_timestep


def test_critical_timestep_of_a_mass_on_a_spring():
    # 2 sqrt(m / k): the period of a mass on a spring is 2 pi sqrt(m/k); Verlet is stable below 2/omega
    assert critical_timestep(4.0, 1.0e8) == pytest.approx(2.0 * math.sqrt(4.0 / 1.0e8))


def test_factor_above_one_is_refused_naming_the_knob():
    with pytest.raises(ValueError, match="dem.timestep_factor"):
        stable_timestep(1.0, 1.0e8, 1.5)
    assert stable_timestep(1.0, 1.0e8, 0.2) == pytest.approx(0.2 * 2.0e-4)


def test_inertial_number_of_the_paper_setting():
    # I = rate d sqrt(rho/p): 1/s, 7.5 mm, 2600 kg/m^3, 200 kPa -> 8.55e-4 (quasi-static below 1e-3)
    assert inertial_number(1.0, 7.5e-3, 2600.0, 2.0e5) == pytest.approx(7.5e-3 * math.sqrt(2600 / 2e5))
    assert inertial_number(1.0, 7.5e-3, 2600.0, 2.0e5) < 1e-3 < inertial_number(2.0, 7.5e-3, 2600.0, 2.0e5)
