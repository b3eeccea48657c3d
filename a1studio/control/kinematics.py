"""A1 leg kinematics in the trunk frame (x forward, y left, z up), metres.

Each leg: abduction joint about x at the hip, thigh joint about y offset
sideways by the signed `THIGH_OFFSET_Y` (+ left), calf joint about y
`THIGH_LENGTH` below the thigh joint, foot centre `CALF_LENGTH` below the
calf joint. The figures come from the robot's model: `geometry` is
`RobotFacts.leg_geometry` (4, 6), columns named in a1studio.control.model_facts.
The per-tick functions are compiled with numba (see a1studio.control.jit).
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.model_facts import CALF_LENGTH, HIP_X, HIP_Y, HIP_Z, THIGH_LENGTH, THIGH_OFFSET_Y


@njit
def _leg_into(
    geometry: np.ndarray, leg: int, q0: float, q1: float, q2: float, foot: np.ndarray, jacobian: np.ndarray
) -> None:
    """Write the foot position (3,) and Jacobian (3, 3) of one leg, trunk frame."""
    side_y, l1, l2 = geometry[leg, THIGH_OFFSET_Y], geometry[leg, THIGH_LENGTH], geometry[leg, CALF_LENGTH]
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    c0, s0 = math.cos(q0), math.sin(q0)
    x = -l1 * s1 - l2 * s12
    z = -l1 * c1 - l2 * c12
    dz1 = l1 * s1 + l2 * s12
    dz2 = l2 * s12
    foot[0] = geometry[leg, HIP_X] + x
    foot[1] = geometry[leg, HIP_Y] + side_y * c0 - z * s0
    foot[2] = geometry[leg, HIP_Z] + side_y * s0 + z * c0
    jacobian[0, 0], jacobian[0, 1], jacobian[0, 2] = 0.0, z, -l2 * c12
    jacobian[1, 0], jacobian[1, 1], jacobian[1, 2] = -side_y * s0 - z * c0, -dz1 * s0, -dz2 * s0
    jacobian[2, 0], jacobian[2, 1], jacobian[2, 2] = side_y * c0 - z * s0, dz1 * c0, dz2 * c0


@njit
def leg_kinematics(q12: np.ndarray, geometry: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feet (4, 3) and leg Jacobians (4, 3, 3), trunk frame, for all legs at once."""
    feet = np.empty((4, 3))
    jacobians = np.empty((4, 3, 3))
    for leg in range(4):
        _leg_into(geometry, leg, q12[3 * leg], q12[3 * leg + 1], q12[3 * leg + 2], feet[leg], jacobians[leg])
    return feet, jacobians


def foot_position(leg: int, q: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """Foot centre of `leg` in the trunk frame for its joint angles q (3,)."""
    foot, jacobian = np.empty(3), np.empty((3, 3))
    _leg_into(geometry, leg, float(q[0]), float(q[1]), float(q[2]), foot, jacobian)
    return foot


def foot_jacobian(leg: int, q: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """d(foot_position)/dq (3x3), trunk frame."""
    foot, jacobian = np.empty(3), np.empty((3, 3))
    _leg_into(geometry, leg, float(q[0]), float(q[1]), float(q[2]), foot, jacobian)
    return jacobian


@njit
def foot_inverse(leg: int, p: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """Joint angles (knee backward, q2 < 0) that put the foot at p (trunk frame).

    Unreachable targets are pulled onto the workspace boundary.
    """
    rx, ry, rz = p[0] - geometry[leg, HIP_X], p[1] - geometry[leg, HIP_Y], p[2] - geometry[leg, HIP_Z]
    side_y, l1, l2 = geometry[leg, THIGH_OFFSET_Y], geometry[leg, THIGH_LENGTH], geometry[leg, CALF_LENGTH]
    leg_in_plane = math.sqrt(max(ry * ry + rz * rz - side_y * side_y, 1e-8))
    q0 = math.atan2(rz, ry) - math.atan2(-leg_in_plane, side_y)
    q0 = (q0 + math.pi) % (2 * math.pi) - math.pi
    cos_knee = min(max((rx * rx + leg_in_plane**2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0), 0.9999)
    q2 = -math.acos(cos_knee)
    q1 = math.atan2(-rx, leg_in_plane) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return np.array([q0, q1, q2])
