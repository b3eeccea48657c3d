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
- The robot's body (link offsets and lengths, leg masses and COMs, foot
  radius) is `RobotFacts`, derived from its model once at start
  (a1studio.control.model_facts); it never changes with the parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.estimator import Estimate, StateEstimator
from a1studio.control.gait import GaitScheduler, GaitState
from a1studio.control.jit import njit
from a1studio.control.joints import joint_targets
from a1studio.control.l1 import L1Adaptation
from a1studio.control.model_facts import RobotFacts, default_facts
from a1studio.control.qp import BalanceQP, QPResult
from a1studio.control.rotation import log_so3, yaw_of
from a1studio.control.touchdown import EarlyTouchdown
from a1studio.control.trajectory import Desired, DesiredTrajectory
from a1studio.params import spec
from a1studio.robot import GRAVITY_MPS2, JointCommand, RobotState

GRAVITY_WRENCH_UNIT = np.array([0.0, 0.0, GRAVITY_MPS2, 0.0, 0.0, 0.0])
_ZERO6 = np.zeros(6)
BACKWARD_WALK_MPS = 0.02  # below -this forward speed the walk uses its backward order


@dataclass
class Command:
    """Operator input: heading-frame velocity [m/s], yaw rate [rad/s], height [m], gait."""

    vx_mps: float = 0.0
    vy_mps: float = 0.0
    wz_radps: float = 0.0
    height_m: float = float(spec("command.height_m").default)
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
    footholds_m: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))  # pinned or planned, odometry
    qp_status: str = ""
    qp_solved: bool = True
    contact: np.ndarray = field(default_factory=lambda: np.ones(4, bool))
    desired_pos_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    desired_yaw_rad: float = 0.0
    desired_height_m: float = 0.0  # above the ground under the feet
    tau_requested_nm: np.ndarray = field(default_factory=lambda: np.zeros(12))
    saturated_joints: int = 0
    adaptive: bool = False


@njit
def control_law(
    pos_m,
    rot,
    vel_mps,
    omega_radps,
    feet_rel_m,
    pos_desired_m,
    rot_desired,
    vel_desired_mps,
    yaw_rate_desired_radps,
    kp,
    kd,
    mass_kg,
    inertia_body_kgm2,
    com_body_m,
):
    """eta (12), u1 = -K_P e - K_D de (6), M_bar (6x6, world), the QP's lever arms (4, 3) and the swing
    legs' reference twist [v_d; omega_d] - K_P / K_D e (6)."""
    eta = np.empty(12)
    eta[:3] = pos_m - pos_desired_m
    eta[3:6] = log_so3(rot @ rot_desired.T)
    eta[6:9] = vel_mps - vel_desired_mps
    eta[9:12] = omega_radps
    eta[11] -= yaw_rate_desired_radps
    u1 = -kp * eta[:6] - kd * eta[6:]
    mass_matrix = np.zeros((6, 6))
    mass_matrix[0, 0] = mass_matrix[1, 1] = mass_matrix[2, 2] = mass_kg
    mass_matrix[3:, 3:] = rot @ inertia_body_kgm2 @ rot.T
    feet_from_com = feet_rel_m - rot @ com_body_m
    reference_twist = np.empty(6)
    reference_twist[:3] = vel_desired_mps
    reference_twist[3:5] = 0.0
    reference_twist[5] = yaw_rate_desired_radps
    reference_twist -= kp / kd * eta[:6]
    return eta, u1, mass_matrix, feet_from_com, reference_twist


@njit
def wrench_demand(mass_matrix, u1, u2, gravity_wrench):
    """b_d = M_bar (u1 + u2) + G_bar (6,)."""
    return mass_matrix @ (u1 + u2) + gravity_wrench


@njit
def track_lift_off(was_contact, contact, pos_m, feet_rel_m, swing_start_m):
    """Legs lifting off this tick start their swing where their foot is (odometry frame); in place,
    `was_contact` becomes `contact`."""
    for leg in range(4):
        if was_contact[leg] and not contact[leg]:
            swing_start_m[leg] = pos_m + feet_rel_m[leg]
        was_contact[leg] = contact[leg]


