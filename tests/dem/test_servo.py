"""Servo walls: signs, symmetry of a pair, clipping, and the approach at full speed."""

import numpy as np

from gsmtools.dem.servo import servo_velocities, wall_lengths, wall_stresses

WALLS = np.array([0.0, 0.1, 0.0, 0.2])  # 0.1 m wide, 0.2 m high


def test_stresses_are_forces_over_wall_length():
    forces = np.array([2e4, 2e4, 1e4, 1e4])
    np.testing.assert_allclose(wall_lengths(WALLS), [0.2, 0.2, 0.1, 0.1])
    np.testing.assert_allclose(wall_stresses(forces, WALLS), [1e5, 1e5, 1e5, 1e5])


def test_walls_open_when_stress_is_high_and_close_when_low():
    contacts = np.full(4, 10.0)
    high = servo_velocities(np.array([6e4, 6e4, 3e4, 3e4]), contacts, WALLS, 2e5, 1e9, 1e8, 1e-4, 10.0)
    assert high[0] < 0 < high[1] and high[2] < 0 < high[3]  # every wall moves outwards
    low = servo_velocities(np.array([3.6e4, 3.6e4, 1.8e4, 1.8e4]), contacts, WALLS, 2e5, 1e9, 1e8, 1e-4, 10.0)
    assert low[0] > 0 > low[1] and low[2] > 0 > low[3]


def test_a_pair_moves_symmetrically_on_its_mean_stress():
    v = servo_velocities(np.array([5e4, 3e4, 2e4, 2e4]), np.full(4, 10.0), WALLS, 2e5, 1e9, 1e8, 1e-4, 10.0)
    assert v[0] == -v[1]
    assert v[2] == -v[3] == 0.0  # the y pair is at its target


def test_clipped_and_full_speed_when_far_below_target():
    v = servo_velocities(np.zeros(4), np.zeros(4), WALLS, 2e5, 1e9, 1e8, 1e-4, 0.5)
    np.testing.assert_allclose(v, [0.5, -0.5, 0.5, -0.5])
    v = servo_velocities(np.full(4, 1e9), np.full(4, 10.0), WALLS, 2e5, 1e9, 1e8, 1e-4, 0.5)
    np.testing.assert_allclose(np.abs(v), 0.5)


def test_inactive_walls_stay():
    v = servo_velocities(np.zeros(4), np.zeros(4), WALLS, 2e5, 1e9, 1e8, 1e-4, 0.5,
                         active=np.array([True, True, False, False]))
    assert v[2] == v[3] == 0.0 and v[0] > 0
