"""Quasi-static evidence (hand-built histories and frames) and the unbiased micro quantities of issue 11.

The contact-vs-wall gap is the bodies' unbalanced forces weighted by position: with the wall
terms, V sigma_contact = sum_b F_b (x) X_b - sum_w f_w (x) x_w, F_b the net contact force of
body b (every contact and wall contact), f_w the force of wall contact w on its disc at x_w.
The tests build frames whose every term is known.
"""

import numpy as np
import pytest

from gsmtools.analysis.anisotropy import fit, major_direction, subset_weights
from gsmtools.analysis.contacts import Bodies, WallContacts, merge_contacts
from gsmtools.analysis.frames import Frame
from gsmtools.analysis.micro import coordination
from gsmtools.analysis.quasistatic import misses, opposite_wall_differences, quasi_static_evidence, worst_window_mean
from gsmtools.analysis.run import analyse_frame, frame_balance
from gsmtools.analysis.stress import binned_peak, contact_stress

from analysis_factory import sample_directions, square_of_four

R, FX, FY = 0.01, 3000.0, 5000.0


def frame_of(table, contacts, walls, box) -> Frame:
    return Frame(index=0, axial_strain=0.0, time=0.0, walls=box, bodies=table, contacts=contacts, wall_contacts=walls)


def test_in_equilibrium_the_contact_stress_is_the_wall_stress():
    out = frame_balance(frame_of(*square_of_four(R, FX, FY)), mu=0.5)
    assert abs(out["stress_difference_xx"]) < 1e-12 and abs(out["stress_difference_yy"]) < 1e-12
    assert out["unbalanced_force_ratio"] < 1e-12


def test_the_gap_is_the_unbalanced_forces_weighted_by_position():
    """Body 4 (top right, at X = (3r, 3r)) loses its xhi wall contact: its net force is +fx along x.
    sigma_xx V = F X = fx 3r more than the walls' virial, which now reads one contact fewer at x = 4r."""
    table, contacts, walls, box = square_of_four(R, FX, FY)
    keep = ~((walls["wall"] == 1) & (walls["body"] == 4))
    walls = {k: v[keep] for k, v in walls.items()}
    bodies = Bodies.from_table(table)
    wc = WallContacts.from_table(walls, bodies)
    sigma = contact_stress(bodies, merge_contacts(bodies, contacts, 0.5, 0.9999), wc, box)
    volume = 16 * R * R
    virial_xx = -(wc.force[:, 0] * wc.point[:, 0]).sum() / volume
    assert sigma[0, 0] - virial_xx == pytest.approx(FX * 3 * R / volume, rel=1e-12)
    out = frame_balance(frame_of(table, contacts, walls, box), mu=0.5)
    assert out["unbalanced_force_ratio"] > 0.05  # one body of four out of balance by a contact force


def test_opposite_walls_and_their_windows():
    strain = np.linspace(0.0, 0.05, 251)
    stress = np.tile([2e5, 2e5, 4e5, 4e5], (251, 1)).astype(float)
    stress[strain > 0.03, 3] *= 1.03  # the top wall 3 % above the bottom from 3 % strain on
    axial, lateral = opposite_wall_differences(stress)
    assert np.allclose(lateral, 0.0) and axial[-1] == pytest.approx(0.03 / 1.015)
    assert worst_window_mean(strain, axial) == pytest.approx(0.03 / 1.015, rel=1e-9)
    assert np.isnan(worst_window_mean(strain[:3], axial[:3]))  # nothing past 1 %


def test_the_verdict_follows_each_criterion():
    f_strain = np.arange(0.0, 0.31, 0.01)
    h_strain = np.linspace(0.0, 0.3, 1501)
    walls = np.tile([2e5, 2e5, 5e5, 5e5], (1501, 1)).astype(float)
    small = np.full(31, 0.01)
    ok = quasi_static_evidence(f_strain, small, -small, np.full(31, 1e-3), h_strain, walls, 8.6e-4)
    assert ok["quasi_static"] == 1.0 and ok["frames_checked"] == 30 and misses(ok) == []
    spike = small.copy()
    spike[20] = 0.06  # one frame at 6 %
    bad = quasi_static_evidence(f_strain, spike, small, np.full(31, 1e-3), h_strain, walls, 8.6e-4)
    assert bad["quasi_static"] == 0.0 and bad["gap_xx_max"] == pytest.approx(0.06)
    assert misses(bad) == ["contact-vs-wall gap on xx reaches 6.0 % (limit 5 %)"]
    median = quasi_static_evidence(f_strain, np.full(31, 0.03), small, np.full(31, 1e-3), h_strain, walls, 8.6e-4)
    assert median["quasi_static"] == 0.0 and "median gap on xx 3.0 %" in misses(median)[0]
    early = small.copy()
    early[0] = 0.5  # the packed frame and the start-up are left out
    assert quasi_static_evidence(f_strain, early, small, np.ones(31), h_strain, walls, 1e-3)["quasi_static"] == 1.0
    tilted = walls.copy()
    tilted[:, 3] *= 1.025  # top 2.5 % above the bottom throughout
    w = quasi_static_evidence(f_strain, small, small, np.full(31, 1e-3), h_strain, tilted, 8.6e-4)
    assert w["quasi_static"] == 0.0 and "top and bottom walls differ by 2.5 %" in misses(w)[0]


