"""From the QP's foot forces and the swing plan to the per-joint motor command.

Stance legs: tau = -J^T R^T F (F the ground's force on the foot, world frame;
J the leg Jacobian in the trunk frame), q_des = q, no stiffness, plus what the
joint's own losses take away, so that the ground receives the force the QP
chose: a share s of the viscous loss, s b dq at the measured joint speed, and
the dry friction f tanh(w / v_f) at the joint speed w the trunk's *reference*
motion implies with the foot still (J w = d_sink - R^T v_r - omega_r,body x p, the
foot centre sinking into its rubber at d_sink; v_r = v_d - (K_P / K_D) e per
axis, the PD law's own correction, zero only when the trunk is on target), so
friction cannot hold the trunk off target (a dead band of about a centimetre
in height otherwise) nor chatter at standstill. The viscous part feeds the
measured speed back, so s b above the joint's true damping makes the stance
legs negative dampers: with s = 1, robots whose joints have 0.57-0.67 times the
believed damping fell or tilted past 10 deg in the walk and the trot. Too
little compensation tilts the trot instead (it opposes the periodic stance
motion the trot relies on: s = 0.5 tilts a 6 kg trot on rough ground by 11 deg
where s = 1 and s = 0.75 stay near 5), so s defaults to 0.75. Feeding b at the
reference joint speed does not work: away from the target the PD correction in
v_r turns it into a spring (a baseline under 6 kg then sags 3.7 cm instead of
the PD law's 6), and the trot's periodic stance motion is not in the reference. v_f
smooths the friction's sign near standstill. Swing legs:
joint targets from the swing trajectory, tracked by the motor's PD. Every leg
also gets its own gravity torque. The feed-forward torque is clipped to the
actuator limit; the torque each joint would need is returned so saturation
can be counted. The robot's figures (`geometry`, `links`, `nominal_feet_xy_m`,
`foot_radius_m`) are those of its model, a1studio.control.model_facts.RobotFacts.
Compiled (runs every tick).
"""

from __future__ import annotations

import math

from a1studio.control.jit import njit
from a1studio.control.leg_gravity import leg_gravity_compensation
from a1studio.control.rotation import cross3
from a1studio.control.swing import solve3, swing_joints
from a1studio.robot import TORQUE_LIMIT_NM


@njit
def joint_targets(
    q,
    dq,
    gyro,
    rot,
    jacobians,
    forces,
    contact,
    swing_progress,
    swing_start,
    pos_m,
    vel_mps,
    ground_plane,
    base_xy_m,
    yaw_rad,
    vel_xy_desired,
    wz_radps,
    reference_twist,
    com_body_m,
    raibert_k_s,
    swing_height_m,
    swing_duration_s,
    stance_duration_s,
    swing_kp,
    swing_kd,
    stance_kd,
    joint_damping,
    joint_friction_nm,
    friction_speed_radps,
    stance_damping_frac,
    foot_anchor_m,
    foot_sink_rate_mps,
    geometry,
    links,
    nominal_feet_xy_m,
    foot_radius_m,
    q_des,
    dq_des,
    kp,
    kd,
    tau_ff,
    footholds_m,
):
    """Fill q_des, dq_des, kp, kd, tau_ff (12,) and footholds_m (4, 3: the contact point where each foot is
    pinned, or where a swing foot will touch down; odometry frame) in place; return (requested torque (12,),
    saturated joints). joint_damping (12,) [N m s/rad] and joint_friction_nm (12,) are the joints' own losses;
    reference_twist (6,) the trunk's reference [v; omega] (world, see the module docstring);
    stance_damping_frac the share s of the damping fed back on stance legs."""
    gravity_body = rot[2] * -9.81  # R^T (0, 0, -g)
    tau_ff[:] = leg_gravity_compensation(q, gravity_body, geometry, links)
    q_des[:] = q
    dq_des[:] = 0.0
    kp[:] = 0.0
    kd[:] = stance_kd
    vel_reference_body = rot.T @ reference_twist[:3]
    omega_reference_body = rot.T @ reference_twist[3:6]
    for leg in range(4):
        j = 3 * leg
        if contact[leg]:
            force_body = rot.T @ forces[j : j + 3]
            tau_ff[j : j + 3] -= jacobians[leg].T @ force_body
            foot_b = rot.T @ (foot_anchor_m[leg] - pos_m)
            sinking_body = rot[2] * -foot_sink_rate_mps[leg]  # R^T (0, 0, -ds/dt): the foot centre goes down
            speed = solve3(jacobians[leg], sinking_body - vel_reference_body - cross3(omega_reference_body, foot_b))
            for i in range(3):
                tau_ff[j + i] += stance_damping_frac * joint_damping[j + i] * dq[j + i] + joint_friction_nm[
                    j + i
                ] * math.tanh(speed[i] / friction_speed_radps)
            footholds_m[leg] = foot_anchor_m[leg]
        else:
            q_leg, dq_leg, footholds_m[leg] = swing_joints(
                leg,
                swing_progress[leg],
                swing_start[leg],
                base_xy_m,
                yaw_rad,
                vel_xy_desired,
                wz_radps,
                com_body_m,
                raibert_k_s,
                swing_height_m,
                swing_duration_s,
                stance_duration_s,
                ground_plane,
                pos_m,
                vel_mps,
                rot,
                jacobians[leg],
                gyro,
                geometry,
                nominal_feet_xy_m,
                foot_radius_m,
            )
            footholds_m[leg, 2] -= foot_radius_m  # the contact point, as for stance feet
            q_des[j : j + 3] = q_leg
            dq_des[j : j + 3] = dq_leg
            for i in range(3):
                tau_ff[j + i] += joint_damping[j + i] * dq_leg[i] + joint_friction_nm[j + i] * math.tanh(
                    dq_leg[i] / friction_speed_radps
                )
            kp[j : j + 3] = swing_kp
            kd[j : j + 3] = swing_kd
    requested = tau_ff + kp * (q_des - q) + kd * (dq_des - dq)
    saturated = 0
    for i in range(12):
        if abs(requested[i]) > TORQUE_LIMIT_NM:
            saturated += 1
        tau_ff[i] = min(max(tau_ff[i], -TORQUE_LIMIT_NM), TORQUE_LIMIT_NM)
    return requested, saturated
