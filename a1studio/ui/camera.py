"""Where a browser's camera goes: the framed three-quarter view and the follow step.

All in the world frame (z up) [m]. The *target* is the point the camera looks
at: the robot's trunk x, y at half the robot's standing height above its lowest
foot (`ROBOT_HEIGHT_M`; on flat ground a constant height, so the trunk's bobbing
does not shake the view). `framed_pose` puts the camera behind and to the right
of the robot's heading, `FRAME_ELEVATION_RAD` above the horizon, at the distance
where the robot's height (feet to trunk top) spans `VIEW_FRACTION` of the view's
height for the camera's vertical field of view (`framing_distance_m`).
`follow_shift_m` keeps a following camera's offset from the target constant: it
moves camera and look-at point together by how far the look-at point is from
the target. The user's orbit and zoom (the camera's position relative to its
look-at point) are kept, and anything that moves camera and look-at point
together is undone: viser's own keyboard camera movement (W/A/S/D/Q/E truck,
dolly and elevate both) cannot be turned off from the server, so a following
camera comes back to the robot as soon as such a key is let go.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ROBOT_HEIGHT_M = 0.35  # A1 standing: feet to the top of the trunk
VIEW_FRACTION = 0.33  # share of the view's height the robot spans when framed (>= 0.25 asked)
FRAME_ELEVATION_RAD = np.deg2rad(22.0)  # above the horizon
FRAME_AZIMUTH_RAD = np.deg2rad(-130.0)  # from the robot's heading, counter-clockwise: behind, to its right
FOLLOW_DEADBAND_M = 0.002


@dataclass(frozen=True)
class CameraPose:
    """A camera: its position, the point it looks at and its up direction (world) [m]."""

    position_m: np.ndarray
    look_at_m: np.ndarray
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)


def framing_distance_m(fov_rad: float, height_m: float = ROBOT_HEIGHT_M, fraction: float = VIEW_FRACTION,
                       elevation_rad: float = FRAME_ELEVATION_RAD) -> float:
    """Distance from the target at which a vertical segment of `height_m` centred on it spans `fraction` of the
    view's height, seen from `elevation_rad` above the horizon by a pinhole camera of vertical field of view
    `fov_rad` looking at its centre.

    The segment's ends at depth d -/+ (h/2) sin e project to +/-(h/2) cos e / (d -/+ (h/2) sin e) (image plane at
    unit depth, half-height tan(fov/2)); their span h d cos e / (d^2 - (h/2)^2 sin^2 e) = 2 f tan(fov/2) is a
    quadratic in d, of which this is the positive root.
    """
    t = np.tan(0.5 * fov_rad)
    a, s, c = 0.5 * height_m, np.sin(elevation_rad), np.cos(elevation_rad)
    k = 2.0 * fraction * t
    return float((height_m * c + np.sqrt((height_m * c) ** 2 + 4.0 * k * k * a * a * s * s)) / (2.0 * k))


def robot_target_m(trunk_m: np.ndarray, feet_m: np.ndarray) -> np.ndarray:
    """The look-at point for a robot with its trunk origin at `trunk_m` (3,) and feet at `feet_m` (4, 3): trunk
    x, y, half the robot's height above its lowest foot."""
    return np.array([trunk_m[0], trunk_m[1], float(np.min(feet_m[:, 2])) + 0.5 * ROBOT_HEIGHT_M])


def framed_pose(target_m: np.ndarray, heading_rad: float, fov_rad: float) -> CameraPose:
    """The three-quarter view of the robot at `target_m` facing `heading_rad` (yaw) for a camera of vertical field
    of view `fov_rad`."""
    distance = framing_distance_m(fov_rad)
    azimuth = heading_rad + FRAME_AZIMUTH_RAD
    direction = np.array([np.cos(FRAME_ELEVATION_RAD) * np.cos(azimuth),
                          np.cos(FRAME_ELEVATION_RAD) * np.sin(azimuth), np.sin(FRAME_ELEVATION_RAD)])
    target = np.asarray(target_m, dtype=float)
    return CameraPose(target + distance * direction, target.copy())


def follow_shift_m(look_at_m: np.ndarray, target_m: np.ndarray) -> np.ndarray | None:
    """How far to move a following camera (and its look-at point) so it looks at `target_m` again; None when it
    is within `FOLLOW_DEADBAND_M`."""
    shift = np.asarray(target_m, dtype=float) - np.asarray(look_at_m, dtype=float)
    return shift if np.linalg.norm(shift) >= FOLLOW_DEADBAND_M else None


def yaw_rad(quat_wxyz: np.ndarray) -> float:
    """The heading (yaw about z) of an orientation quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
