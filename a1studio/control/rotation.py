"""Rotations. R maps body-frame vectors to the world frame (v_w = R v_b).

Quaternions are (w, x, y, z). The functions used every control tick are
compiled (see a1studio.control.jit).
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (3,). Much cheaper than np.cross for small arrays."""
    a, b = np.asarray(a), np.asarray(b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


@njit
def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two 3-vectors (compiled)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit
def skew(v: np.ndarray) -> np.ndarray:
    """[v]x such that skew(v) @ w == cross(v, w)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@njit
def quat_to_rot(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix (body -> world) of a quaternion wxyz (normalised first)."""
    w, x, y, z = q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@njit
def rot_z(yaw_rad: float) -> np.ndarray:
    """Rotation about world z by `yaw_rad`."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def exp_so3(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector `phi` (Rodrigues)."""
    angle = float(np.linalg.norm(phi))
    k = skew(np.asarray(phi, dtype=float))
    if angle < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + np.sin(angle) / angle * k + (1 - np.cos(angle)) / angle**2 * (k @ k)


@njit
def log_so3(r: np.ndarray) -> np.ndarray:
    """Rotation vector of R, angle in [0, pi]."""
    cos_angle = min(max((r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos_angle)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-6:
        return 0.5 * vee
    if math.pi - angle < 1e-4:
        # Near pi: the axis is the column of R + I with the largest norm.
        m = r + np.eye(3)
        best, best_norm = 0, -1.0
        for column in range(3):
            norm = math.sqrt(m[0, column] ** 2 + m[1, column] ** 2 + m[2, column] ** 2)
            if norm > best_norm:
                best, best_norm = column, norm
        axis = m[:, best] / best_norm
        if axis[0] * vee[0] + axis[1] * vee[1] + axis[2] * vee[2] < 0:
            axis = -axis
        return angle * axis
    return angle / (2.0 * math.sin(angle)) * vee


def rpy_from_rot(r: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    roll = np.arctan2(r[2, 1], r[2, 2])
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


@njit
def yaw_of(r: np.ndarray) -> float:
    """Yaw [rad] of a rotation matrix (atan2 of its first column)."""
    return math.atan2(r[1, 0], r[0, 0])
