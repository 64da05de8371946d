"""Servo walls: signs, symmetry of a pair, clipping, and the approach at full speed."""

import numpy as np
import pytest

from gsmtools.dem.servo import AdaptiveServo, axis_stiffness, servo_velocities, wall_lengths, wall_stresses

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


def _spring_axis_run(servo, true_stiffness: float, intervals: int, lag: int = 1) -> list[float]:
    """Drive ``servo`` on a model sample whose x-axis stress grows as ``true_stiffness`` (Pa/m) times
    the closure of its walls, seen ``lag`` intervals late (a wave needs time to cross a sample);
    return the relative x error after each interval."""
    target, tau, v_max = 2e5, 1e-4, 1.0
    walls = WALLS.copy()
    seen = [walls.copy()] * lag
    errors = []
    for _ in range(intervals):
        closure = (WALLS[1] - WALLS[0]) - (seen[0][1] - seen[0][0])
        sigma_x = 0.9 * target + true_stiffness * closure
        forces = np.array([sigma_x, sigma_x, target, target]) * wall_lengths(seen[0])
        v = servo.velocities(forces, np.full(4, 40.0), walls, target, tau, v_max)
        walls = walls + v * tau
        seen = seen[1:] + [walls.copy()]
        errors.append(sigma_x / target - 1.0)
    return errors


def test_adaptive_servo_learns_a_much_softer_sample():
    """A response 150x softer than the starting estimate (as a 1,000-body packing showed): the fixed
    estimate removes about 0.3 % of the error an interval, the adaptive one reaches 1e-3 within 150 intervals."""
    start = axis_stiffness(np.full(4, 40.0), WALLS, 1e9, 1e8)[0][0]
    fixed = AdaptiveServo(1e9, 1e8, dead_band=0.0)
    fixed.velocities = lambda *a, **k: servo_velocities(*a[:4], 1e9, 1e8, *a[4:6], stiffness=np.full(2, start))
    assert abs(_spring_axis_run(fixed, start / 150, 150)[-1]) > 0.03  # a third of the first error is left
    errors = _spring_axis_run(AdaptiveServo(1e9, 1e8, dead_band=2.5e-3), start / 150, 150)
    assert max(abs(e) for e in errors[-10:]) < 1e-3


@pytest.mark.parametrize("times, lag", [(3.0, 2), (1.0, 3), (0.1, 3)])
def test_adaptive_servo_settles_despite_a_late_response(times, lag):
    """Responses 3x stiffer than the start, or as stiff but seen three intervals late (a wave crossing
    a large sample), make the fixed loop overshoot; overshoots double the estimate until the loop is
    stable, and it settles inside the dead band with the stress never above twice the target."""
    start = axis_stiffness(np.full(4, 40.0), WALLS, 1e9, 1e8)[0][0]
    errors = np.array(_spring_axis_run(AdaptiveServo(1e9, 1e8, dead_band=2.5e-3), times * start, 200, lag=lag))
    assert np.abs(errors).max() < 1.0
    assert np.abs(errors[-20:]).max() < 2.5e-3


def test_engaged_axis_is_servoed_not_rammed():
    """Once an axis has reached half the target, a dip below it does not send its walls in at v_max."""
    servo = AdaptiveServo(1e9, 1e8, dead_band=0.0)
    servo.velocities(np.full(4, 2e5) * wall_lengths(WALLS), np.full(4, 10.0), WALLS, 2e5, 1e-4, 10.0)
    v = servo.velocities(np.full(4, 0.4e5) * wall_lengths(WALLS), np.full(4, 10.0), WALLS, 2e5, 1e-4, 10.0)
    assert 0 < v[0] < 10.0 and -10.0 < v[1] < 0
    fresh = AdaptiveServo(1e9, 1e8, dead_band=0.0)
    v = fresh.velocities(np.full(4, 0.4e5) * wall_lengths(WALLS), np.full(4, 10.0), WALLS, 2e5, 1e-4, 10.0)
    np.testing.assert_allclose(v, [10.0, -10.0, 10.0, -10.0])


