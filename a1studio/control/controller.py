"""The force-based controller: estimator -> gait -> trajectory -> QP (+ L1) -> joints.

Conventions (world / odometry frame unless said otherwise):
- Error state eta = [e; de] (12,), e = [p_c - p_c,d ; log(R R_d^T)],
  de = [v - v_d ; omega - omega_d]. The paper writes the orientation error as
  log(R_d R^T); we use its negative, log(R R_d^T) (actual relative to desired,
  world frame), because only that sign makes d/dt e_R = omega - omega_d, the
  rate the paper itself puts in de, and so makes eta' = D eta + H u hold.
- u = u1 + u2 are trunk accelerations [m/s^2, rad/s^2]; u1 = -K_P e - K_D de;
  u2 = 0 for the baseline and -C(s) theta_hat for the adaptive controller.
- b_d = M_bar (u1 + u2) + G_bar, M_bar = diag(m I3, R I_body R^T),
  G_bar = [m g ; 0] with g = +9.81 m/s^2 up: the wrench the feet must apply.
- The QP's lever arms r_i = p_i - p_c start at the nominal whole-robot COM
  (`model.com_*`); the tracked position p_c is the trunk origin.
- F (12,) is the force the ground applies on each foot; stance joint torques
  are tau = -J^T R^T F (J in the trunk frame), plus every leg's own gravity
  torque (the QP's legs are massless; the A1's weigh 1.9 kg each).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.estimator import Estimate, StateEstimator
from a1studio.control.gait import GaitScheduler, GaitState
from a1studio.control.l1 import L1Adaptation
from a1studio.control.leg_gravity import leg_gravity_compensation
from a1studio.control.qp import BalanceQP, QPResult
from a1studio.control.rotation import log_so3, yaw_of
from a1studio.control.swing import SwingTargets
from a1studio.control.trajectory import Desired, DesiredTrajectory
from a1studio.robot import GRAVITY_MPS2, TORQUE_LIMIT_NM, JointCommand, RobotState

GRAVITY_WRENCH_UNIT = np.array([0.0, 0.0, GRAVITY_MPS2, 0.0, 0.0, 0.0])
_ZERO6 = np.zeros(6)
BACKWARD_WALK_MPS = 0.02  # below -this forward speed the walk uses its backward order


@dataclass
class Command:
    """Operator input: heading-frame velocity [m/s], yaw rate [rad/s], height [m], gait."""

    vx_mps: float = 0.0
    vy_mps: float = 0.0
    wz_radps: float = 0.0
    height_m: float = 0.28
    gait: str = "stand"


@dataclass
class ControlOutput:
    """Every internal of one tick, for plots, logs and tests."""

    eta: np.ndarray = field(default_factory=lambda: np.zeros(12))
    u1: np.ndarray = field(default_factory=lambda: np.zeros(6))
    u2: np.ndarray = field(default_factory=lambda: np.zeros(6))
    b_desired: np.ndarray = field(default_factory=lambda: np.zeros(6))
    forces_n: np.ndarray = field(default_factory=lambda: np.zeros(12))
    feet_from_com_m: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))  # the QP's lever arms
    qp_status: str = ""
    qp_solved: bool = True
    contact: np.ndarray = field(default_factory=lambda: np.ones(4, bool))
    desired_pos_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    desired_yaw_rad: float = 0.0
    desired_height_m: float = 0.0  # above the ground under the feet
    tau_requested_nm: np.ndarray = field(default_factory=lambda: np.zeros(12))
    saturated_joints: int = 0
    adaptive: bool = False


class Controller:
    """Pure control law with its own small state; `step` does no I/O."""

    def __init__(self, config: ControllerConfig | None = None):
        self.config = config or ControllerConfig.from_values()
        self.gait = GaitScheduler()
        self.estimator = StateEstimator()
        self.trajectory = DesiredTrajectory()
        self.qp = BalanceQP()
        self.l1 = L1Adaptation(self.config)
        self.adaptive = self.config.adaptive
        self.output = ControlOutput()
        self.swing_saturations = 0
        self._initialised = False
        self._swing_start = np.zeros((4, 3))
        self._was_contact = np.ones(4, bool)
        self.configure(self.config)

    # -- configuration ----------------------------------------------------------
    def configure(self, config: ControllerConfig) -> None:
        """Apply a new configuration at a tick boundary."""
        switched = config.adaptive != self.config.adaptive
        self.config = config
        self.gait.walk_period_s = config.walk_period_s
        self.gait.trot_period_s = config.trot_period_s
        self.gait.com_shift = config.com_shift
        self.l1.configure(config)
        if switched:
            self.set_adaptive(config.adaptive)

    def set_adaptive(self, on: bool) -> None:
        """Switch baseline <-> adaptive at the next tick; the L1 filter state is kept
        and the predictor is re-seeded to the measured eta (no jolt)."""
        if on and not self.adaptive:
            self.l1.reseed(self.output.eta)
        self.adaptive = on

    def reset_adaptation(self) -> None:
        self.l1.reset(self.output.eta)

    def reset(self) -> None:
        self.gait.reset()
        self.estimator.reset()
        self.qp.reset()
        self.l1.reset()
        self._initialised = False
        self.output = ControlOutput()

    # -- the control law ---------------------------------------------------------
    def step(self, state: RobotState, command: Command, dt_s: float) -> JointCommand:
        cfg = self.config
        self.gait.request(command.gait, backward=command.vx_mps < -BACKWARD_WALK_MPS)
        gait = self.gait.step(dt_s)
        est = self.estimator.update(state, gait.contact, dt_s)
        yaw = yaw_of(est.rot)
        if not self._initialised:
            self.trajectory.reset(est.pos_m, yaw, self.estimator.ground_height_m())
            self._swing_start = est.feet_world_m.copy()
            self._initialised = True
        desired = self.trajectory.step(command.vx_mps, command.vy_mps, command.wz_radps, command.height_m,
                                       gait.com_offset_m, self.estimator.ground_height_m(), est.pos_m, yaw, dt_s)
        eta = np.concatenate([est.pos_m - desired.pos_m, log_so3(est.rot @ desired.rot.T),
                              est.vel_mps - desired.vel_mps, est.omega_radps - desired.omega_radps])
        u1 = -cfg.kp * eta[:6] - cfg.kd * eta[6:]
        mass_matrix = np.zeros((6, 6))
        mass_matrix[0, 0] = mass_matrix[1, 1] = mass_matrix[2, 2] = cfg.mass_kg
        mass_matrix[3:, 3:] = est.rot @ cfg.inertia_body_kgm2 @ est.rot.T
        gravity = cfg.mass_kg * GRAVITY_WRENCH_UNIT
        feet_from_com = est.feet_rel_m - est.rot @ cfg.com_body_m
        if self.adaptive:
            u2 = self.l1.step(eta, feet_from_com, gait.contact, mass_matrix, gravity, dt_s)
        else:
            u2 = _ZERO6
        b_desired = mass_matrix @ (u1 + u2) + gravity
        result = self.qp.solve(feet_from_com, gait.contact, b_desired, cfg.qp)
        command_out = self._joint_command(state, est, gait, desired, command, result)
        self._record(eta, u1, u2, b_desired, result, gait, desired)
        self.output.feet_from_com_m = feet_from_com
        return command_out

    def _joint_command(self, state: RobotState, est: Estimate, gait: GaitState, desired: Desired,
                       command: Command, result: QPResult) -> JointCommand:
        cfg = self.config
        contact = gait.contact
        lifted = self._was_contact & ~contact
        if lifted.any():
            self._swing_start[lifted] = est.feet_world_m[lifted]
        self._was_contact = contact
        # Stance: tau = -J^T R^T F for every leg at once; every leg also holds its own weight.
        forces_body = result.forces_n.reshape(4, 3) @ est.rot  # row i is (R^T F_i)^T
        stance_tau = -(est.jacobians.transpose(0, 2, 1) @ forces_body[:, :, None])[:, :, 0]
        gravity_body = est.rot[2] * -GRAVITY_MPS2  # R^T (0, 0, -g)
        tau = leg_gravity_compensation(state.q_rad, gravity_body) + (stance_tau * contact[:, None]).reshape(12)
        out = JointCommand(q_des_rad=state.q_rad.copy(), tau_ff_nm=tau,
                           kd_nms_per_rad=np.full(12, cfg.stance_kd_nms_per_rad))
        swing_legs = np.flatnonzero(~contact)
        if len(swing_legs):
            targets = SwingTargets(desired.base_pos_m, desired.yaw_rad, command.vx_mps, command.vy_mps,
                                   command.wz_radps, cfg.com_body_m, cfg.raibert_k_s, cfg.swing_height_m,
                                   gait.swing_duration_s, gait.stance_duration_s)
            for leg in swing_legs:
                joints = slice(3 * leg, 3 * leg + 3)
                q_des, dq_des = targets.joints(int(leg), gait.swing_progress[leg], self._swing_start[leg], est,
                                               state.gyro_radps)
                out.q_des_rad[joints], out.dq_des_radps[joints] = q_des, dq_des
                out.kp_nm_per_rad[joints] = cfg.swing_kp_nm_per_rad
                out.kd_nms_per_rad[joints] = cfg.swing_kd_nms_per_rad
            requested = tau + out.kp_nm_per_rad * (out.q_des_rad - state.q_rad) + out.kd_nms_per_rad * (
                out.dq_des_radps - state.dq_radps)
        else:
            requested = tau - out.kd_nms_per_rad * state.dq_radps
        self.output.tau_requested_nm = requested
        self.output.saturated_joints = int(np.count_nonzero(np.abs(requested) > TORQUE_LIMIT_NM))
        np.clip(tau, -TORQUE_LIMIT_NM, TORQUE_LIMIT_NM, out=tau)
        return out

    def _record(self, eta, u1, u2, b_desired, result: QPResult, gait: GaitState, desired: Desired) -> None:
        o = self.output
        o.eta, o.u1, o.u2, o.b_desired = eta, u1, u2, b_desired
        o.forces_n, o.qp_status, o.qp_solved = result.forces_n, result.status, result.solved
        o.contact, o.desired_pos_m, o.desired_yaw_rad = gait.contact, desired.pos_m, desired.yaw_rad
        o.desired_height_m = desired.height_m
        o.adaptive = self.adaptive
