"""Coordination numbers (Eqs. 20-21 as written), strong and weak contacts, sliding percentage."""

import dataclasses

import numpy as np
import pytest

from gsmtools.analysis.contacts import Bodies, merge_contacts
from gsmtools.analysis.micro import coordination, force_statistics

from analysis_factory import square_of_four


@pytest.fixture()
def square():
    """Bodies 1, 2 coarse, 3, 4 sand: contacts 1-2 (GG), 3-4 (SS), 1-3 and 2-4 (GS)."""
    table, contacts, _, _ = square_of_four(0.01, 3000.0, 5000.0)
    bodies = Bodies.from_table(table)
    return bodies, merge_contacts(bodies, contacts, 0.5, 0.9999)


def test_coordination_numbers_follow_eqs_20_21(square):
    bodies, contacts = square
    z = coordination(bodies, contacts)
    assert z["Z"] == 2 * 4 / 4
    assert z["Z_GG"] == 1 / 2  # N_c^GG / N_G
    assert z["Z_GS"] == 2 / 4  # N_c^GS / N_p
    assert z["Z_SS"] == 1 / 2  # N_c^SS / N_S
    # mean fn 4000: the vertical (GS, 5000) contacts are strong, GG and SS (3000) weak
    assert (z["Z_GS_strong"], z["Z_GG_strong"], z["Z_GG_weak"]) == (0.5, 0.0, 0.5)


def test_rattler_free_counts_leave_out_bodies_and_their_contacts(square):
    bodies, contacts = square
    z = coordination(bodies, contacts, keep=np.array([True, True, True, False]), suffix="_nr")
    assert z["Z_nr"] == 2 * 2 / 3 and z["Z_SS_nr"] == 0.0 and z["Z_GS_nr"] == 1 / 3


def test_no_sand_gives_nan_for_the_sand_ratios(square):
    bodies, contacts = square
    coarse_only = Bodies(bodies.id[:2], bodies.xy[:2], bodies.sand[:2])
    sub = contacts.subset(contacts.kind == 0)
    z = coordination(coarse_only, sub)
    assert z["Z_GG"] == 0.5 and np.isnan(z["Z_SS"])


def test_force_statistics_and_sliding_percentage(square):
    bodies, contacts = square
    stats = force_statistics(contacts)
    assert stats["fn_mean"] == pytest.approx(4000.0)
    assert (stats["fn_GG"], stats["fn_GS"], stats["fn_SS"]) == pytest.approx((3000.0, 5000.0, 3000.0))
    assert stats["S_CP"] == 0.0
    one_slides = dataclasses.replace(contacts, sliding=np.array([True, False, False, False]))
    assert force_statistics(one_slides)["S_CP"] == 25.0
