"""Swing-leg trajectories, footholds and joint targets; world frame, metres, seconds.

The foot moves from its lift-off point to the foothold with a smoothstep in
x and y and a sin^2 bump of `height_m` in z, so position and velocity are
continuous at lift-off and touchdown. Footholds follow the Raibert
heuristic: under the hip at mid-stance, corrected by the velocity error,
laid out around the nominal COM so support lines pass under it. The hip is
the trunk's estimated one (the controller passes the estimate less the
walk's COM shift), never the desired path's: a foothold planned from where
the trunk should be leaves a displaced trunk beside its support line. The joint
targets come from analytic inverse kinematics. The robot's figures come from
its model (a1studio.control.model_facts: `geometry` is
`RobotFacts.leg_geometry`, `nominal_feet_xy_m` its `nominal_feet_xy_m`).
Compiled (runs every tick).
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.kinematics import foot_inverse
from a1studio.control.rotation import cross3


@njit
def swing_point(
    start_m: np.ndarray, end_m: np.ndarray, progress: float, height_m: float, duration_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and velocity [m/s] of a swing foot at `progress` in [0, 1]."""
    u = min(max(progress, 0.0), 1.0)
    s = 0.5 - 0.5 * math.cos(math.pi * u)
    ds = 0.5 * math.pi * math.sin(math.pi * u) / duration_s
    delta = end_m - start_m
    position = start_m + s * delta
    velocity = ds * delta
    position[2] += height_m * math.sin(math.pi * u) ** 2
    velocity[2] += height_m * math.pi * math.sin(2 * math.pi * u) / duration_s
    return position, velocity


@njit
def raibert_foothold(
    hip_at_touchdown_m: np.ndarray,
    velocity_mps: np.ndarray,
    velocity_desired_mps: np.ndarray,
    stance_duration_s: float,
    gain_s: float,
    yaw_rate_radps: float,
    hip_from_center_m: np.ndarray,
) -> np.ndarray:
    """Foothold (x, y) [m] for a hip that will be at `hip_at_touchdown_m` (x, y).

    Half the stance is spent behind and half ahead of the hip; a yaw rate
    moves the hip sideways around the centre during stance.
    """
    turn = yaw_rate_radps * stance_duration_s / 2.0 * np.array([-hip_from_center_m[1], hip_from_center_m[0]])
    return (
        hip_at_touchdown_m
        + velocity_desired_mps * stance_duration_s / 2.0
        + gain_s * (velocity_mps - velocity_desired_mps)
        + turn
    )


@njit
def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b for a 3x3 system by Cramer's rule; zero if a is (near) singular."""
    c00, c01, c02 = (
        a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1],
        a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2],
        a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1],
    )
    det = a[0, 0] * c00 + a[1, 0] * c01 + a[2, 0] * c02
    if abs(det) < 1e-12:
        return np.zeros(3)
    c10, c11, c12 = (
        a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2],
        a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0],
        a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2],
    )
    c20, c21, c22 = (
        a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0],
        a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1],
        a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0],
    )
    return (
        np.array(
            [
                c00 * b[0] + c01 * b[1] + c02 * b[2],
                c10 * b[0] + c11 * b[1] + c12 * b[2],
                c20 * b[0] + c21 * b[1] + c22 * b[2],
            ]
        )
        / det
    )


@njit
def swing_joints(
    leg: int,
    progress: float,
    start_m: np.ndarray,
    base_xy_m: np.ndarray,
    yaw_rad: float,
    vel_xy_desired: np.ndarray,
    wz_radps: float,
    com_body_m: np.ndarray,
    raibert_k_s: float,
    height_m: float,
    swing_duration_s: float,
    stance_duration_s: float,
    ground_plane: np.ndarray,
    pos_m: np.ndarray,
    vel_mps: np.ndarray,
    rot: np.ndarray,
    jacobian: np.ndarray,
    gyro_radps: np.ndarray,
    geometry: np.ndarray,
    nominal_feet_xy_m: np.ndarray,
    foot_radius_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_des, dq_des, foothold) of a swing `leg` at `progress`, lifted off at `start_m` (world).

    base_xy_m: the estimated trunk position less the walk's COM shift; yaw_rad: the desired yaw; pos_m,
    vel_mps, rot: the estimated trunk state; ground_plane: z = a + b x + c y.
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    local = nominal_feet_xy_m[leg] + com_body_m[:2]
    nominal = np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])
    remaining_s = (1.0 - progress) * swing_duration_s
    hip_xy = base_xy_m + nominal + vel_xy_desired * remaining_s
    xy = raibert_foothold(hip_xy, vel_mps[:2], vel_xy_desired, stance_duration_s, raibert_k_s, wz_radps, nominal)
    ground_z = ground_plane[0] + ground_plane[1] * xy[0] + ground_plane[2] * xy[1]
    target = np.array([xy[0], xy[1], ground_z + foot_radius_m])
    pos_w, vel_w = swing_point(start_m, target, progress, height_m, swing_duration_s)
    pos_b = rot.T @ (pos_w - pos_m)
    vel_b = rot.T @ (vel_w - vel_mps) - cross3(gyro_radps, pos_b)
    return foot_inverse(leg, pos_b, geometry), solve3(jacobian, vel_b), target