def test_lateral_deviation_figures():
    """Lateral stresses alternating +-2 % interval by interval, one wall 5 % too high, the other 3 %
    too low. Worst interval: 7 %. Over each 1 % of strain the pair's mean is 1 % high, one wall 5 %.
    Mean absolute deviation of the pair's mean (3 and 1 % alternating) 2 %; of the walls
    (7, 3, 1, 5 %) 4 %."""
    from gsmtools.dem.stages import lateral_deviations

    strain = np.linspace(0.0, 0.05, 501)
    swing = 0.02 * np.where(np.arange(501) % 2 == 0, 1.0, -1.0)
    stress = 2e5 * np.column_stack([1.05 + swing, 0.97 + swing, np.full(501, 3.0), np.full(501, 3.0)])
    d = lateral_deviations(stress, strain, 2e5, 0.05)
    assert d["worst_lateral_deviation_after_1pct"] == pytest.approx(0.07)
    assert d["worst_lateral_deviation_per_1pct_strain"] == pytest.approx(0.01, abs=1e-3)
    assert d["worst_wall_deviation_per_1pct_strain"] == pytest.approx(0.05, abs=1e-3)
    assert d["mean_abs_lateral_deviation_after_1pct"] == pytest.approx(0.02, abs=1e-3)
    assert d["mean_abs_wall_deviation_after_1pct"] == pytest.approx(0.04, abs=1e-3)


def test_lateral_gains_remove_the_response_fraction_of_the_error_in_one_step():
    """Without dashpots a wall moving at g (sigma - sigma_0) for one step changes its n springs' stress by
    k n g dt / L = LATERAL_RESPONSE of the error; with dashpots eta the spring and dashpot terms share it."""
    from gsmtools.dem.servo import LATERAL_RESPONSE, lateral_gains

    walls = np.array([0.0, 0.1, 0.0, 0.2])  # wall length of the x walls: 0.2 m
    g = lateral_gains(np.array([20.0, 0.0, 5.0, 5.0]), np.zeros(2), walls, 1e9, 1e-6, 1e3, 2e5)
    assert g[0] * 1e9 * 20 * 1e-6 / 0.2 == pytest.approx(LATERAL_RESPONSE)
    assert g[1] * 1e9 * 1 * 1e-6 / 0.2 == pytest.approx(LATERAL_RESPONSE)  # no contact counts one
    damped = lateral_gains(np.array([20.0, 20.0, 5.0, 5.0]), np.array([2e4, 0.0]), walls, 1e9, 1e-6, 1e3, 2e5)
    spring, dashpot = damped[0] * 1e9 * 20 * 1e-6 / 0.2, damped[0] * 2e4 / 0.2
    assert spring + dashpot == pytest.approx(LATERAL_RESPONSE)
    assert dashpot == pytest.approx(spring)  # 2e4 N s/m per m = 1e9 * 20 * 1e-6
    slow = lateral_gains(np.array([0.0, 20.0, 5.0, 5.0]), np.zeros(2), walls, 1e9, 1e-6, 1.0, 2e5)
    assert slow[0] * 2e5 == pytest.approx(1.0)  # a wall without contacts closes in at the top speed


def test_the_last_interval_past_the_final_strain_joins_the_last_window():
    """A run ends a hair past its final strain (0.30000131 of 0.3 in the demo): that interval belongs to
    the last 1 % window, not to a window of its own that would report one interval's error."""
    from gsmtools.dem.stages import lateral_deviations

    strain = np.append(np.linspace(0.0, 0.3, 1401)[:-1], 0.30000131)
    lateral = np.full(1401, 2e5)
    lateral[-1] = 2e5 * 1.5  # one bad interval at the very end
    stress = np.column_stack([lateral, lateral, np.full(1401, 6e5), np.full(1401, 6e5)])
    d = lateral_deviations(stress, strain, 2e5, 0.3)
    assert d["worst_wall_deviation_per_1pct_strain"] == pytest.approx(0.5 / 47, rel=0.05)  # 1 in ~47 intervals
