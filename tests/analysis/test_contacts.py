"""Body-level merge of disc contacts, contact types and the rattler rule."""

import numpy as np
import pytest

from gsmtools.analysis.contacts import Bodies, WallContacts, merge_contacts, rattlers

from analysis_factory import square_of_four


def two_clumps():
    """Body 1 (coarse, centre 0, 0) and body 2 (coarse, centre 0.02, 0) touching at two disc pairs,
    one listed from body 2 to body 1 and one the other way; body 3 (sand) touches body 2 once."""
    bodies = Bodies.from_table({"id": np.array([3, 1, 2]), "class": np.array(["sand", "coarse", "coarse"]),
                                "x": np.array([0.03, 0.0, 0.02]), "y": np.zeros(3)})
    contacts = {
        "body1": np.array([2, 1, 3]), "body2": np.array([1, 2, 2]),
        # normals from atom 2 to atom 1; forces on atom 1
        "normal": np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]]),
        "fn": np.array([100.0, 300.0, 50.0]),
        "ft": np.array([[0.0, 10.0], [0.0, -20.0], [0.0, 25.0]]),
        "point": np.array([[0.01, 0.002], [0.01, -0.002], [0.025, 0.0]]),
    }
    return bodies, contacts


def test_two_disc_contacts_of_one_pair_merge_into_one_with_the_summed_force():
    bodies, contacts = two_clumps()
    merged = merge_contacts(bodies, contacts, mu=0.5, sliding_threshold=0.9999)
    assert len(merged) == 2
    k = np.flatnonzero((bodies.id[merged.i1] == 1) & (bodies.id[merged.i2] == 2))[0]
    # on body 1: -(100 n + ft) of the first record (it acts on body 2), plus the second record
    expected = -(np.array([100.0, 10.0])) + np.array([-300.0, -20.0])
    assert np.allclose(merged.force[k], expected)
    assert np.allclose(merged.normal[k], [-1.0, 0.0])
    assert merged.fn[k] == pytest.approx(400.0)
    assert np.allclose(merged.ft[k], [0.0, -30.0])
    assert np.allclose(merged.branch[k], [-0.02, 0.0])  # centre of body 1 minus centre of body 2
    assert np.allclose(merged.point[k], [0.01, -0.001])  # weighted by fn 100 and 300
    assert merged.n_discs[k] == 2


def test_contact_types_and_sliding():
    bodies, contacts = two_clumps()
    merged = merge_contacts(bodies, contacts, mu=0.5, sliding_threshold=0.9999)
    kinds = {(int(bodies.id[a]), int(bodies.id[b])): int(t) for a, b, t in zip(merged.i1, merged.i2, merged.kind)}
    assert kinds == {(1, 2): 0, (2, 3): 1}
    sliding = {(int(bodies.id[a]), int(bodies.id[b])): bool(s) for a, b, s in zip(merged.i1, merged.i2, merged.sliding)}
    assert sliding == {(1, 2): False, (2, 3): True}  # |ft| = 25 = 0.5 * 50: at the Coulomb limit
    frictionless = merge_contacts(bodies, contacts, mu=0.0, sliding_threshold=0.9999)
    assert not frictionless.sliding.any()


def test_unknown_body_in_a_contact_is_an_error():
    bodies, contacts = two_clumps()
    contacts["body2"] = np.array([1, 2, 9])
    with pytest.raises(ValueError, match=r"\[9\]"):
        merge_contacts(bodies, contacts, mu=0.5, sliding_threshold=0.9999)


def test_rattlers_have_fewer_than_two_contacts_walls_included():
    table, contacts, walls, _ = square_of_four(0.01, 1.0, 1.0)
    bodies = Bodies.from_table(table)
    merged = merge_contacts(bodies, contacts, 0.5, 0.9999)
    wall_contacts = WallContacts.from_table(walls, bodies)
    assert not rattlers(bodies, merged, wall_contacts).any()
    keep = np.array([True, False, False, False])  # body 1 keeps only its contact with body 2
    lone = merge_contacts(bodies, {k: v[keep] for k, v in contacts.items()}, 0.5, 0.9999)
    no_walls = WallContacts.from_table({k: v[:0] for k, v in walls.items()}, bodies)
    assert rattlers(bodies, lone, no_walls).tolist() == [True, True, True, True]
    assert rattlers(bodies, lone, wall_contacts).tolist() == [False, False, False, False]
