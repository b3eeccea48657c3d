"""A1 leg kinematics in the trunk frame (x forward, y left, z up), metres.

Each leg: abduction joint about x at the hip, thigh joint about y offset
sideways by `side * 0.08505` m, calf joint about y 0.2 m below the thigh joint,
foot centre 0.2 m below the calf joint. `side` is +1 for left legs, -1 for right.
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.robot import LEG_NAMES

HIP_OFFSETS_M = np.array([[0.183, -0.047, 0.0], [0.183, 0.047, 0.0], [-0.183, -0.047, 0.0], [-0.183, 0.047, 0.0]])
LEG_SIDE = np.array([-1.0, 1.0, -1.0, 1.0])
HIP_LENGTH_M = 0.08505
THIGH_LENGTH_M = 0.2
CALF_LENGTH_M = 0.2
FOOT_RADIUS_M = 0.02
assert len(LEG_NAMES) == 4


def _leg(leg: int, q0: float, q1: float, q2: float) -> tuple[list[float], list[float]]:
    """Foot position (3) and row-major Jacobian (9) in the trunk frame, plain floats."""
    side_y = LEG_SIDE[leg] * HIP_LENGTH_M
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    c0, s0 = math.cos(q0), math.sin(q0)
    x = -THIGH_LENGTH_M * s1 - CALF_LENGTH_M * s12
    z = -THIGH_LENGTH_M * c1 - CALF_LENGTH_M * c12
    dz1 = THIGH_LENGTH_M * s1 + CALF_LENGTH_M * s12
    dz2 = CALF_LENGTH_M * s12
    hx, hy, hz = _HIP[leg]
    position = [hx + x, hy + side_y * c0 - z * s0, hz + side_y * s0 + z * c0]
    jacobian = [0.0, z, -CALF_LENGTH_M * c12,
                -side_y * s0 - z * c0, -dz1 * s0, -dz2 * s0,
                side_y * c0 - z * s0, dz1 * c0, dz2 * c0]
    return position, jacobian


_HIP = [tuple(row) for row in HIP_OFFSETS_M.tolist()]


def foot_position(leg: int, q: np.ndarray) -> np.ndarray:
    """Foot centre of `leg` in the trunk frame for its joint angles q (3,)."""
    return np.array(_leg(leg, float(q[0]), float(q[1]), float(q[2]))[0])


def foot_jacobian(leg: int, q: np.ndarray) -> np.ndarray:
    """d(foot_position)/dq (3x3), trunk frame."""
    return np.array(_leg(leg, float(q[0]), float(q[1]), float(q[2]))[1]).reshape(3, 3)


def leg_kinematics(q12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feet (4, 3) and leg Jacobians (4, 3, 3), trunk frame, for all legs at once."""
    q = q12.tolist()
    positions: list[float] = []
    jacobians: list[float] = []
    for leg in range(4):
        p, j = _leg(leg, q[3 * leg], q[3 * leg + 1], q[3 * leg + 2])
        positions.extend(p)
        jacobians.extend(j)
    return np.array(positions).reshape(4, 3), np.array(jacobians).reshape(4, 3, 3)


def foot_inverse(leg: int, p: np.ndarray) -> np.ndarray:
    """Joint angles (knee backward, q2 < 0) that put the foot at p (trunk frame).

    Unreachable targets are pulled onto the workspace boundary.
    """
    hx, hy, hz = _HIP[leg]
    rx, ry, rz = float(p[0]) - hx, float(p[1]) - hy, float(p[2]) - hz
    side_y = LEG_SIDE[leg] * HIP_LENGTH_M
    leg_in_plane = math.sqrt(max(ry * ry + rz * rz - HIP_LENGTH_M**2, 1e-8))
    q0 = math.atan2(rz, ry) - math.atan2(-leg_in_plane, side_y)
    q0 = (q0 + math.pi) % (2 * math.pi) - math.pi
    l1, l2 = THIGH_LENGTH_M, CALF_LENGTH_M
    cos_knee = min(max((rx * rx + leg_in_plane**2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0), 0.9999)
    q2 = -math.acos(cos_knee)
    q1 = math.atan2(-rx, leg_in_plane) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return np.array([q0, q1, q2])
