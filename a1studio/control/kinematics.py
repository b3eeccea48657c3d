"""A1 leg kinematics in the trunk frame (x forward, y left, z up), metres.

Each leg: abduction joint about x at the hip, thigh joint about y offset
sideways by `side * 0.08505` m, calf joint about y 0.2 m below the thigh joint,
foot centre 0.2 m below the calf joint. `side` is +1 for left legs, -1 for right.
The per-tick functions are compiled with numba (see a1studio.control.jit).
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit
from a1studio.robot import LEG_NAMES

HIP_OFFSETS_M = np.array([[0.183, -0.047, 0.0], [0.183, 0.047, 0.0], [-0.183, -0.047, 0.0], [-0.183, 0.047, 0.0]])
LEG_SIDE = np.array([-1.0, 1.0, -1.0, 1.0])
HIP_LENGTH_M = 0.08505
THIGH_LENGTH_M = 0.2
CALF_LENGTH_M = 0.2
FOOT_RADIUS_M = 0.02
assert len(LEG_NAMES) == 4


@njit
def _leg_into(leg: int, q0: float, q1: float, q2: float, foot: np.ndarray, jacobian: np.ndarray) -> None:
    """Write the foot position (3,) and Jacobian (3, 3) of one leg, trunk frame."""
    side_y = LEG_SIDE[leg] * HIP_LENGTH_M
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    c0, s0 = math.cos(q0), math.sin(q0)
    x = -THIGH_LENGTH_M * s1 - CALF_LENGTH_M * s12
    z = -THIGH_LENGTH_M * c1 - CALF_LENGTH_M * c12
    dz1 = THIGH_LENGTH_M * s1 + CALF_LENGTH_M * s12
    dz2 = CALF_LENGTH_M * s12
    foot[0] = HIP_OFFSETS_M[leg, 0] + x
    foot[1] = HIP_OFFSETS_M[leg, 1] + side_y * c0 - z * s0
    foot[2] = HIP_OFFSETS_M[leg, 2] + side_y * s0 + z * c0
    jacobian[0, 0], jacobian[0, 1], jacobian[0, 2] = 0.0, z, -CALF_LENGTH_M * c12
    jacobian[1, 0], jacobian[1, 1], jacobian[1, 2] = -side_y * s0 - z * c0, -dz1 * s0, -dz2 * s0
    jacobian[2, 0], jacobian[2, 1], jacobian[2, 2] = side_y * c0 - z * s0, dz1 * c0, dz2 * c0


@njit
def leg_kinematics(q12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feet (4, 3) and leg Jacobians (4, 3, 3), trunk frame, for all legs at once."""
    feet = np.empty((4, 3))
    jacobians = np.empty((4, 3, 3))
    for leg in range(4):
        _leg_into(leg, q12[3 * leg], q12[3 * leg + 1], q12[3 * leg + 2], feet[leg], jacobians[leg])
    return feet, jacobians


def foot_position(leg: int, q: np.ndarray) -> np.ndarray:
    """Foot centre of `leg` in the trunk frame for its joint angles q (3,)."""
    foot, jacobian = np.empty(3), np.empty((3, 3))
    _leg_into(leg, float(q[0]), float(q[1]), float(q[2]), foot, jacobian)
    return foot


def foot_jacobian(leg: int, q: np.ndarray) -> np.ndarray:
    """d(foot_position)/dq (3x3), trunk frame."""
    foot, jacobian = np.empty(3), np.empty((3, 3))
    _leg_into(leg, float(q[0]), float(q[1]), float(q[2]), foot, jacobian)
    return jacobian


@njit
def foot_inverse(leg: int, p: np.ndarray) -> np.ndarray:
    """Joint angles (knee backward, q2 < 0) that put the foot at p (trunk frame).

    Unreachable targets are pulled onto the workspace boundary.
    """
    rx, ry, rz = p[0] - HIP_OFFSETS_M[leg, 0], p[1] - HIP_OFFSETS_M[leg, 1], p[2] - HIP_OFFSETS_M[leg, 2]
    side_y = LEG_SIDE[leg] * HIP_LENGTH_M
    leg_in_plane = math.sqrt(max(ry * ry + rz * rz - HIP_LENGTH_M**2, 1e-8))
    q0 = math.atan2(rz, ry) - math.atan2(-leg_in_plane, side_y)
    q0 = (q0 + math.pi) % (2 * math.pi) - math.pi
    l1, l2 = THIGH_LENGTH_M, CALF_LENGTH_M
    cos_knee = min(max((rx * rx + leg_in_plane**2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0), 0.9999)
    q2 = -math.acos(cos_knee)
    q1 = math.atan2(-rx, leg_in_plane) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return np.array([q0, q1, q2])
