"""The desired trunk trajectory, integrated from the operator's velocity command.

Odometry frame (see estimator). The command (vx, vy) is in the heading frame
(rotated by the desired yaw), wz about world z. The command is followed at
most at `accel_mps2` and `yaw_accel_radps2` (a step from the pad or a scenario
would otherwise jerk the trunk, and a trot started at full speed tips over).
Desired accelerations are zero, as in the paper. Roll and pitch are desired level. The height is
above the ground under the feet and moves at most `height_rate_mps`.
If the robot falls behind, the desired point is dragged along so the
position error never exceeds `max_position_error_m` (no wind-up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.rotation import rot_z


@dataclass
class Desired:
    """The desired trunk state of one tick (odometry frame): position [m], velocity [m/s], the path without the COM
    shift, yaw [rad], yaw rate [rad/s], rotation and height above the ground [m]."""

    pos_m: np.ndarray  # trunk origin including the walk's COM shift
    vel_mps: np.ndarray
    base_pos_m: np.ndarray  # the path without the COM shift
    base_vel_mps: np.ndarray  # its velocity: the rate-limited command, world frame
    yaw_rad: float
    yaw_rate_radps: float
    rot: np.ndarray
    height_m: float

    @property
    def omega_radps(self) -> np.ndarray:
        """Desired angular velocity [rad/s], world frame (level: yaw rate only)."""
        return np.array([0.0, 0.0, self.yaw_rate_radps])


# The trajectory's state vector: rate-limited command, base point, yaw, height, filtered ground, the
# previous COM shift (odometry frame) and whether a tick has run since the reset.
_VX, _VY, _WZ, _BASE_X, _BASE_Y, _YAW, _HEIGHT, _GROUND, _OFFSET_X, _OFFSET_Y, _STARTED = range(11)


class DesiredTrajectory:
    """Integrates the operator's command into a desired trajectory (see module docstring)."""

    def __init__(
        self,
        height_rate_mps: float = 0.15,
        max_position_error_m: float = 0.12,
        max_yaw_error_rad: float = 0.3,
        ground_tau_s: float = 0.25,
        accel_mps2: float = 1.0,
        yaw_accel_radps2: float = 2.0,
    ):
        self.accel_mps2 = accel_mps2
        self.yaw_accel_radps2 = yaw_accel_radps2
        self.height_rate_mps = height_rate_mps
        self.max_position_error_m = max_position_error_m
        self.max_yaw_error_rad = max_yaw_error_rad
        self.ground_tau_s = ground_tau_s
        self._state = np.zeros(11)  # see _VX ... _STARTED

    @property
    def base_xy_m(self) -> np.ndarray:
        """The desired path's point without the COM shift (odometry frame) [m] (2,)."""
        return self._state[_BASE_X : _BASE_Y + 1].copy()

    @property
    def yaw_rad(self) -> float:
        """The desired yaw [rad]."""
        return float(self._state[_YAW])

    @property
    def height_m(self) -> float:
        """The desired height above the ground [m] (rate-limited toward the command)."""
        return float(self._state[_HEIGHT])

    def reset(self, pos_m: np.ndarray, yaw_rad: float, ground_m: float) -> None:
        """Start the trajectory at the trunk's position [m], yaw [rad] and the ground height below [m]."""
        self._state[:] = 0.0
        self._state[_BASE_X], self._state[_BASE_Y] = float(pos_m[0]), float(pos_m[1])
        self._state[_YAW] = yaw_rad
        self._state[_HEIGHT] = float(pos_m[2] - ground_m)
        self._state[_GROUND] = ground_m
        self._state[_STARTED] = 1.0

    def step(
        self,
        vx_mps: float,
        vy_mps: float,
        wz_radps: float,
        height_m: float,
        com_offset_m: np.ndarray,
        ground_m: float,
        actual_pos_m: np.ndarray,
        actual_yaw_rad: float,
        dt_s: float,
    ) -> Desired:
        """Advance by `dt_s` under the command (heading-frame vx, vy [m/s], yaw rate [rad/s], height [m]);
        `com_offset_m` is the gait's trunk shift (heading frame), `actual_*` the estimate the desired point is
        kept within reach of."""
        pos, vel, base_pos, base_vel, rot = advance_desired(
            self._state,
            vx_mps,
            vy_mps,
            wz_radps,
            height_m,
            float(com_offset_m[0]),
            float(com_offset_m[1]),
            ground_m,
            float(actual_pos_m[0]),
            float(actual_pos_m[1]),
            actual_yaw_rad,
            dt_s,
            self.accel_mps2,
            self.yaw_accel_radps2,
            self.height_rate_mps,
            self.ground_tau_s,
            self.max_position_error_m,
            self.max_yaw_error_rad,
        )
        state = self._state
        return Desired(pos, vel, base_pos, base_vel, float(state[_YAW]), float(state[_WZ]), rot, float(state[_HEIGHT]))


