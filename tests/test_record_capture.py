"""The loop thread's capture (`loop_capture.capture_tick`) puts every number in its column: checked against the
same tick given field by field through `capture.parts_from` (real MuJoCo and controller, armed and holding)."""

from __future__ import annotations

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.loop import ClosedLoop
from a1studio.params import load_preset
from a1studio.record.capture import StringTable, fill_row, parts_from
from a1studio.record.channels import COLUMN_INDEX, ROW_WIDTH
from a1studio.record.loop_capture import capture_tick
from a1studio.sim.mujoco_robot import MujocoRobot

TRUE_OMEGA = [COLUMN_INDEX[f"true_omega_{a}_radps"] for a in "xyz"]


def _by_field(loop: ClosedLoop, armed: bool, source: str, strings: StringTable) -> np.ndarray:
    """The tick as named fields, from where each is documented to come from."""
    state, controller = loop.state, loop.controller
    out, l1, est = controller.output, controller.l1.state, controller.estimator
    command, joint = loop.command, loop.joint_command
    sim = loop.robot.sim_extras
    assert sim is not None
    truth = sim.true_pose()
    scalars = [
        loop.counters.ticks,
        state.time_s,
        float(armed),
        loop.controller_s.last_us if armed else 0.0,
        loop.exchange_s.last_us,
        command.vx_mps,
        command.vy_mps,
        command.wz_radps,
        command.height_m,
        strings.code(command.gait),
        strings.code(source),
        float(controller.adaptive),
        strings.code(out.qp_status),
        float(out.qp_solved),
        strings.code(l1.qp_status),
        out.saturated_joints,
        out.desired_yaw_rad,
        out.desired_height_m,
        est.pos_m[2] - est.ground_height_m(),
    ]
    fields = {
        "scalars": scalars,
        "true_pos": truth.pos_m,
        "true_quat": truth.quat_wxyz,
        "true_linvel": truth.linvel_mps,
        "true_angvel": truth.angvel_radps,
        "est_pos": est.pos_m,
        "est_quat": state.quat_wxyz,
        "est_vel": est.vel_mps,
        "desired_pos": out.desired_pos_m,
        "q": state.q_rad,
        "dq": state.dq_radps,
        "tau_est": state.tau_est_nm,
        "gyro": state.gyro_radps,
        "acc": state.acc_mps2,
        "foot_force": state.foot_force_n,
        "contact": out.contact,
        "footholds": out.footholds_m.ravel(),
        "q_des": joint.q_des_rad,
        "dq_des": joint.dq_des_radps,
        "kp": joint.kp_nm_per_rad,
        "kd": joint.kd_nms_per_rad,
        "tau_ff": joint.tau_ff_nm,
        "tau_req": out.tau_requested_nm,
        "eta": out.eta,
        "eta_hat": l1.eta_hat,
        "theta_hat": l1.theta_hat,
        "alpha_hat": l1.alpha_hat,
        "beta_hat": l1.beta_hat,
        "u1": out.u1,
        "u2": out.u2,
        "grf": out.forces_n,
        "ref_grf": l1.forces_hat_n,
        "b_desired": out.b_desired,
    }
    row = np.empty(ROW_WIDTH)
    fill_row(row, parts_from(fields))
    return row


def test_every_captured_number_lands_in_its_column():
    values = load_preset("iros2021") | {"l1.adaptive": True}
    loop = ClosedLoop(MujocoRobot(), Controller(ControllerConfig.from_values(values)), timing_ticks=100)
    strings = StringTable(lambda code, text: None)
    captured, expected = np.full(ROW_WIDTH, np.nan), np.full(ROW_WIDTH, np.nan)
    command = Command(vx_mps=0.2, wz_radps=0.3, gait="walk")
    for tick in range(1, 801):
        armed = not 300 < tick <= 320  # a stretch of holding damping, as a disarmed session does
        if armed:
            loop.step(command)
        else:
            loop.hold()
        if tick % 40 and tick not in (301, 320):
            continue
        capture_tick(captured, loop, armed, "page", strings)
        expected[:] = _by_field(loop, armed, "page", strings)
        others = np.ones(ROW_WIDTH, bool)
        others[TRUE_OMEGA] = False  # rotation @ omega: the same sum in another order (last bits)
        assert np.array_equal(captured[others], expected[others]), [
            c for c, i in COLUMN_INDEX.items() if others[i] and captured[i] != expected[i]
        ]
        np.testing.assert_allclose(captured[TRUE_OMEGA], expected[TRUE_OMEGA], rtol=0, atol=1e-12)


def test_the_simulation_truth_views_are_its_true_pose():
    robot = MujocoRobot()
    loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(load_preset("iros2021"))), timing_ticks=10)
    for _ in range(200):
        loop.step(Command(vx_mps=0.2, wz_radps=0.5, gait="walk"))
    pose, velocity, rotation = robot.true_pose_views()
    truth = robot.true_pose()
    assert np.array_equal(pose, np.concatenate((truth.pos_m, truth.quat_wxyz)))
    assert np.array_equal(velocity[:3], truth.linvel_mps)
    np.testing.assert_allclose(rotation @ velocity[3:], truth.angvel_radps, rtol=0, atol=1e-15)
    robot.reset(at=(1.0, -2.0, 0.7))  # the views follow the state through a reset
    assert np.array_equal(robot.true_pose_views()[0][:2], [1.0, -2.0])
