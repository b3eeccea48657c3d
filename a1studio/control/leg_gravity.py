"""Gravity torques of the A1's leg links, trunk frame, N m.

The balance QP treats the legs as massless, but each A1 leg weighs about
1.9 kg. Adding tau_g = -sum_l m_l J_l^T g_body to every joint (J_l the
Jacobian of link l's centre of mass) makes the commanded foot forces the ones
the ground really applies. For joint j with axis a_j at o_j, the column of
J_l is a_j x (c_l - o_j), so tau_j = -a_j . (S_j x g) with
S_j = sum_{l >= j} m_l (c_l - o_j). Everything is evaluated in the frame
after the abduction rotation (origin at the hip joint), where the thigh and
calf axes are y and the abduction axis is still x. Link masses and centres
of mass (each in its link's frame) and the leg geometry come from the
robot's model: `links` is `RobotFacts.leg_links` (4, 3, 4), `geometry`
`RobotFacts.leg_geometry` (see a1studio.control.model_facts). Plain floats:
this runs every tick.
"""

from __future__ import annotations

import math

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.model_facts import COM_X, COM_Y, COM_Z, MASS, THIGH_LENGTH, THIGH_OFFSET_Y


@njit
def _leg(
    geometry: np.ndarray, links: np.ndarray, leg: int, q0: float, q1: float, q2: float, gx: float, gy: float, gz: float
) -> tuple[float, float, float]:
    hip, thigh, calf = links[leg, 0], links[leg, 1], links[leg, 2]
    m_hip, m_thigh, m_calf = hip[MASS], thigh[MASS], calf[MASS]
    oy, l1 = geometry[leg, THIGH_OFFSET_Y], geometry[leg, THIGH_LENGTH]
    c0, s0 = math.cos(q0), math.sin(q0)
    c1, s1 = math.cos(q1), math.sin(q1)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    # Gravity in the abducted frame A = Rx(q0)^T g.
    ax, ay, az = gx, c0 * gy + s0 * gz, -s0 * gy + c0 * gz
    # Thigh COM relative to the thigh joint o1 = (0, oy, 0): Ry(q1) c_thigh.
    tx = c1 * thigh[COM_X] + s1 * thigh[COM_Z]
    tz = -s1 * thigh[COM_X] + c1 * thigh[COM_Z]
    # Calf joint o2 relative to o1, and the calf COM relative to o2: Ry(q1 + q2) c_calf.
    kx, kz = -l1 * s1, -l1 * c1
    cx = c12 * calf[COM_X] + s12 * calf[COM_Z]
    cz = -s12 * calf[COM_X] + c12 * calf[COM_Z]
    # Calf: S2 = m_c (c_calf - o2); thigh: S1 = m_t (c_thigh - o1) + m_c (c_calf - o1).
    s2x, s2z = m_calf * cx, m_calf * cz
    s1x = m_thigh * tx + m_calf * (kx + cx)
    s1z = m_thigh * tz + m_calf * (kz + cz)
    tau_calf = -(s2z * ax - s2x * az)
    tau_thigh = -(s1z * ax - s1x * az)
    # Abduction about x through the hip joint o0, the origin of A.
    s0y = m_hip * hip[COM_Y] + m_thigh * (oy + thigh[COM_Y]) + m_calf * (oy + calf[COM_Y])
    s0z = m_hip * hip[COM_Z] + s1z
    tau_hip = -(s0y * az - s0z * ay)
    return tau_hip, tau_thigh, tau_calf


@njit
def leg_gravity_compensation(
    q12: np.ndarray, gravity_body_mps2: np.ndarray, geometry: np.ndarray, links: np.ndarray
) -> np.ndarray:
    """Joint torques (12,) that hold every leg's own weight: -sum_l m_l J_l^T g."""
    torques = np.empty(12)
    gx, gy, gz = gravity_body_mps2[0], gravity_body_mps2[1], gravity_body_mps2[2]
    for leg in range(4):
        torques[3 * leg], torques[3 * leg + 1], torques[3 * leg + 2] = _leg(
            geometry, links, leg, q12[3 * leg], q12[3 * leg + 1], q12[3 * leg + 2], gx, gy, gz
        )
    return torques
