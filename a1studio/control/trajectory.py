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


class DesiredTrajectory:
    """Integrates the operator's command into a desired trajectory (see module docstring)."""
    def __init__(self, height_rate_mps: float = 0.15, max_position_error_m: float = 0.12,
                 max_yaw_error_rad: float = 0.3, ground_tau_s: float = 0.25, accel_mps2: float = 1.0,
                 yaw_accel_radps2: float = 2.0):
        self.accel_mps2 = accel_mps2
        self.yaw_accel_radps2 = yaw_accel_radps2
        self.vx_mps = self.vy_mps = self.wz_radps = 0.0
        self.height_rate_mps = height_rate_mps
        self.max_position_error_m = max_position_error_m
        self.max_yaw_error_rad = max_yaw_error_rad
        self.ground_tau_s = ground_tau_s
        self.base_xy_m = np.zeros(2)
        self.yaw_rad = 0.0
        self.height_m = 0.0
        self.ground_m = 0.0
        self._offset_prev = np.zeros(2)
        self._started = False

    def reset(self, pos_m: np.ndarray, yaw_rad: float, ground_m: float) -> None:
        """Start the trajectory at the trunk's position [m], yaw [rad] and the ground height below [m]."""
        self.base_xy_m = np.array(pos_m[:2], dtype=float)
        self.yaw_rad = yaw_rad
        self.height_m = float(pos_m[2] - ground_m)
        self.ground_m = ground_m
        self._offset_prev = np.zeros(2)
        self._started = True
        self.vx_mps = self.vy_mps = self.wz_radps = 0.0

    def step(self, vx_mps: float, vy_mps: float, wz_radps: float, height_m: float, com_offset_m: np.ndarray,
             ground_m: float, actual_pos_m: np.ndarray, actual_yaw_rad: float, dt_s: float) -> Desired:
        """Advance by `dt_s` under the command (heading-frame vx, vy [m/s], yaw rate [rad/s], height [m]);
        `com_offset_m` is the gait's trunk shift (heading frame), `actual_*` the estimate the desired point is
        kept within reach of."""
        # Plain floats: this runs every tick and numpy's per-call cost dominates at this size.
        dv, dw = self.accel_mps2 * dt_s, self.yaw_accel_radps2 * dt_s
        self.vx_mps += min(max(vx_mps - self.vx_mps, -dv), dv)
        self.vy_mps += min(max(vy_mps - self.vy_mps, -dv), dv)
        self.wz_radps += min(max(wz_radps - self.wz_radps, -dw), dw)
        vx_mps, vy_mps, wz_radps = self.vx_mps, self.vy_mps, self.wz_radps
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        vel_x, vel_y = c * vx_mps - s * vy_mps, s * vx_mps + c * vy_mps
        base_x, base_y = float(self.base_xy_m[0]) + vel_x * dt_s, float(self.base_xy_m[1]) + vel_y * dt_s
        self.yaw_rad += wz_radps * dt_s
        step = self.height_rate_mps * dt_s
        self.height_m += min(max(height_m - self.height_m, -step), step)
        self.ground_m += min(dt_s / self.ground_tau_s, 1.0) * (ground_m - self.ground_m)

        ox, oy = float(com_offset_m[0]), float(com_offset_m[1])
        offset_x, offset_y = c * ox - s * oy, s * ox + c * oy
        if self._started:
            rate_x = (offset_x - float(self._offset_prev[0])) / dt_s
            rate_y = (offset_y - float(self._offset_prev[1])) / dt_s
        else:
            rate_x = rate_y = 0.0
        self._offset_prev = np.array([offset_x, offset_y])
        self._started = True

        # No wind-up: keep the desired point within reach of the robot.
        lag_x = base_x + offset_x - float(actual_pos_m[0])
        lag_y = base_y + offset_y - float(actual_pos_m[1])
        distance = math.hypot(lag_x, lag_y)
        if distance > self.max_position_error_m:
            shrink = 1.0 - self.max_position_error_m / distance
            base_x, base_y = base_x - lag_x * shrink, base_y - lag_y * shrink
        self.base_xy_m = np.array([base_x, base_y])
        yaw_lag = (self.yaw_rad - actual_yaw_rad + math.pi) % (2 * math.pi) - math.pi
        if abs(yaw_lag) > self.max_yaw_error_rad:
            self.yaw_rad -= yaw_lag - math.copysign(self.max_yaw_error_rad, yaw_lag)

        z = self.ground_m + self.height_m
        return Desired(np.array([base_x + offset_x, base_y + offset_y, z]),
                       np.array([vel_x + rate_x, vel_y + rate_y, 0.0]), np.array([base_x, base_y, z]),
                       np.array([vel_x, vel_y, 0.0]),
                       self.yaw_rad, wz_radps, rot_z(self.yaw_rad), self.height_m)
