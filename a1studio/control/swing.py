"""Swing-leg trajectories and footholds, world frame, metres and seconds.

The foot moves from its lift-off point to the foothold with a smoothstep in
x and y and a sin^2 bump of `height_m` in z, so position and velocity are
continuous at lift-off and touchdown. Footholds follow the Raibert
heuristic: under the hip at mid-stance, corrected by the velocity error.
"""

from __future__ import annotations

import numpy as np


def swing_point(start_m: np.ndarray, end_m: np.ndarray, progress: float, height_m: float,
                duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and velocity [m/s] of a swing foot at `progress` in [0, 1]."""
    u = min(max(progress, 0.0), 1.0)
    s = 0.5 - 0.5 * np.cos(np.pi * u)
    ds = 0.5 * np.pi * np.sin(np.pi * u) / duration_s
    delta = end_m - start_m
    position = start_m + s * delta
    velocity = ds * delta
    position[2] += height_m * np.sin(np.pi * u) ** 2
    velocity[2] += height_m * np.pi * np.sin(2 * np.pi * u) / duration_s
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
