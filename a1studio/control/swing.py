"""Swing-leg trajectories and footholds, world frame, metres and seconds.

The foot moves from its lift-off point to the foothold with a smoothstep in
x and y and a sin^2 bump of `height_m` in z, so position and velocity are
continuous at lift-off and touchdown. Footholds follow the Raibert
heuristic: under the hip at mid-stance, corrected by the velocity error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from a1studio.control.estimator import Estimate
from a1studio.control.gait import NOMINAL_FEET_XY_M
from a1studio.control.kinematics import FOOT_RADIUS_M, foot_inverse
from a1studio.control.rotation import cross, rot_z


def swing_point(start_m: np.ndarray, end_m: np.ndarray, progress: float, height_m: float,
                duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and velocity [m/s] of a swing foot at `progress` in [0, 1]."""
    u = min(max(float(progress), 0.0), 1.0)
    s = 0.5 - 0.5 * math.cos(math.pi * u)
    ds = 0.5 * math.pi * math.sin(math.pi * u) / duration_s
    delta = end_m - start_m
    position = start_m + s * delta
    velocity = ds * delta
    position[2] += height_m * math.sin(math.pi * u) ** 2
    velocity[2] += height_m * math.pi * math.sin(2 * math.pi * u) / duration_s
    return position, velocity


def raibert_foothold(hip_at_touchdown_m: np.ndarray, velocity_mps: np.ndarray, velocity_desired_mps: np.ndarray,
                     stance_duration_s: float, gain_s: float, yaw_rate_radps: float,
                     hip_from_center_m: np.ndarray) -> np.ndarray:
    """Foothold (x, y) [m] for a hip that will be at `hip_at_touchdown_m` (x, y).

    Half the stance is spent behind and half ahead of the hip; a yaw rate
    moves the hip sideways around the centre during stance.
    """
    turn = yaw_rate_radps * stance_duration_s / 2.0 * np.array([-hip_from_center_m[1], hip_from_center_m[0]])
    return (hip_at_touchdown_m + velocity_desired_mps * stance_duration_s / 2.0
            + gain_s * (velocity_mps - velocity_desired_mps) + turn)


@dataclass
class SwingTargets:
    """Joint targets of swing legs for one tick.

    The desired base path (without the walk's COM shift), heading, command
    and gait timing fix where each swing foot should be; footholds are laid
    out around the nominal COM so support lines pass under it.
    """

    base_pos_m: np.ndarray
    yaw_rad: float
    vx_mps: float
    vy_mps: float
    wz_radps: float
    com_body_m: np.ndarray
    raibert_k_s: float
    height_m: float
    swing_duration_s: float
    stance_duration_s: float

    def __post_init__(self) -> None:
        self._heading = rot_z(self.yaw_rad)[:2, :2]
        self._vel_xy = self._heading @ np.array([self.vx_mps, self.vy_mps])

    def joints(self, leg: int, progress: float, start_m: np.ndarray, est: Estimate,
               gyro_radps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_des, dq_des) of `leg` at swing `progress`, from its lift-off point `start_m` (world)."""
        remaining_s = (1.0 - progress) * self.swing_duration_s
        nominal = self._heading @ (NOMINAL_FEET_XY_M[leg] + self.com_body_m[:2])
        hip_xy = self.base_pos_m[:2] + nominal + self._vel_xy * remaining_s
        xy = raibert_foothold(hip_xy, est.vel_mps[:2], self._vel_xy, self.stance_duration_s, self.raibert_k_s,
                              self.wz_radps, nominal)
        target = np.array([xy[0], xy[1], est.ground_z(xy[0], xy[1]) + FOOT_RADIUS_M])
        pos_w, vel_w = swing_point(start_m, target, progress, self.height_m, self.swing_duration_s)
        pos_b = (pos_w - est.pos_m) @ est.rot
        vel_b = (vel_w - est.vel_mps) @ est.rot - cross(gyro_radps, pos_b)
        return foot_inverse(leg, pos_b), solve3(est.jacobians[leg], vel_b)


def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b for a 3x3 system by Cramer's rule; zero if a is (near) singular."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    b0, b1, b2 = b.tolist()
    c00, c01, c02 = a11 * a22 - a12 * a21, a02 * a21 - a01 * a22, a01 * a12 - a02 * a11
    det = a00 * c00 + a10 * c01 + a20 * c02
    if abs(det) < 1e-12:
        return np.zeros(3)
    c10, c11, c12 = a12 * a20 - a10 * a22, a00 * a22 - a02 * a20, a02 * a10 - a00 * a12
    c20, c21, c22 = a10 * a21 - a11 * a20, a01 * a20 - a00 * a21, a00 * a11 - a01 * a10
    return np.array([c00 * b0 + c01 * b1 + c02 * b2, c10 * b0 + c11 * b1 + c12 * b2,
                     c20 * b0 + c21 * b1 + c22 * b2]) / det
