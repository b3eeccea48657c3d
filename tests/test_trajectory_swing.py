"""The desired trajectory against its closed form, and the swing-foot path's endpoints and continuity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from a1studio.control.swing import raibert_foothold, swing_point
from a1studio.control.trajectory import DesiredTrajectory

DT = 0.001


def run(trajectory: DesiredTrajectory, seconds: float, vx=0.0, vy=0.0, wz=0.0, height=0.28, ground=0.0, follow=True):
    """Step the trajectory; the 'actual' robot follows the desired point exactly (no lag) unless told not to."""
    desired = None
    start, start_yaw = np.array([*trajectory.base_xy_m, height]), trajectory.yaw_rad
    for _ in range(round(seconds / DT)):
        actual = desired.pos_m if (desired is not None and follow) else start
        actual_yaw = desired.yaw_rad if (desired is not None and follow) else start_yaw
        desired = trajectory.step(vx, vy, wz, height, np.zeros(2), ground, actual, actual_yaw, DT)
    return desired


def test_a_straight_command_ramps_at_the_acceleration_limit_then_integrates_to_a_straight_line():
    """Each speed rises by a dt per tick until it meets the command: after T the path has covered
    v (T - v / (2 a) + dt / 2), the exact sum of the discrete ramp and the straight run."""
    accel = 1.0
    trajectory = DesiredTrajectory(accel_mps2=accel)
    trajectory.reset(np.array([0.1, -0.2, 0.28]), 0.0, 0.0)
    d = run(trajectory, 0.05, vx=0.2, vy=-0.1)
    np.testing.assert_allclose(d.vel_mps, [0.05, -0.05, 0.0], atol=1e-12)  # still ramping at 1 m/s^2
    trajectory.reset(np.array([0.1, -0.2, 0.28]), 0.0, 0.0)
    t = 2.0
    d = run(trajectory, t, vx=0.2, vy=-0.1)
    covered = [v * (t - abs(v) / (2 * accel) + DT / 2) for v in (0.2, -0.1)]
    np.testing.assert_allclose(d.pos_m[:2], np.array([0.1, -0.2]) + covered, atol=1e-9)
    np.testing.assert_allclose(d.vel_mps, [0.2, -0.1, 0.0], atol=1e-12)
    assert d.yaw_rad == 0.0 and d.yaw_rate_radps == 0.0


@pytest.mark.parametrize("vx, vy, wz", [(0.2, 0.0, 0.5), (0.1, 0.05, -0.3)])
def test_a_turning_command_follows_the_circle(vx, vy, wz):
    """Constant heading-frame velocity and yaw rate (no acceleration limit): x' = R(yaw) v, yaw = wz t,
    integrated in closed form."""
    trajectory = DesiredTrajectory(accel_mps2=math.inf, yaw_accel_radps2=math.inf)
    trajectory.reset(np.array([0.0, 0.0, 0.28]), 0.0, 0.0)
    t = 3.0
    d = run(trajectory, t, vx=vx, vy=vy, wz=wz)
    s, c = math.sin(wz * t), math.cos(wz * t)
    expected = np.array([(vx * s + vy * (c - 1.0)) / wz, (vx * (1.0 - c) + vy * s) / wz])
    np.testing.assert_allclose(d.pos_m[:2], expected, atol=2 * math.hypot(vx, vy) * abs(wz) * t * DT + 1e-9)
    assert d.yaw_rad == pytest.approx(wz * t, abs=1e-9)


def test_the_height_ramps_at_its_rate_and_the_ground_follows_with_its_time_constant():
    trajectory = DesiredTrajectory(height_rate_mps=0.15, ground_tau_s=0.25)
    trajectory.reset(np.array([0.0, 0.0, 0.28]), 0.0, 0.0)
    d = run(trajectory, 0.4, height=0.20, ground=0.05)
    assert d.height_m == pytest.approx(0.28 - 0.15 * 0.4, abs=1e-9)  # still ramping: 0.08 m needs 0.53 s
    d = run(trajectory, 0.2, height=0.20, ground=0.05)
    assert d.height_m == pytest.approx(0.20, abs=1e-12)  # arrived, and stays
    ground_after = 0.05 * (1.0 - (1.0 - DT / 0.25) ** 600)  # first-order lag, 0.6 s
    assert d.pos_m[2] - d.height_m == pytest.approx(ground_after, abs=1e-9)


def test_the_desired_point_never_runs_away_from_a_stuck_robot():
    trajectory = DesiredTrajectory(max_position_error_m=0.12, max_yaw_error_rad=0.3)
    trajectory.reset(np.array([0.0, 0.0, 0.28]), 0.0, 0.0)
    d = run(trajectory, 5.0, vx=0.3, wz=0.5, follow=False)  # the robot stays at the origin, yaw 0
    assert math.hypot(*d.pos_m[:2]) == pytest.approx(0.12, abs=1e-3)
    assert abs(d.yaw_rad) == pytest.approx(0.3, abs=1e-3)


def test_the_swing_path_starts_and_ends_at_rest_on_its_endpoints():
    start, end, height, duration = np.array([0.1, -0.1, 0.02]), np.array([0.2, -0.12, 0.05]), 0.08, 0.3
    p0, v0 = swing_point(start, end, 0.0, height, duration)
    p1, v1 = swing_point(start, end, 1.0, height, duration)
    np.testing.assert_allclose(p0, start, atol=1e-12)
    np.testing.assert_allclose(p1, end, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(v1, 0.0, atol=1e-12)
    mid, _ = swing_point(start, end, 0.5, height, duration)
    np.testing.assert_allclose(mid, 0.5 * (start + end) + [0.0, 0.0, height], atol=1e-12)  # the bump's top
    np.testing.assert_allclose(swing_point(start, end, 1.5, height, duration)[0], end)  # clamped past the end


def test_the_swing_velocity_is_the_derivative_of_the_path():
    start, end, height, duration = np.array([0.0, 0.0, 0.02]), np.array([0.15, 0.03, 0.02]), 0.08, 0.3
    steps = 3000
    positions = np.array([swing_point(start, end, k / steps, height, duration)[0] for k in range(steps + 1)])
    velocities = np.array([swing_point(start, end, k / steps, height, duration)[1] for k in range(steps + 1)])
    dt = duration / steps
    numeric = np.gradient(positions, dt, axis=0)
    np.testing.assert_allclose(numeric[1:-1], velocities[1:-1], atol=1e-3)
    assert np.max(np.linalg.norm(np.diff(positions, axis=0), axis=1)) < 1e-3  # continuous: no jumps


def test_the_raibert_foothold_is_half_a_stance_ahead_and_corrects_the_velocity_error():
    hip, v_des, stance, gain = np.array([0.2, -0.13]), np.array([0.1, 0.05]), 0.9, 0.03
    on_track = raibert_foothold(hip, v_des, v_des, stance, gain, 0.0, np.array([0.19, -0.13]))
    np.testing.assert_allclose(on_track, hip + v_des * stance / 2, atol=1e-12)
    too_fast = raibert_foothold(hip, v_des + [0.2, 0.0], v_des, stance, gain, 0.0, np.array([0.19, -0.13]))
    np.testing.assert_allclose(too_fast - on_track, [gain * 0.2, 0.0], atol=1e-12)
    turning = raibert_foothold(hip, v_des, v_des, stance, gain, 0.4, np.array([0.19, -0.13]))
    np.testing.assert_allclose(turning - on_track, 0.4 * stance / 2 * np.array([0.13, 0.19]), atol=1e-12)