@njit
def advance_desired(
    state,
    vx_mps,
    vy_mps,
    wz_radps,
    height_m,
    offset_x_heading_m,
    offset_y_heading_m,
    ground_m,
    actual_x_m,
    actual_y_m,
    actual_yaw_rad,
    dt_s,
    accel_mps2,
    yaw_accel_radps2,
    height_rate_mps,
    ground_tau_s,
    max_position_error_m,
    max_yaw_error_rad,
):
    """One tick of `DesiredTrajectory` on its state vector (in place, see _VX ...): returns the desired
    position, velocity, base position and base velocity (3,) each, odometry frame, and the rotation."""
    dv, dw = accel_mps2 * dt_s, yaw_accel_radps2 * dt_s
    state[_VX] += min(max(vx_mps - state[_VX], -dv), dv)
    state[_VY] += min(max(vy_mps - state[_VY], -dv), dv)
    state[_WZ] += min(max(wz_radps - state[_WZ], -dw), dw)
    vx_mps, vy_mps, wz_radps = state[_VX], state[_VY], state[_WZ]
    c, s = math.cos(state[_YAW]), math.sin(state[_YAW])
    vel_x, vel_y = c * vx_mps - s * vy_mps, s * vx_mps + c * vy_mps
    base_x, base_y = state[_BASE_X] + vel_x * dt_s, state[_BASE_Y] + vel_y * dt_s
    state[_YAW] += wz_radps * dt_s
    step = height_rate_mps * dt_s
    state[_HEIGHT] += min(max(height_m - state[_HEIGHT], -step), step)
    state[_GROUND] += min(dt_s / ground_tau_s, 1.0) * (ground_m - state[_GROUND])

    ox, oy = offset_x_heading_m, offset_y_heading_m
    offset_x, offset_y = c * ox - s * oy, s * ox + c * oy
    if state[_STARTED] != 0.0:
        rate_x = (offset_x - state[_OFFSET_X]) / dt_s
        rate_y = (offset_y - state[_OFFSET_Y]) / dt_s
    else:
        rate_x = rate_y = 0.0
    state[_OFFSET_X], state[_OFFSET_Y] = offset_x, offset_y
    state[_STARTED] = 1.0

    # No wind-up: keep the desired point within reach of the robot.
    lag_x = base_x + offset_x - actual_x_m
    lag_y = base_y + offset_y - actual_y_m
    distance = math.hypot(lag_x, lag_y)
    if distance > max_position_error_m:
        shrink = 1.0 - max_position_error_m / distance
        base_x, base_y = base_x - lag_x * shrink, base_y - lag_y * shrink
    state[_BASE_X], state[_BASE_Y] = base_x, base_y
    yaw_lag = (state[_YAW] - actual_yaw_rad + math.pi) % (2 * math.pi) - math.pi
    if abs(yaw_lag) > max_yaw_error_rad:
        state[_YAW] -= yaw_lag - math.copysign(max_yaw_error_rad, yaw_lag)

    z = state[_GROUND] + state[_HEIGHT]
    pos = np.array([base_x + offset_x, base_y + offset_y, z])
    vel = np.array([vel_x + rate_x, vel_y + rate_y, 0.0])
    return pos, vel, np.array([base_x, base_y, z]), np.array([vel_x, vel_y, 0.0]), rot_z(state[_YAW])
