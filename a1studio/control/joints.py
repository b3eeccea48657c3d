"""From the QP's foot forces and the swing plan to the per-joint motor command.

Stance legs: tau = -J^T R^T F (F the ground's force on the foot, world frame;
J the leg Jacobian in the trunk frame), q_des = q, no stiffness. Swing legs:
joint targets from the swing trajectory, tracked by the motor's PD. Every leg
also gets its own gravity torque. The feed-forward torque is clipped to the
actuator limit; the torque each joint would need is returned so saturation
can be counted. The robot's figures (`geometry`, `links`, `nominal_feet_xy_m`,
`foot_radius_m`) are those of its model, a1studio.control.model_facts.RobotFacts.
Compiled (runs every tick).
"""

from __future__ import annotations

from a1studio.control.jit import njit
from a1studio.control.leg_gravity import leg_gravity_compensation
from a1studio.control.swing import swing_joints
from a1studio.robot import TORQUE_LIMIT_NM


@njit
def joint_targets(q, dq, gyro, rot, jacobians, forces, contact, swing_progress, swing_start, pos_m, vel_mps,
                  ground_plane, base_xy_m, yaw_rad, vel_xy_desired, wz_radps, com_body_m, raibert_k_s,
                  swing_height_m, swing_duration_s, stance_duration_s, swing_kp, swing_kd, stance_kd,
                  foot_anchor_m, geometry, links, nominal_feet_xy_m, foot_radius_m, q_des, dq_des, kp, kd, tau_ff,
                  footholds_m):
    """Fill q_des, dq_des, kp, kd, tau_ff (12,) and footholds_m (4, 3: where each foot is pinned, or where
    a swing foot will land; odometry frame) in place; return (requested torque (12,), saturated joints)."""
    gravity_body = rot[2] * -9.81  # R^T (0, 0, -g)
    tau_ff[:] = leg_gravity_compensation(q, gravity_body, geometry, links)
    q_des[:] = q
    dq_des[:] = 0.0
    kp[:] = 0.0
    kd[:] = stance_kd
    for leg in range(4):
        j = 3 * leg
        if contact[leg]:
            force_body = rot.T @ forces[j: j + 3]
            tau_ff[j: j + 3] -= jacobians[leg].T @ force_body
            footholds_m[leg] = foot_anchor_m[leg]
        else:
            q_leg, dq_leg, footholds_m[leg] = swing_joints(leg, swing_progress[leg], swing_start[leg], base_xy_m,
                                         yaw_rad, vel_xy_desired, wz_radps, com_body_m, raibert_k_s, swing_height_m,
                                         swing_duration_s, stance_duration_s, ground_plane, pos_m, vel_mps, rot,
                                         jacobians[leg], gyro, geometry, nominal_feet_xy_m, foot_radius_m)
            q_des[j: j + 3] = q_leg
            dq_des[j: j + 3] = dq_leg
            kp[j: j + 3] = swing_kp
            kd[j: j + 3] = swing_kd
    requested = tau_ff + kp * (q_des - q) + kd * (dq_des - dq)
    saturated = 0
    for i in range(12):
        if abs(requested[i]) > TORQUE_LIMIT_NM:
            saturated += 1
        tau_ff[i] = min(max(tau_ff[i], -TORQUE_LIMIT_NM), TORQUE_LIMIT_NM)
    return requested, saturated
