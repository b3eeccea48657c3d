"""The loop side of a recording: one tick's numbers into one preallocated row, in `CAPTURE_FIELDS` order.

`tick_parts` is the only code that knows where each recorded number comes
from: the loop's latest state, the controller's output and L1 state, the
estimator, the joint command just sent, and the simulation's ground truth
(on a real robot the trunk's "true" pose is the estimate). It allocates
nothing but the list of parts; the row is filled by one `np.concatenate`
into the ring's slot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from a1studio.record.channels import CAPTURE_FIELDS, ROW_WIDTH

if TYPE_CHECKING:
    from a1studio.loop import ClosedLoop

_SIZES = tuple(len(columns) for _, columns in CAPTURE_FIELDS)


class StringTable:
    """Codes for the few strings a row carries (gait, QP status, source); `announce` tells the writer of a new
    one before the first row that uses it."""

    def __init__(self, announce: Callable[[int, str], None]):
        self._codes: dict[str, int] = {}
        self._announce = announce

    def code(self, text: str) -> int:
        """The code of `text` (a new code is announced first)."""
        code = self._codes.get(text)
        if code is None:
            code = self._codes[text] = len(self._codes)
            self._announce(code, text)
        return code


def tick_parts(loop: ClosedLoop, armed: bool, source: str, strings: StringTable) -> list:
    """The parts of one row (see module docstring), in `CAPTURE_FIELDS` order."""
    state, controller = loop.state, loop.controller
    out, l1, est = controller.output, controller.l1.state, controller.estimator
    command, joint = loop.command, loop.joint_command
    sim = loop.robot.sim_extras
    if sim is not None:
        truth = sim.true_pose()
        true_pos, true_quat, true_vel, true_omega = truth.pos_m, truth.quat_wxyz, truth.linvel_mps, truth.angvel_radps
    else:  # a real robot: the estimate is all there is (imported here: a bridge records without the compiler)
        from a1studio.control.rotation import quat_to_rot

        true_pos, true_quat, true_vel = est.pos_m, state.quat_wxyz, est.vel_mps
        true_omega = quat_to_rot(state.quat_wxyz) @ state.gyro_radps
    scalars = [
        loop.counters.ticks, state.time_s, float(armed),
        loop.controller_s.last_us if armed else 0.0, loop.exchange_s.last_us,
        command.vx_mps, command.vy_mps, command.wz_radps, command.height_m, strings.code(command.gait),
        strings.code(source), float(controller.adaptive), strings.code(out.qp_status), float(out.qp_solved),
        strings.code(l1.qp_status), out.saturated_joints, out.desired_yaw_rad, out.desired_height_m,
        est.pos_m[2] - est.ground_height_m(),
    ]
    return [scalars, true_pos, true_quat, true_vel, true_omega, est.pos_m, state.quat_wxyz, est.vel_mps,
            out.desired_pos_m, state.q_rad, state.dq_radps, state.tau_est_nm, state.gyro_radps,
            state.acc_mps2, state.foot_force_n, out.contact, out.footholds_m.ravel(), joint.q_des_rad,
            joint.dq_des_radps, joint.kp_nm_per_rad, joint.kd_nms_per_rad, joint.tau_ff_nm, out.tau_requested_nm,
            out.eta, l1.eta_hat, l1.theta_hat, l1.alpha_hat, l1.beta_hat, out.u1, out.u2, out.forces_n,
            l1.forces_hat_n, out.b_desired]


def parts_from(fields: dict[str, object]) -> list:
    """Row parts from {field: value} (`CAPTURE_FIELDS` names; a field left out is NaN): for a recorder that is not
    a control loop (the bridge), where speed matters less than saying what it does not know."""
    unknown = set(fields) - {name for name, _ in CAPTURE_FIELDS}
    if unknown:
        raise KeyError(f"recorder: unknown capture fields {sorted(unknown)}")
    return [fields.get(name, np.full(size, np.nan)) for (name, _), size in zip(CAPTURE_FIELDS, _SIZES, strict=True)]


def fill_row(row: np.ndarray, parts: list) -> None:
    """Write `parts` into `row` (checked once against the schema's sizes on a mismatch)."""
    try:
        np.concatenate(parts, out=row)
    except ValueError:
        sizes = tuple(np.size(p) for p in parts)
        raise ValueError(f"recorder: row parts {sizes} do not match the schema {_SIZES} ({ROW_WIDTH} columns)") \
            from None
