"""Eq. 13 on a hand-built assembly, p, q, friction angle, strains and dilatancy."""

import numpy as np
import pytest

from gsmtools.analysis.contacts import Bodies, WallContacts, merge_contacts
from gsmtools.analysis.stress import (
    contact_stress,
    dilatancy_angle_deg,
    friction_angle_deg,
    p_q,
    peak_and_residual,
    residual_mask,
    strains_from_walls,
)

from analysis_factory import square_of_four


def test_hand_built_assembly_gives_the_stress_exactly():
    """2 x 2 discs of radius r filling a 4r box: sigma_xx = fx / 2r, sigma_yy = fy / 2r, no shear.

    Sum f_x d_x: two disc contacts 2 fx r each, four wall contacts fx r each = 8 fx r, over V = 16 r^2.
    """
    r, fx, fy = 0.01, 3000.0, 5000.0
    table, contacts, walls, box = square_of_four(r, fx, fy)
    bodies = Bodies.from_table(table)
    sigma = contact_stress(bodies, merge_contacts(bodies, contacts, 0.5, 0.9999),
                           WallContacts.from_table(walls, bodies), box)
    assert np.allclose(sigma, np.diag([fx / (2 * r), fy / (2 * r)]), rtol=1e-12, atol=1e-9)
    p, q = p_q(sigma)
    assert p == pytest.approx((fx + fy) / (4 * r)) and q == pytest.approx((fy - fx) / (4 * r))


def test_stress_does_not_depend_on_where_the_assembly_sits():
    table, contacts, walls, box = square_of_four(0.01, 3000.0, 5000.0)
    shift = np.array([0.3, -0.7])
    moved = dict(table, x=table["x"] + shift[0], y=table["y"] + shift[1])
    walls_moved = dict(walls, point=walls["point"] + shift)
    sigmas = []
    for t, w in ((table, walls), (moved, walls_moved)):
        bodies = Bodies.from_table(t)
        sigmas.append(contact_stress(bodies, merge_contacts(bodies, contacts, 0.5, 0.9999),
                                     WallContacts.from_table(w, bodies), box))
    assert np.allclose(*sigmas)


def test_friction_angle_of_a_known_stress_ratio():
    assert friction_angle_deg(2.0, 1.0) == pytest.approx(30.0)
    assert friction_angle_deg(1.0, 0.0) == pytest.approx(0.0)


def test_strains_from_walls():
    walls = np.array([[0.0, 1.0, 0.0, 2.0], [-0.05, 1.05, 0.1, 1.9]])
    axial, volumetric = strains_from_walls(walls)
    assert axial.tolist() == pytest.approx([0.0, 0.1])
    assert volumetric.tolist() == pytest.approx([0.0, 1 - 1.1 * 1.8 / 2.0])


def test_dilatancy_of_a_linear_dilation():
    """eps_v = -0.5 eps_1: sin psi = 0.5 / 2.5 = 0.2 wherever the fitting window fits."""
    axial = np.linspace(0, 0.1, 201)
    psi = dilatancy_angle_deg(axial, -0.5 * axial, window=0.01)
    inside = (axial >= 0.005) & (axial <= 0.095)
    assert np.allclose(psi[inside], np.degrees(np.arcsin(0.2)))
    assert np.isnan(psi[axial < 0.004]).all() and np.isnan(psi[axial > 0.096]).all()


def test_residual_window_is_the_last_fraction_of_the_strain_range():
    axial = np.linspace(0.0, 0.3, 31)
    mask = residual_mask(axial, 0.2)
    assert axial[mask].min() == pytest.approx(0.24) and mask.sum() == 7
    peak, residual = peak_and_residual(axial, np.where(mask, 20.0, 40.0), 0.2)
    assert (peak, residual) == (40.0, 20.0)


def test_dilatancy_is_undefined_where_the_lateral_walls_close_faster_than_the_axial_ones():
    axial = np.linspace(0, 0.1, 201)
    psi = dilatancy_angle_deg(axial, 3.0 * axial, window=0.01)  # slope 3: sin psi = 3 would be > 1
    assert np.isnan(psi).all()
