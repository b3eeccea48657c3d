"""Gravity torques of the A1's leg links, trunk frame, N m.

The balance QP treats the legs as massless, but each A1 leg weighs about
1.9 kg. Adding tau_g = -sum_l m_l J_l^T g_body to every joint (J_l the
Jacobian of link l's centre of mass) makes the commanded foot forces the ones
the ground really applies. Link masses and centres of mass are the A1's
published figures (see models/a1.xml).
"""

from __future__ import annotations

import numpy as np

from a1studio.control.kinematics import HIP_LENGTH_M, HIP_OFFSETS_M, LEG_SIDE, THIGH_LENGTH_M

HIP_MASS_KG, THIGH_MASS_KG, CALF_MASS_KG = 0.696, 1.013, 0.226
FRONT = np.array([1.0, 1.0, -1.0, -1.0])


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def link_coms(leg: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres of mass (3, 3), joint origins (3, 3) and joint axes (3, 3), trunk frame."""
    side = LEG_SIDE[leg]
    r0 = _rot_x(q[0])
    r1 = r0 @ _rot_y(q[1])
    r2 = r1 @ _rot_y(q[2])
    o0 = HIP_OFFSETS_M[leg]
    o1 = o0 + r0 @ np.array([0.0, side * HIP_LENGTH_M, 0.0])
    o2 = o1 + r1 @ np.array([0.0, 0.0, -THIGH_LENGTH_M])
    coms = np.array([
        o0 + r0 @ np.array([-0.0033 * FRONT[leg], 0.0006 * side, 0.0]),
        o1 + r1 @ np.array([-0.0032, 0.0223 * side, -0.0273]),
        o2 + r2 @ np.array([0.0047, 0.0, -0.132]),
    ])
    axes = np.array([[1.0, 0.0, 0.0], r0[:, 1], r0[:, 1]])
    return coms, np.array([o0, o1, o2]), axes


def leg_gravity_compensation(leg: int, q: np.ndarray, gravity_body_mps2: np.ndarray) -> np.ndarray:
    """Joint torques (3,) that hold the leg's own weight: -sum_l m_l J_l^T g."""
    coms, origins, axes = link_coms(leg, q)
    masses = (HIP_MASS_KG, THIGH_MASS_KG, CALF_MASS_KG)
    torque = np.zeros(3)
    for link, mass in enumerate(masses):
        for joint in range(link + 1):
            column = np.cross(axes[joint], coms[link] - origins[joint])
            torque[joint] -= mass * column @ gravity_body_mps2
    return torque
