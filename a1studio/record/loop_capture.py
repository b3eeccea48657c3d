"""The control loop's side of a recording: one tick's numbers into one ring row, in `CAPTURE_FIELDS` order.

`capture_tick` is the only code that knows where each recorded number comes
from: the loop's latest state, the controller's output and L1 state, the
estimator, the joint command just sent, and the simulation's ground truth
(on a real robot the trunk's "true" pose is the estimate). It runs on the
loop thread every recorded tick, so it builds no dict, list or string and
makes as few calls as it can (each numpy call costs about a microsecond at
this size): the scalars are packed straight into the row's bytes
(`struct`), the truth and the 28 arrays are copied by one compiled call
(`_gather`), and the writer process does everything else (`sink`, `encode`).

Kept apart from `capture` (which the bridge's recorder uses) because it
compiles: a bridge records without numba.
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING

import numpy as np
from numba import literal_unroll

from a1studio.control.jit import njit
from a1studio.record.capture import CAPTURE_SIZES, StringTable

if TYPE_CHECKING:
    from a1studio.loop import ClosedLoop

_SCALARS = struct.Struct(f"<{CAPTURE_SIZES[0]}d")  # the row's first field
_TRUTH_AT = CAPTURE_SIZES[0]  # true_pos, true_quat, true_linvel, true_angvel (13 columns) follow the scalars


@njit
def _gather(row, pose, velocity, rotation, parts):
    """Copy into `row` from column `_TRUTH_AT` on: the true pose (7), linear velocity (3) and `rotation` @ the
    angular velocity (`velocity` = linear (3), angular (3)), then every 1-D array of `parts` in turn (any dtype
    and layout: the loop is unrolled per array type)."""
    at = _TRUTH_AT
    for i in range(7):
        row[at + i] = pose[i]
    for i in range(3):
        row[at + 7 + i] = velocity[i]
    for i in range(3):
        row[at + 10 + i] = rotation[i, 0] * velocity[3] + rotation[i, 1] * velocity[4] + rotation[i, 2] * velocity[5]
    at += 13
    for part in literal_unroll(parts):
        for x in part:
            row[at] = x
            at += 1


def capture_tick(row: np.ndarray, loop: ClosedLoop, armed: bool, source: str, strings: StringTable) -> None:
    """Fill `row` (one ring row: `ROW_WIDTH` contiguous float64) with the tick `loop` just advanced (`armed`: the
    controller drove it; `source`: who set the operator command last)."""
    state, controller, code = loop.state, loop.controller, strings.code
    out, l1, est = controller.output, controller.l1.state, controller.estimator
    command, joint = loop.command, loop.joint_command
    sim = loop.robot.sim_extras
    if sim is not None:
        pose, velocity, rotation = sim.true_pose_views()
    else:  # a real robot: the estimate is all there is (imported here: a bridge records without the compiler)
        from a1studio.control.rotation import quat_to_rot

        pose = np.concatenate((est.pos_m, state.quat_wxyz))
        velocity = np.concatenate((est.vel_mps, state.gyro_radps))
        rotation = quat_to_rot(state.quat_wxyz)
    _SCALARS.pack_into(
        row.data,
        0,
        loop.counters.ticks,
        state.time_s,
        float(armed),
        loop.last_controller_s * 1e6,
        loop.last_exchange_s * 1e6,
        command.vx_mps,
        command.vy_mps,
        command.wz_radps,
        command.height_m,
        code(command.gait),
        code(source),
        float(controller.adaptive),
        code(out.qp_status),
        float(out.qp_solved),
        code(l1.qp_status),
        out.saturated_joints,
        out.desired_yaw_rad,
        out.desired_height_m,
        est.pos_m[2] - est.ground_height_m(),
    )
    _gather(
        row,
        pose,
        velocity,
        rotation,
        (
            est.pos_m,
            state.quat_wxyz,
            est.vel_mps,
            out.desired_pos_m,
            state.q_rad,
            state.dq_radps,
            state.tau_est_nm,
            state.gyro_radps,
            state.acc_mps2,
            state.foot_force_n,
            out.contact,
            out.footholds_m.reshape(-1),
            joint.q_des_rad,
            joint.dq_des_radps,
            joint.kp_nm_per_rad,
            joint.kd_nms_per_rad,
            joint.tau_ff_nm,
            out.tau_requested_nm,
            out.eta,
            l1.eta_hat,
            l1.theta_hat,
            l1.alpha_hat,
            l1.beta_hat,
            out.u1,
            out.u2,
            out.forces_n,
            l1.forces_hat_n,
            out.b_desired,
        ),
    )