class Controller:
    """Pure control law with its own small state; `step` does no I/O."""

    def __init__(self, config: ControllerConfig | None = None, facts: RobotFacts | None = None):
        """`facts`: the robot driven (default: models/a1.xml); `config`: everything tunable."""
        self.config = config or ControllerConfig.from_values()
        self.facts = facts or default_facts()
        self.gait = GaitScheduler(feet_xy_m=self.facts.nominal_feet_xy_m)
        self.touchdown = EarlyTouchdown()
        self.estimator = StateEstimator(facts=self.facts)
        self.trajectory = DesiredTrajectory()
        self.qp = BalanceQP()
        self.l1 = L1Adaptation(self.config)
        self.adaptive = self.config.adaptive
        self.output = ControlOutput()
        self.swing_saturations = 0
        self._initialised = False
        self._swing_start = np.zeros((4, 3))
        self._footholds = np.zeros((4, 3))
        self._was_contact = np.ones(4, bool)
        self.configure(self.config)

    # -- configuration ----------------------------------------------------------
    def configure(self, config: ControllerConfig) -> None:
        """Apply a new configuration at a tick boundary, all or nothing.

        The L1 part (P of every gain set, filter, stability checks: see
        `l1.reference_model_p`) is built and checked first; if it is refused
        (ValueError) nothing changes: not the gains, not the gait, not the
        baseline/adaptive switch.
        """
        self.l1.configure(config)  # raises before storing anything
        switched = config.adaptive != self.adaptive
        self.config = config
        self._gravity_wrench = config.mass_kg * GRAVITY_WRENCH_UNIT  # G_bar [N, N m]
        self.estimator.foot_stiffness_n_per_m = config.foot_stiffness_n_per_m
        self.estimator.foot_damping_nspm = config.foot_damping_nspm
        self.estimator.foot_rubber_m = config.foot_rubber_m
        self.gait.walk_period_s = config.walk_period_s
        self.gait.trot_period_s = config.trot_period_s
        self.gait.com_shift = config.com_shift
        if switched:
            self.set_adaptive(config.adaptive)

    def set_adaptive(self, on: bool) -> None:
        """Switch baseline <-> adaptive at the next tick, without a jolt.

        Switching on starts the adaptation from rest (theta_hat = 0, filter at
        rest) with the predictor seeded at the measured eta, so u2 grows from
        zero; this holds for a re-enable too: estimates from an earlier
        adaptive spell are dropped (see `L1Adaptation.reseed`). The filter
        state is carried only while the adaptive controller stays on;
        switching off removes u2 (the baseline has none).
        """
        if on and not self.adaptive:
            self.l1.reseed(self.output.eta)
        self.adaptive = on

    def reset_adaptation(self) -> None:
        """Forget the L1 estimates (theta_hat = 0, filter at rest), the predictor at the measured eta."""
        self.l1.reset(self.output.eta)

    def reset(self) -> None:
        """Start afresh: gait standing, estimator, QP warm start and adaptation reset."""
        self.gait.reset()
        self.touchdown.reset()
        self.estimator.reset()
        self.qp.reset()
        self.l1.reset()
        self._initialised = False
        self.output = ControlOutput()

    # -- the control law ---------------------------------------------------------
    def step(self, state: RobotState, command: Command, dt_s: float) -> JointCommand:
        """One control tick: the joint command for `state` under `command`; every internal lands in `output`."""
        cfg = self.config
        self.gait.request(command.gait, backward=command.vx_mps < -BACKWARD_WALK_MPS)
        gait = self.touchdown.apply(self.gait.step(dt_s), state.foot_force_n)
        est = self.estimator.update(state, gait.contact, dt_s)
        yaw = yaw_of(est.rot)
        if not self._initialised:
            self.trajectory.reset(est.pos_m, yaw, self.estimator.ground_height_m())
            self._swing_start = est.feet_world_m.copy()
            self._initialised = True
        moving = gait.gait != "stand"  # standing holds still whatever the speed command
        desired = self.trajectory.step(
            command.vx_mps * moving,
            command.vy_mps * moving,
            command.wz_radps * moving,
            command.height_m,
            gait.com_offset_m,
            self.estimator.ground_height_m(),
            est.pos_m,
            yaw,
            dt_s,
        )
        eta, u1, mass_matrix, feet_from_com, reference_twist = control_law(
            est.pos_m,
            est.rot,
            est.vel_mps,
            est.omega_radps,
            est.feet_rel_m,
            desired.pos_m,
            desired.rot,
            desired.vel_mps,
            desired.yaw_rate_radps,
            *cfg.pd_gains(gait.gait),
            cfg.mass_kg,
            cfg.inertia_body_kgm2,
            cfg.com_body_m,
        )
        gravity = self._gravity_wrench
        if self.adaptive:
            u2 = self.l1.step(eta, feet_from_com, gait.contact, mass_matrix, gravity, dt_s, gait.gait)
        else:
            u2 = _ZERO6
        b_desired = wrench_demand(mass_matrix, u1, u2, gravity)
        result = self.qp.solve(feet_from_com, gait.contact, b_desired, cfg.qp)
        command_out = self._joint_command(state, est, gait, desired, reference_twist, result)
        self._record(eta, u1, u2, b_desired, result, gait, desired)
        self.output.feet_from_com_m = feet_from_com
        return command_out

    def _joint_command(
        self,
        state: RobotState,
        est: Estimate,
        gait: GaitState,
        desired: Desired,
        reference_twist: np.ndarray,
        result: QPResult,
    ) -> JointCommand:
        cfg, facts = self.config, self.facts
        contact = gait.contact
        track_lift_off(self._was_contact, contact, est.pos_m, est.feet_rel_m, self._swing_start)
        vel_xy_desired = desired.base_vel_mps[:2]
        # Footholds are laid out around where the trunk is, not where it should be: the estimated position less
        # the walk's COM shift. Around the desired path, a trunk pushed or drifted sideways (up to the
        # trajectory's 12 cm lag) stands beside its support line and leans: the loaded trot tipped over that way.
        hip_base_xy = est.pos_m[:2] - desired.pos_m[:2] + desired.base_pos_m[:2]
        out = JointCommand()
        requested, saturated = joint_targets(
            state.q_rad,
            state.dq_radps,
            state.gyro_radps,
            est.rot,
            est.jacobians,
            result.forces_n,
            contact,
            gait.swing_progress,
            self._swing_start,
            est.pos_m,
            est.vel_mps,
            est.ground_plane,
            hip_base_xy,
            desired.yaw_rad,
            vel_xy_desired,
            desired.yaw_rate_radps,
            reference_twist,
            cfg.com_body_m,
            cfg.raibert_k_s,
            cfg.swing_height_m,
            gait.swing_duration_s,
            gait.stance_duration_s,
            cfg.swing_kp_nm_per_rad,
            cfg.swing_kd_nms_per_rad,
            cfg.stance_kd_nms_per_rad,
            cfg.joint_damping_nms_per_rad,
            cfg.joint_friction_nm,
            cfg.friction_speed_radps,
            cfg.stance_damping_frac,
            est.foot_anchor_m,
            est.foot_sink_rate_mps,
            facts.leg_geometry,
            facts.leg_links,
            facts.nominal_feet_xy_m,
            facts.foot_radius_m,
            out.q_des_rad,
            out.dq_des_radps,
            out.kp_nm_per_rad,
            out.kd_nms_per_rad,
            out.tau_ff_nm,
            self._footholds,
        )
        self.output.footholds_m = self._footholds
        self.output.tau_requested_nm = requested
        self.output.saturated_joints = saturated
        return out

    def _record(self, eta, u1, u2, b_desired, result: QPResult, gait: GaitState, desired: Desired) -> None:
        o = self.output
        o.eta, o.u1, o.u2, o.b_desired = eta, u1, u2, b_desired
        o.forces_n, o.qp_status, o.qp_solved = result.forces_n, result.status, result.solved
        o.contact, o.desired_pos_m, o.desired_yaw_rad = gait.contact, desired.pos_m, desired.yaw_rad
        o.desired_height_m = desired.height_m
        o.adaptive = self.adaptive
