"""State estimation from the robot's own sensors (no ground truth).

Frames: the estimate lives in an odometry frame aligned with gravity, its z
measured like the world's (the robot starts with its feet on the ground at
z = 0). Orientation R (body -> world) and the angular velocity come from the
IMU. Linear velocity: accelerometer integration corrected toward leg odometry
with time constant `velocity_tau_s`. Horizontal position integrates the
velocity. Height comes from leg kinematics: each stance foot's *contact
point* is pinned on the ground where the foot landed.

Feet are spheres of radius r that give under load (rubber that hardens as it
is squeezed, a1studio.control.foot_rubber: F = g(s) (k s + c ds/dt); k = 0
means rigid), so a foot's centre is rho = r - s above its contact point; s is
tracked from the force sensor through that model.
Leg odometry takes the stance foot as rolling without slipping on level
ground: its centre moves at omega_calf x (rho z_hat) + (d rho / dt) z_hat,
omega_calf the calf's angular velocity in the world (without the second term
the rubber's give under a growing load reads as the trunk rising). A foot counts as landed when it is scheduled
in stance and its force sensor reads at least `contact_force_n`; only such
feet are pinned and enter the odometry (a foot scheduled down but still in
the air would be pinned too high, and a foot scheduled up but still loaded
would report the rebound of its rubber as trunk motion: either makes the
height climb step after step). A sensor that reads NaN (feet not calibrated)
leaves that foot's contact to the schedule.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1studio.control.foot_rubber import sink_at_rest_m, sink_step_m
from a1studio.control.jit import njit
from a1studio.control.kinematics import leg_kinematics
from a1studio.control.model_facts import RobotFacts, default_facts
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
    foot_anchor_m: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))  # pinned contact points
    ground_plane: np.ndarray = field(default_factory=lambda: np.zeros(3))  # z = a + b x + c y
    foot_sink_rate_mps: np.ndarray = field(default_factory=lambda: np.zeros(4))  # how fast each foot sinks in

    def ground_z(self, x_m: float, y_m: float) -> float:
        """Ground height [m] at (x, y) from the plane through the pinned feet."""
        a, b, c = self.ground_plane
        return float(a + b * x_m + c * y_m)

    @property
    def feet_world_m(self) -> np.ndarray:
        """The feet in the odometry frame [m] (4, 3)."""
        return self.pos_m + self.feet_rel_m


def fit_ground_plane(contacts_m: np.ndarray) -> np.ndarray:
    """Least-squares plane z = a + b x + c y through the pinned contact points (4, 3)."""
    design = np.column_stack([np.ones(len(contacts_m)), contacts_m[:, 0], contacts_m[:, 1]])
    normal = design.T @ design + 1e-9 * np.eye(3)
    return np.linalg.solve(normal, design.T @ contacts_m[:, 2])


@njit
def _estimate(
    q,
    dq,
    quat,
    gyro,
    acc,
    foot_force,
    stance,
    dt_s,
    velocity_gain,
    height_gains,
    contact_force_n,
    geometry,
    foot_radius_m,
    foot_stiffness_n_per_m,
    foot_damping_nspm,
    foot_rubber_m,
    pos,
    vel,
    anchor,
    was_contact,
    vertical,
    sink,
    sink_rate,
):
    """One estimator tick; updates pos, vel, anchor (contact points), was_contact, the vertical
    filter's [z, vz] and each foot's sink in place.

    Returns rot, omega (world), feet (trunk), feet - trunk (world), Jacobians, and
    whether a foot landed this tick.
    """
    rot = quat_to_rot(quat)
    omega = rot @ gyro
    feet_body, jacobians = leg_kinematics(q, geometry)
    feet_rel = feet_body @ rot.T
    # Feet on the ground: scheduled down and pressing (a foot scheduled down but still in the air, or
    # scheduled up but still loaded, tells nothing of the trunk's motion and must not be pinned).
    # A foot whose sensor reads NaN (uncalibrated, a1studio calibrate-feet) is taken from the schedule,
    # and as rigid: the rubber's sink is then unknown.
    known = np.isfinite(foot_force)
    touching = stance & (np.logical_not(known) | (foot_force >= contact_force_n))
    rho = np.empty(4)
    for leg in range(4):
        force = foot_force[leg] if known[leg] and foot_force[leg] >= contact_force_n else 0.0
        previous = sink[leg]
        sink[leg] = min(
            sink_step_m(previous, force, foot_stiffness_n_per_m, foot_damping_nspm, foot_rubber_m, dt_s), foot_radius_m
        )
        sink_rate[leg] = (sink[leg] - previous) / dt_s
        rho[leg] = foot_radius_m - sink[leg]
    # Velocity: accelerometer prediction, corrected by leg odometry (touching feet roll, never slip).
    vel += (rot @ acc + GRAVITY_VECTOR) * dt_s
    stance_count = 0
    odometry = np.zeros(3)
    for leg in range(4):
        if touching[leg]:
            j = 3 * leg
            foot_velocity = jacobians[leg] @ dq[j : j + 3] + cross3(gyro, feet_body[leg])  # vs trunk, trunk frame
            # The calf's angular velocity: trunk + abduction about x + thigh and calf about the abducted y.
            c0, s0, rate = np.cos(q[j]), np.sin(q[j]), dq[j + 1] + dq[j + 2]
            calf_omega = rot @ (gyro + np.array([dq[j], c0 * rate, s0 * rate]))
            rolling = cross3(calf_omega, np.array([0.0, 0.0, rho[leg]]))
            odometry += rolling - rot @ foot_velocity
            stance_count += 1
    if stance_count:
        vel[:2] += velocity_gain * (odometry[:2] / stance_count - vel[:2])
    pos[:2] += vel[:2] * dt_s
    # Feet that just landed pin their contact point; the height comes from the pins (with none on the
    # ground, from the velocity alone until a foot lands).
    landed = False
    height_sum, touching_count = 0.0, 0
    for leg in range(4):
        if touching[leg] and not was_contact[leg]:
            anchor[leg] = pos + feet_rel[leg]
            anchor[leg, 2] -= rho[leg]
            landed = True
        if touching[leg]:
            height_sum += anchor[leg, 2] + rho[leg] - feet_rel[leg, 2]
            touching_count += 1
        was_contact[leg] = touching[leg]
    if touching_count:
        pos[2] = height_sum / touching_count
    # Vertical: accelerometer prediction corrected toward the pinned height (a second-order
    # complementary filter); its rate is the vertical velocity.
    world_acc_z = (rot @ acc)[2] - 9.81
    vertical[0] += vertical[1] * dt_s + 0.5 * world_acc_z * dt_s * dt_s
    vertical[1] += world_acc_z * dt_s
    if touching_count:
        innovation = pos[2] - vertical[0]
        vertical[0] += height_gains[0] * innovation
        vertical[1] += height_gains[1] * innovation
    else:
        pos[2] = vertical[0]
    vel[2] = vertical[1]
    return rot, omega, feet_body, feet_rel, jacobians, landed


class StateEstimator:
    """Trunk pose and velocity from IMU, encoders and foot force sensors (module docstring).

    `facts`: the robot's leg geometry and foot radius (default: models/a1.xml);
    `foot_stiffness_n_per_m`, `foot_damping_nspm` and `foot_rubber_m` the feet's calibration (k = 0:
    rigid feet; a1studio.control.foot_rubber).
    """

    def __init__(
        self,
        velocity_tau_s: float = 0.02,
        contact_force_n: float = 5.0,
        facts: RobotFacts | None = None,
        foot_stiffness_n_per_m: float = 0.0,
        foot_damping_nspm: float = 0.0,
        foot_rubber_m: float = 0.02,
        height_bandwidth_radps: float = 20.0,
    ):
        """See the class docstring; `height_bandwidth_radps` is the vertical filter's bandwidth."""
        self.facts = facts or default_facts()
        self.foot_radius_m = self.facts.foot_radius_m
        self.foot_damping_nspm = foot_damping_nspm
        self.foot_rubber_m = foot_rubber_m
        self.velocity_tau_s = velocity_tau_s
        self.height_bandwidth_radps = height_bandwidth_radps
        self.contact_force_n = contact_force_n
        self.foot_stiffness_n_per_m = foot_stiffness_n_per_m
        self.pos_m = np.zeros(3)
        self.vel_mps = np.zeros(3)
        self.anchor_m = np.zeros((4, 3))
        self._was_contact = np.ones(4, bool)
        self._vertical = np.zeros(2)  # the vertical filter's [z, vz]
        self._sink_m = np.zeros(4)
        self._sink_rate_mps = np.zeros(4)
        self._initialised = False
        self._plane_ready = False
        self.ground_plane = np.zeros(3)
        self._ground_m = 0.0
        self._gains_key: tuple[float, float, float] | None = None
        self._gains_value = (0.0, np.zeros(2))

    def reset(self) -> None:
        """Re-initialise at the next update (from the current leg kinematics, at rest)."""
        self._initialised = False
        self._plane_ready = False

    def update(self, state: RobotState, contact: np.ndarray, dt_s: float) -> Estimate:
        """One tick: the estimate for `state` with the gait's stance schedule `contact` (4,) bool."""
        if not self._initialised:
            feet_body, _ = leg_kinematics(state.q_rad, self.facts.leg_geometry)
            feet_rel = feet_body @ quat_to_rot(state.quat_wxyz).T
            self._sink_m = np.array(
                [
                    min(sink_at_rest_m(f, self.foot_stiffness_n_per_m, self.foot_rubber_m), self.foot_radius_m)
                    for f in state.foot_force_n
                ]
            )  # standing still
            rho = self.foot_radius_m - self._sink_m
            self.pos_m = np.array([0.0, 0.0, float(np.mean(rho - feet_rel[:, 2]))])
            self.vel_mps = np.zeros(3)
            self.anchor_m = self.pos_m + feet_rel
            self.anchor_m[:, 2] -= rho
            self._vertical = np.array([self.pos_m[2], 0.0])
            self._was_contact = np.ones(4, bool)
            self._initialised = True
        rot, omega, feet_body, feet_rel, jacobians, landed = _estimate(
            state.q_rad,
            state.dq_radps,
            state.quat_wxyz,
            state.gyro_radps,
            state.acc_mps2,
            state.foot_force_n,
            np.asarray(contact, bool),
            dt_s,
            *self._gains(dt_s),
            self.contact_force_n,
            self.facts.leg_geometry,
            self.foot_radius_m,
            self.foot_stiffness_n_per_m,
            self.foot_damping_nspm,
            self.foot_rubber_m,
            self.pos_m,
            self.vel_mps,
            self.anchor_m,
            self._was_contact,
            self._vertical,
            self._sink_m,
            self._sink_rate_mps,
        )
        if landed or not self._plane_ready:
            self.ground_plane = fit_ground_plane(self.anchor_m)
            self._ground_m = float(self.anchor_m[:, 2].mean())
            self._plane_ready = True
        return Estimate(
            self.pos_m.copy(),
            self.vel_mps.copy(),
            rot,
            omega,
            feet_body,
            feet_rel,
            jacobians,
            self.anchor_m,
            self.ground_plane,
            self._sink_rate_mps,
        )

    def _gains(self, dt_s: float) -> tuple[float, np.ndarray]:
        """Per-tick gains for a tick of `dt_s`: the velocity correction's, and the vertical filter's, a
        critically damped second-order loop at `height_bandwidth_radps` (l_z = 2 w T, l_v = w^2 T).
        Kept until the tick or a time constant changes."""
        key = (dt_s, self.velocity_tau_s, self.height_bandwidth_radps)
        if key != self._gains_key:
            w = self.height_bandwidth_radps
            self._gains_value = (
                min(dt_s / self.velocity_tau_s, 1.0),
                np.array([min(2.0 * w * dt_s, 1.0), w * w * dt_s]),
            )
            self._gains_key = key
        return self._gains_value

    def ground_height_m(self) -> float:
        """Mean height [m] of the ground under the pinned feet (their contact points)."""
        return self._ground_m
