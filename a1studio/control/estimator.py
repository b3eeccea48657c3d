"""State estimation from the robot's own sensors (no ground truth).

Frames: the estimate lives in an odometry frame aligned with gravity, its z
measured like the world's (the robot starts with its feet on z = 0 plus the
foot radius). Orientation R (body -> world) and the angular velocity come
from the IMU. Linear velocity: accelerometer integration corrected toward
leg odometry (stance feet assumed still) with time constant `velocity_tau_s`.
Horizontal position integrates the velocity. Height comes from leg
kinematics: each stance foot is pinned at the world point where it landed.
A foot counts as landed when it is scheduled in stance and its force sensor
reads at least `contact_force_n` (a foot scheduled down but still in the air
would otherwise be pinned too high, and the height would drift).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1studio.control.kinematics import FOOT_RADIUS_M, leg_kinematics
from a1studio.control.jit import njit
from a1studio.control.rotation import cross3, quat_to_rot
from a1studio.robot import GRAVITY_MPS2, RobotState

GRAVITY_VECTOR = np.array([0.0, 0.0, -GRAVITY_MPS2])


@dataclass
class Estimate:
    """Trunk state in the odometry frame and leg quantities of one tick.

    pos_m, vel_mps: trunk origin; rot: body -> world; omega_radps: world
    frame; feet_body_m (4,3): feet in the trunk frame; feet_rel_m (4,3): the
    same rotated into the world (p_i - p_c); jacobians (4,3,3) trunk frame.
    The arrays are the estimator's own: read them, do not modify them.
    """

    pos_m: np.ndarray
    vel_mps: np.ndarray
    rot: np.ndarray
    omega_radps: np.ndarray
    feet_body_m: np.ndarray
    feet_rel_m: np.ndarray
    jacobians: np.ndarray
    foot_anchor_m: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))
    ground_plane: np.ndarray = field(default_factory=lambda: np.zeros(3))  # z = a + b x + c y

    def ground_z(self, x_m: float, y_m: float) -> float:
        """Ground height [m] at (x, y) from the plane through the pinned feet."""
        a, b, c = self.ground_plane
        return float(a + b * x_m + c * y_m)

    @property
    def feet_world_m(self) -> np.ndarray:
        return self.pos_m + self.feet_rel_m


def fit_ground_plane(anchors_m: np.ndarray) -> np.ndarray:
    """Least-squares plane z = a + b x + c y through the foot contact points (4, 3), minus the foot radius."""
    design = np.column_stack([np.ones(len(anchors_m)), anchors_m[:, 0], anchors_m[:, 1]])
    normal = design.T @ design + 1e-9 * np.eye(3)
    return np.linalg.solve(normal, design.T @ (anchors_m[:, 2] - FOOT_RADIUS_M))


@njit
def _estimate(q, dq, quat, gyro, acc, foot_force, stance, dt_s, velocity_gain, contact_force_n,
              pos, vel, anchor, was_contact):
    """One estimator tick; updates pos, vel, anchor and was_contact in place.

    Returns rot, omega (world), feet (trunk), feet - trunk (world), Jacobians, and
    whether a foot landed this tick.
    """
    rot = quat_to_rot(quat)
    feet_body, jacobians = leg_kinematics(q)
    feet_rel = feet_body @ rot.T
    # Velocity: accelerometer prediction, corrected by leg odometry (stance feet still).
    vel += (rot @ acc + GRAVITY_VECTOR) * dt_s
    stance_count = 0
    odometry = np.zeros(3)
    for leg in range(4):
        if stance[leg]:
            foot_velocity = jacobians[leg] @ dq[3 * leg: 3 * leg + 3] + cross3(gyro, feet_body[leg])
            odometry -= foot_velocity
            stance_count += 1
    if stance_count:
        vel += velocity_gain * (rot @ (odometry / stance_count) - vel)
    pos += vel * dt_s
    # Feet that just landed (scheduled down and pressing) are pinned; height from the pinned feet.
    touching = stance & (foot_force >= contact_force_n)
    if not touching.any():
        touching = stance.copy()
    landed = False
    height_sum, touching_count = 0.0, 0
    for leg in range(4):
        if touching[leg] and not was_contact[leg]:
            anchor[leg] = pos + feet_rel[leg]
            landed = True
        if touching[leg]:
            height_sum += anchor[leg, 2] - feet_rel[leg, 2]
            touching_count += 1
        was_contact[leg] = touching[leg]
    if touching_count:
        pos[2] = height_sum / touching_count
    return rot, rot @ gyro, feet_body, feet_rel, jacobians, landed


class StateEstimator:
    def __init__(self, velocity_tau_s: float = 0.02, contact_force_n: float = 5.0):
        self.velocity_tau_s = velocity_tau_s
        self.contact_force_n = contact_force_n
        self.pos_m = np.zeros(3)
        self.vel_mps = np.zeros(3)
        self.anchor_m = np.zeros((4, 3))
        self._was_contact = np.ones(4, bool)
        self._initialised = False
        self._plane_ready = False
        self.ground_plane = np.zeros(3)
        self._ground_m = 0.0

    def reset(self) -> None:
        self._initialised = False
        self._plane_ready = False

    def update(self, state: RobotState, contact: np.ndarray, dt_s: float) -> Estimate:
        if not self._initialised:
            feet_body, _ = leg_kinematics(state.q_rad)
            feet_rel = feet_body @ quat_to_rot(state.quat_wxyz).T
            self.pos_m = np.array([0.0, 0.0, FOOT_RADIUS_M - feet_rel[:, 2].mean()])
            self.vel_mps = np.zeros(3)
            self.anchor_m = self.pos_m + feet_rel
            self._was_contact = np.ones(4, bool)
            self._initialised = True
        rot, omega, feet_body, feet_rel, jacobians, landed = _estimate(
            state.q_rad, state.dq_radps, state.quat_wxyz, state.gyro_radps, state.acc_mps2, state.foot_force_n,
            np.asarray(contact, bool), dt_s, min(dt_s / self.velocity_tau_s, 1.0), self.contact_force_n,
            self.pos_m, self.vel_mps, self.anchor_m, self._was_contact)
        if landed or not self._plane_ready:
            self.ground_plane = fit_ground_plane(self.anchor_m)
            self._ground_m = float(self.anchor_m[:, 2].mean() - FOOT_RADIUS_M)
            self._plane_ready = True
        return Estimate(self.pos_m.copy(), self.vel_mps.copy(), rot, omega, feet_body, feet_rel, jacobians,
                        self.anchor_m, self.ground_plane)

    def ground_height_m(self) -> float:
        """Mean height of the ground under the pinned feet (foot centre minus radius)."""
        return self._ground_m
