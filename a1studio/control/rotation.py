"""Rotations. R maps body-frame vectors to the world frame (v_w = R v_b)."""

from __future__ import annotations

import math

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (3,). Much cheaper than np.cross for small arrays."""
    a, b = np.asarray(a), np.asarray(b)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x such that skew(v) @ w == cross(v, w)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quat_to_rot(q_wxyz: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(c) for c in q_wxyz)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rot_z(yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def exp_so3(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector `phi` (Rodrigues)."""
    angle = float(np.linalg.norm(phi))
    k = skew(phi)
    if angle < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + np.sin(angle) / angle * k + (1 - np.cos(angle)) / angle**2 * (k @ k)


def log_so3(r: np.ndarray) -> np.ndarray:
    """Rotation vector of R, angle in [0, pi]."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r.tolist()
    cos_angle = min(max((r00 + r11 + r22 - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos_angle)
    vee = (r21 - r12, r02 - r20, r10 - r01)
    if angle < 1e-6:
        return 0.5 * np.array(vee)
    if math.pi - angle < 1e-4:
        # Near pi: the axis is the column of R + I with the largest norm.
        m = r + np.eye(3)
        axis = m[:, int(np.argmax(np.linalg.norm(m, axis=0)))]
        axis = axis / np.linalg.norm(axis)
        if np.dot(axis, vee) < 0:
            axis = -axis
        return angle * axis
    scale = angle / (2.0 * math.sin(angle))
    return np.array([scale * vee[0], scale * vee[1], scale * vee[2]])


def rpy_from_rot(r: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    roll = np.arctan2(r[2, 1], r[2, 2])
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def yaw_of(r: np.ndarray) -> float:
    return math.atan2(r[1, 0], r[0, 0])
