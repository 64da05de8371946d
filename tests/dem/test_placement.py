"""Random sequential placement: no disc overlap, inside the box, rigid poses, clear failures."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gsmtools.dem.placement import BoxFullError, Placement, place_bodies

DISC = np.array([[0.0, 0.0, 0.5]])
ROD = np.array([[-0.35, 0.0, 0.3], [0.0, 0.0, 0.36], [0.35, 0.0, 0.3]])
HOOK = np.array([[-0.3, -0.1, 0.25], [0.0, 0.05, 0.3], [0.3, 0.2, 0.2], [0.35, 0.45, 0.15]])  # asymmetric
SHAPES = [DISC, ROD, HOOK]


def owners(p: Placement) -> np.ndarray:
    return np.repeat(np.arange(len(p.x)), p.n_discs)


def assert_no_overlap(x, y, r, body):
    """Exact check: discs of different bodies are never closer than the sum of their radii."""
    xy = np.column_stack([x, y])
    pairs = cKDTree(xy).query_pairs(2.0 * r.max(), output_type="ndarray")
    pairs = pairs[body[pairs[:, 0]] != body[pairs[:, 1]]]
    gap = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1) - r[pairs[:, 0]] - r[pairs[:, 1]]
    assert len(pairs) == 0 or gap.min() >= -1e-12


def assert_inside(x, y, r, box):
    xlo, xhi, ylo, yhi = box
    assert (x - r >= xlo).all() and (x + r <= xhi).all() and (y - r >= ylo).all() and (y + r <= yhi).all()


def test_mixed_shapes_placed_without_overlap_inside_box():
    box = (0.0, 30.0, -5.0, 25.0)
    queue = np.random.default_rng(0).integers(3, size=500)
    p = place_bodies(box, SHAPES, queue, np.random.default_rng(1))
    assert len(p.x) == 500
    assert np.array_equal(p.n_discs, [len(SHAPES[t]) for t in queue])
    assert_no_overlap(p.disc_x, p.disc_y, p.disc_r, owners(p))
    assert_inside(p.disc_x, p.disc_y, p.disc_r, box)
    assert ((p.angle >= 0) & (p.angle < 2 * np.pi)).all()
    # the disc-level check lets bodies closer than their bounding circles allow
    bound = np.array([np.max(np.hypot(s[:, 0], s[:, 1]) + s[:, 2]) for s in SHAPES])[queue]
    centres = np.column_stack([p.x, p.y])
    close = cKDTree(centres).query_pairs(2 * bound.max(), output_type="ndarray")
    dist = np.linalg.norm(centres[close[:, 0]] - centres[close[:, 1]], axis=1)
    assert np.any(dist < bound[close[:, 0]] + bound[close[:, 1]])


def test_discs_are_the_shape_rotated_and_translated():
    queue = np.array([2, 1, 2, 0, 2])
    p = place_bodies((0.0, 10.0, 0.0, 10.0), SHAPES, queue, np.random.default_rng(3))
    for b, t in enumerate(queue):
        s = SHAPES[t]
        c, si = np.cos(p.angle[b]), np.sin(p.angle[b])
        sl = slice(p.disc_start[b], p.disc_start[b + 1])
        expect_x = p.x[b] + c * s[:, 0] - si * s[:, 1]
        expect_y = p.y[b] + si * s[:, 0] + c * s[:, 1]
        assert np.allclose(p.disc_x[sl], expect_x, atol=1e-12) and np.allclose(p.disc_y[sl], expect_y, atol=1e-12)
        assert np.array_equal(p.disc_r[sl], s[:, 2])
        xy = np.column_stack([p.disc_x[sl], p.disc_y[sl]])
        d_placed = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        d_shape = np.linalg.norm(s[:, None, :2] - s[None, :, :2], axis=-1)
        assert np.allclose(d_placed, d_shape, atol=1e-12)


def test_small_bodies_fill_gaps_around_obstacles():
    box = (0.0, 20.0, 0.0, 20.0)
    big = place_bodies(box, [3.0 * ROD], np.zeros(20, dtype=int), np.random.default_rng(4))
    small = place_bodies(box, [0.4 * DISC], np.zeros(400, dtype=int), np.random.default_rng(5), obstacles=big)
    x = np.concatenate([big.disc_x, small.disc_x])
    y = np.concatenate([big.disc_y, small.disc_y])
    r = np.concatenate([big.disc_r, small.disc_r])
    body = np.concatenate([owners(big), len(big.x) + owners(small)])
    assert_no_overlap(x, y, r, body)
    assert_inside(x, y, r, box)


def test_same_generator_state_same_placement():
    queue = np.array([0, 1, 2] * 30)
    a = place_bodies((0, 12, 0, 12), SHAPES, queue, np.random.default_rng(9))
    b = place_bodies((0, 12, 0, 12), SHAPES, queue, np.random.default_rng(9))
    c = place_bodies((0, 12, 0, 12), SHAPES, queue, np.random.default_rng(10))
    assert np.array_equal(a.disc_x, b.disc_x) and np.array_equal(a.angle, b.angle)
    assert not np.array_equal(a.x, c.x)


def test_empty_queue_gives_empty_placement():
    p = place_bodies((0, 1, 0, 1), [DISC], np.zeros(0, dtype=int), np.random.default_rng(0))
    assert len(p.x) == 0 and len(p.disc_x) == 0 and list(p.disc_start) == [0]


def test_overfull_box_raises_box_full_error():
    # 60 unit discs in a 8 x 8 box: solid fraction 0.74, beyond random sequential saturation (0.547)
    with pytest.raises(BoxFullError, match="too full"):
        place_bodies((0, 8, 0, 8), [DISC], np.zeros(60, dtype=int), np.random.default_rng(0), max_failures=5000)


def test_shape_larger_than_box_raises():
    with pytest.raises(ValueError, match="cannot fit"):
        place_bodies((0, 0.9, 0, 5), [DISC], np.zeros(1, dtype=int), np.random.default_rng(0))
