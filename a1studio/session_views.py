"""What the session shows outward: the scene's `Frame`, the status readout, the page's capabilities.

These are immutable snapshots the control loop makes (a frame every few
ticks, the stats on request); UI threads only read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from a1studio.control.controller import Command, Controller
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.goal import Pose2, steered_pose
from a1studio.robot import RobotState
from a1studio.sim_extras import Draggable, Payload, Push, SimExtras


@dataclass(frozen=True)
class Frame:
    """What the scene draws, copied by the loop: the pose of the robot (MuJoCo
    qpos layout: trunk position [m], quaternion wxyz, 12 joint angles [rad]),
    foot forces (12, world, ground on foot) [N] with contact flags, the
    desired trunk position [m] and yaw [rad], the active push force [N] and
    its point name, the payload on the robot, the footholds (4, 3) [m]: where
    each stance foot is pinned or each swing foot will land, and the trunk's
    planar pose as the controller estimates it (odometry frame), as is and
    less the walk's planned shift (`goal.steered_pose`: what click to go
    steers), and the drag-to-push spring's grabbed point and force while one is held."""

    time_s: float
    tick: int
    qpos: np.ndarray
    forces_n: np.ndarray
    contact: np.ndarray
    desired_pos_m: np.ndarray
    desired_yaw_rad: float
    push_force_n: np.ndarray
    push_point: str
    payload: Payload
    footholds_m: np.ndarray
    estimate: Pose2 = Pose2(0.0, 0.0, 0.0)
    steered: Pose2 = Pose2(0.0, 0.0, 0.0)
    drag: tuple[np.ndarray, np.ndarray] | None = None  # drag to push: grabbed point [m], force [N], world

    @property
    def shown(self) -> Pose2:
        """The trunk's planar pose as the scene draws it (the simulation's world, or the estimate)."""
        return Pose2.of(self.qpos[:3], self.qpos[3:7])


def make_frame(
    state: RobotState, tick: int, controller: Controller, sim: SimExtras | None, pushes: list[Push], payload: Payload
) -> Frame:
    """The frame for the scene: the true trunk pose of a simulation, the estimate on a real robot."""
    out = controller.output
    if sim is not None:
        pose = sim.true_pose()
        trunk_pos, trunk_quat = pose.pos_m, pose.quat_wxyz
    else:
        trunk_pos, trunk_quat = controller.estimator.pos_m, state.quat_wxyz
    qpos = np.concatenate([trunk_pos, trunk_quat, state.q_rad])
    push_force = sum((p.force_at(state.time_s) for p in pushes), np.zeros(3))
    push_point = pushes[-1].point if pushes else "center"
    return Frame(
        state.time_s,
        tick,
        qpos,
        np.array(out.forces_n),
        np.array(out.contact),
        np.array(out.desired_pos_m),
        float(out.desired_yaw_rad),
        push_force,
        push_point,
        payload,
        np.array(out.footholds_m),
        Pose2.of(controller.estimator.pos_m, state.quat_wxyz),
        steered_pose(controller, state.quat_wxyz),
        sim.drag_arrow() if isinstance(sim, Draggable) else None,
    )


@dataclass(frozen=True)
class SessionStats:
    """The status readout. Tick times are the controller step plus the robot exchange."""

    sim_time_s: float
    tick: int
    real_time_factor: float
    tick_ms_p50: float
    tick_ms_p99: float
    overruns: int
    qp_status: str
    qp_failures: int
    saturation_ticks: int
    controller: str
    clients: int
    paused: bool
    speed: float
    robot_kind: str
    payload_kg: float
    payload_on: bool
    param_apply_ticks: int
    fallen: bool  # a fall is latched: damping until Recover


def robot_capabilities(kind: str, embedded: bool) -> frozenset[str]:
    """What the page may offer for a robot: "sim" (payload, pushes, reset of the
    physics) for a simulated robot, wherever it runs; "embedded" (speed, pause,
    single step) when the simulation runs inside this process."""
    return frozenset({"sim"} if kind == "sim" else set()) | frozenset({"embedded"} if embedded else set())


def telemetry_values(controller: Controller, state: RobotState, command: Command) -> dict[str, ArrayLike]:
    """One telemetry row by field name (see `telemetry.TELEMETRY_FIELDS`)."""
    out, est, l1 = controller.output, controller.estimator, controller.l1.state
    _, pitch, yaw = rpy_from_rot(quat_to_rot(state.quat_wxyz))
    return {
        "t": state.time_s,
        "eta": out.eta,
        "eta_hat": l1.eta_hat,
        "theta_hat": l1.theta_hat,
        "u2": out.u2,
        "height_des_m": out.desired_height_m,
        "height_m": est.pos_m[2] - est.ground_height_m(),
        "pitch_des_rad": 0.0,
        "pitch_rad": pitch,
        "fz_n": out.forces_n[2::3],
        "vx_cmd_mps": command.vx_mps,
        "vx_mps": math.cos(yaw) * est.vel_mps[0] + math.sin(yaw) * est.vel_mps[1],  # heading frame
        "adaptive": float(controller.adaptive),
        "saturated_joints": out.saturated_joints,
    }
