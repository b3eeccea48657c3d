"""The desired trunk trajectory, integrated from the operator's velocity command.

Odometry frame (see estimator). The command (vx, vy) is in the heading frame
(rotated by the desired yaw), wz about world z. Desired accelerations are
zero, as in the paper. Roll and pitch are desired level. The height is
above the ground under the feet and moves at most `height_rate_mps`.
If the robot falls behind, the desired point is dragged along so the
position error never exceeds `max_position_error_m` (no wind-up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from a1studio.control.rotation import rot_z


@dataclass
class Desired:
    pos_m: np.ndarray  # trunk origin including the walk's COM shift
    vel_mps: np.ndarray
    base_pos_m: np.ndarray  # the path without the COM shift
    yaw_rad: float
    yaw_rate_radps: float
    rot: np.ndarray
    height_m: float

    @property
    def omega_radps(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.yaw_rate_radps])


class DesiredTrajectory:
    def __init__(self, height_rate_mps: float = 0.15, max_position_error_m: float = 0.12,
                 max_yaw_error_rad: float = 0.3, ground_tau_s: float = 0.25):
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
        self.base_xy_m = np.array(pos_m[:2], dtype=float)
        self.yaw_rad = yaw_rad
        self.height_m = float(pos_m[2] - ground_m)
        self.ground_m = ground_m
        self._offset_prev = np.zeros(2)
        self._started = True

    def step(self, vx_mps: float, vy_mps: float, wz_radps: float, height_m: float, com_offset_m: np.ndarray,
             ground_m: float, actual_pos_m: np.ndarray, actual_yaw_rad: float, dt_s: float) -> Desired:
        heading = rot_z(self.yaw_rad)
        vel_xy = heading[:2, :2] @ np.array([vx_mps, vy_mps])
        self.base_xy_m = self.base_xy_m + vel_xy * dt_s
        self.yaw_rad += wz_radps * dt_s
        step = self.height_rate_mps * dt_s
        self.height_m += min(max(height_m - self.height_m, -step), step)
        self.ground_m += min(dt_s / self.ground_tau_s, 1.0) * (ground_m - self.ground_m)

        offset_world = heading[:2, :2] @ com_offset_m
        offset_rate = (offset_world - self._offset_prev) / dt_s if self._started else np.zeros(2)
        self._offset_prev = offset_world
        self._started = True

        # No wind-up: keep the desired point within reach of the robot.
        lag = self.base_xy_m + offset_world - actual_pos_m[:2]
        distance = float(np.linalg.norm(lag))
        if distance > self.max_position_error_m:
            self.base_xy_m -= lag * (1 - self.max_position_error_m / distance)
        yaw_lag = (self.yaw_rad - actual_yaw_rad + np.pi) % (2 * np.pi) - np.pi
        if abs(yaw_lag) > self.max_yaw_error_rad:
            self.yaw_rad -= yaw_lag - np.sign(yaw_lag) * self.max_yaw_error_rad

        z = self.ground_m + self.height_m
        base = np.array([self.base_xy_m[0], self.base_xy_m[1], z])
        pos = base + np.array([offset_world[0], offset_world[1], 0.0])
        vel = np.array([vel_xy[0] + offset_rate[0], vel_xy[1] + offset_rate[1], 0.0])
        return Desired(pos, vel, base, self.yaw_rad, wz_radps, rot_z(self.yaw_rad), self.height_m)
