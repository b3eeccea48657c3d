"""Gravity torques of the A1's leg links, trunk frame, N m.

The balance QP treats the legs as massless, but each A1 leg weighs about
1.9 kg. Adding tau_g = -sum_l m_l J_l^T g_body to every joint (J_l the
Jacobian of link l's centre of mass) makes the commanded foot forces the ones
the ground really applies. For joint j with axis a_j at o_j, the column of
J_l is a_j x (c_l - o_j), so tau_j = -a_j . (S_j x g) with
S_j = sum_{l >= j} m_l (c_l - o_j). Everything is evaluated in the frame
after the abduction rotation, where the thigh and calf axes are y and the
abduction axis is still x. Link masses and centres of mass are the A1's
published figures (see models/a1.xml). Plain floats: this runs every tick.
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.kinematics import HIP_LENGTH_M, LEG_SIDE, THIGH_LENGTH_M

HIP_MASS_KG, THIGH_MASS_KG, CALF_MASS_KG = 0.696, 1.013, 0.226
HIP_COM_Y_M = 0.0006
THIGH_COM_M = np.array([-0.0032, 0.0223, -0.0273])
CALF_COM_M = np.array([0.0047, 0.0, -0.132])


@njit
def _leg(leg: int, q0: float, q1: float, q2: float, gx: float, gy: float, gz: float) -> tuple[float, float, float]:
    side = LEG_SIDE[leg]
    c0, s0 = math.cos(q0), math.sin(q0)
    c1, s1 = math.cos(q1), math.sin(q1)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    # Gravity in the abducted frame A = Rx(q0)^T g.
    ax, ay, az = gx, c0 * gy + s0 * gz, -s0 * gy + c0 * gz
    # Link centres of mass relative to the thigh joint o1, frame A (y of o1 is side * hip length).
    tx, tz = c1 * THIGH_COM_M[0] + s1 * THIGH_COM_M[2], -s1 * THIGH_COM_M[0] + c1 * THIGH_COM_M[2]
    ty = side * THIGH_COM_M[1]
    kx, kz = -THIGH_LENGTH_M * s1, -THIGH_LENGTH_M * c1  # calf joint o2
    cx = kx + c12 * CALF_COM_M[0] + s12 * CALF_COM_M[2]
    cz = kz - s12 * CALF_COM_M[0] + c12 * CALF_COM_M[2]
    # Calf: S2 = m_c (c_calf - o2); thigh: S1 = m_t (c_thigh - o1) + m_c (c_calf - o1).
    s2x, s2z = CALF_MASS_KG * (cx - kx), CALF_MASS_KG * (cz - kz)
    s1x = THIGH_MASS_KG * tx + CALF_MASS_KG * cx
    s1z = THIGH_MASS_KG * tz + CALF_MASS_KG * cz
    tau_calf = -(s2z * ax - s2x * az)
    tau_thigh = -(s1z * ax - s1x * az)
    # Abduction about x through o0: S0 in A, with o1 - o0 = (0, side * hip length, 0).
    oy = side * HIP_LENGTH_M
    s0y = HIP_MASS_KG * side * HIP_COM_Y_M + THIGH_MASS_KG * (oy + ty) + CALF_MASS_KG * oy
    s0z = s1z
    tau_hip = -(s0y * az - s0z * ay)
    return tau_hip, tau_thigh, tau_calf


@njit
def leg_gravity_compensation(q12: np.ndarray, gravity_body_mps2: np.ndarray) -> np.ndarray:
    """Joint torques (12,) that hold every leg's own weight: -sum_l m_l J_l^T g."""
    torques = np.empty(12)
    gx, gy, gz = gravity_body_mps2[0], gravity_body_mps2[1], gravity_body_mps2[2]
    for leg in range(4):
        torques[3 * leg], torques[3 * leg + 1], torques[3 * leg + 2] = _leg(
            leg, q12[3 * leg], q12[3 * leg + 1], q12[3 * leg + 2], gx, gy, gz)
    return torques