def test_a_tensile_contact_neither_slides_nor_counts():
    """A dashpot pulling two bodies apart makes fn < 0: no sliding (its Coulomb limit is 0), out of Z."""
    table, contacts, walls, box = square_of_four(R, FX, FY)
    contacts = {k: v.copy() for k, v in contacts.items()}
    contacts["fn"][0] = -50.0  # the 2-1 contact pulls
    contacts["ft"][0] = [0.0, 10.0]  # and carries a tangential force: |ft| > mu fn, yet no slip
    bodies = Bodies.from_table(table)
    merged = merge_contacts(bodies, contacts, 0.5, 0.9999)
    assert not merged.sliding.any()
    out = analyse_frame(frame_of(table, contacts, walls, box), 0.5, 0.9999)
    assert out["n_tensile"] == 1.0 and out["n_contacts"] == 3.0
    assert out["Z"] == coordination(bodies, merged.subset(merged.fn > 0))["Z"] == 2 * 3 / 4


def test_principal_directions_and_the_directional_eq28(rng):
    def tensor(a, theta):
        c, s = np.cos(2 * theta), np.sin(2 * theta)
        return a * np.array([[c, s], [s, -c]])

    assert major_direction(tensor(0.3, np.radians(30))) == pytest.approx(30.0)
    assert major_direction(tensor(0.3, np.radians(-60))) == pytest.approx(-60.0)
    assert major_direction(tensor(0.3, np.radians(90))) == pytest.approx(90.0)
    assert np.isnan(major_direction(np.zeros((2, 2))))
    # normals aligned 30 deg off the stress: Eq. 25's sign keeps +a_c, the directional form a_c cos 60 deg
    n = 200_000
    normal = sample_directions(rng, n, 0.4, np.radians(30.0))
    stress = tensor(1.0, 0.0)  # major principal direction along x
    result = fit(normal, np.ones(n), np.zeros((n, 2)), normal * 0.01, stress)
    assert result.directions["c"] == pytest.approx(30.0, abs=1.0)
    assert result.coefficients["c"] == pytest.approx(0.4, abs=0.01)
    assert result.directional_half_sum(0.0) == pytest.approx(0.5 * 0.4 * np.cos(np.radians(60)), abs=0.01)
    assert result.half_sum == pytest.approx(0.5 * (result.coefficients["c"] + result.coefficients["n"]
                                                   + result.coefficients["t"] + result.coefficients["dn"]
                                                   + result.coefficients["dt"]))


def test_eq27_weights_are_the_subsets_shares_of_the_mean_stress(rng):
    """Two subsets, isotropic normals, uniform forces and branch lengths: eps_m = N_m f_m d_m / sum, p_m / p."""
    from gsmtools.analysis.anisotropy import network_anisotropy
    from gsmtools.analysis.contacts import BodyContacts

    n_gg, n_ss = 4000, 12000
    normal = sample_directions(rng, n_gg + n_ss, 0.0, 0.0)
    kind = np.r_[np.zeros(n_gg, int), np.full(n_ss, 2)]
    fn = np.where(kind == 0, 3000.0, 500.0)
    d = np.where(kind == 0, 7.5e-3, 1.5e-3)
    zeros = np.zeros(n_gg + n_ss, int)
    contacts = BodyContacts(i1=zeros, i2=zeros, kind=kind, normal=normal, force=fn[:, None] * normal, fn=fn,
                            ft=np.zeros_like(normal), branch=d[:, None] * normal, point=np.zeros_like(normal),
                            sliding=np.zeros(n_gg + n_ss, bool), n_discs=np.ones(n_gg + n_ss, int))
    fits = network_anisotropy(contacts, np.diag([-1.0, 1.0]))
    weights = subset_weights(contacts, fits)
    p_gg, p_ss = n_gg * 3000.0 * 7.5e-3, n_ss * 500.0 * 1.5e-3
    assert weights["GG"] == pytest.approx(p_gg / (p_gg + p_ss), rel=0.02)
    assert weights["SS"] == pytest.approx(p_ss / (p_gg + p_ss), rel=0.02)
    assert sum(weights.values()) == pytest.approx(1.0)


def test_the_peak_is_resolved_to_the_bin_width():
    """A peak 0.3 % of strain wide at 2.15 % strain: frames 1 % apart miss it, 0.1 % bins find it."""
    strain = np.linspace(0.0, 0.1, 501)  # every 2e-4, as the servo intervals
    phi = 30.0 + 8.0 * np.exp(-(((strain - 0.0215) / 0.0015) ** 2))
    peak, where = binned_peak(strain, phi, 0.001)
    assert peak == pytest.approx(38.0, abs=0.5) and where == pytest.approx(0.0215, abs=0.001)  # a bin mean: 37.7
    frames = np.arange(0.0, 0.1, 0.01)
    assert np.interp(frames, strain, phi).max() < 36.0
