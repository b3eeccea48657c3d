"""Headless closed-loop scenarios: the same path the studio, tests and benchmarks use.

A scenario runs the controller against a robot backend as fast as it can and
measures the result from MuJoCo's true trunk pose against the controller's
desired trajectory, over t >= `settle_s` (1 s). All errors are absolute values.
The height error is the true height of the trunk above the terrain below it
(a ray cast) minus the desired height; roll and pitch are desired level.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

from typing import Protocol

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.params import DEFAULT_WORLD, Value, defaults, load_preset
from a1studio.robot import JointCommand, RobotState
from a1studio.sim.mujoco_robot import FLOOR_TERRAINS, MujocoRobot, TruePose
from a1studio.sim.options import sim_config
from a1studio.sim.payload import Payload
from a1studio.sim.push import Push
from a1studio.sim.randomize import randomize_scenario
from a1studio.sim.world import load_world

CONTROLLERS = ("baseline", "adaptive")


class SimulatedRobot(Protocol):
    """A robot backend with the simulation-only extras a scenario needs."""

    dt_s: float

    def read_state(self) -> RobotState: ...
    def exchange(self, cmd: JointCommand) -> RobotState: ...
    def set_payload(self, payload: Payload) -> None: ...
    def add_push(self, push: Push) -> None: ...
    def true_pose(self) -> TruePose: ...
    def ground_height_m(self, point_m: np.ndarray) -> float: ...
FALL_HEIGHT_M = 0.12
FALL_TILT_DEG = 60.0
SETTLE_S = 1.0
FINAL_WINDOW_S = 2.0


@dataclass
class Scenario:
    controller: str = "baseline"
    gait: str = "stand"
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    wz_radps: float = 0.0
    height_m: float = 0.28
    duration_s: float = 5.0
    payload_kg: float = 0.0
    payload_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_at_s: float = 0.0
    pushes: list[Push] = field(default_factory=list)
    terrain: str = "flat"
    preset: str = "iros2021"
    seed: int = 0
    adaptive_at_s: float | None = None  # switch the adaptive controller on at this time
    overrides: dict[str, Value] = field(default_factory=dict)  # parameter values on top of the preset
    world: str = DEFAULT_WORLD  # world name (presets/worlds/) or file: the sim.* values under the preset
    randomize: int | None = None  # seed of a random world around `world` (a1studio.sim.randomize)

    def validate(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ValueError(f"--controller: expected one of {', '.join(CONTROLLERS)}, got {self.controller!r}")
        if not (0.0 < self.duration_s <= 600.0):
            raise ValueError(f"--duration: expected 0 < seconds <= 600, got {self.duration_s}")
        if not (0.0 <= self.payload_kg <= 15.0):
            raise ValueError(f"--payload: expected 0 to 15 kg, got {self.payload_kg}")
        if self.payload_at_s < 0:
            raise ValueError(f"--payload-at: expected seconds >= 0, got {self.payload_at_s}")


@dataclass
class Trace:
    """Time series of a run, sampled every `every` ticks (for plots and reports)."""

    every: int = 10
    rows: list[list[float]] = field(default_factory=list)
    columns: tuple[str, ...] = ("t", "z_err", "pitch_err_deg", "roll_err_deg", "fz_total",
                                "theta_z", "theta_roll", "theta_pitch", "u2_z", "u2_roll", "u2_pitch")

    def array(self) -> np.ndarray:
        return np.array(self.rows) if self.rows else np.zeros((0, len(self.columns)))


def parameter_values(scenario: Scenario) -> dict[str, Value]:
    values = defaults() | load_world(scenario.world) | load_preset(scenario.preset) | dict(scenario.overrides)
    values["l1.adaptive"] = scenario.controller == "adaptive" and scenario.adaptive_at_s is None
    return values


def warm_up() -> None:
    """Run a few ticks of every controller path so numba compiles (or loads) them now."""
    for controller, gait in (("adaptive", "walk"), ("baseline", "trot")):
        run_scenario(Scenario(controller=controller, gait=gait, duration_s=0.05))


def run_scenario(scenario: Scenario, progress: Callable[[float], None] | None = None,
                 trace: Trace | None = None, robot: SimulatedRobot | None = None) -> dict:
    """Run one scenario and return the JSON metrics.

    `robot` defaults to the embedded MuJoCo simulation; any backend with the
    sim extras (payload, pushes, ground truth) can stand in, e.g. a zenoh link
    to a simulated bridge.
    """
    scenario.validate()
    random_world = None
    if scenario.randomize is not None:
        scenario, random_world = randomize_scenario(scenario, parameter_values(scenario))
    values = parameter_values(scenario)
    if robot is None:
        robot = MujocoRobot(sim_config(scenario.terrain, scenario.seed, values))
    controller = Controller(ControllerConfig.from_values(values))
    command = Command(scenario.vx_mps, scenario.vy_mps, scenario.wz_radps, scenario.height_m, scenario.gait)
    for push in scenario.pushes:
        robot.add_push(push)
    payload = Payload(scenario.payload_kg, tuple(scenario.payload_offset_m))
    payload_on = False

    dt = robot.dt_s
    ticks = int(round(scenario.duration_s / dt))
    state = robot.read_state()
    start_pose = robot.true_pose()
    start_rot = quat_to_rot(start_pose.quat_wxyz)
    start_yaw = float(rpy_from_rot(start_rot)[2])
    heading_x, heading_y = start_rot[:, 0].copy(), start_rot[:, 1].copy()
    heading_x[2] = heading_y[2] = 0.0
    heading_x /= np.linalg.norm(heading_x)
    heading_y /= np.linalg.norm(heading_y)

    z_errors, pitch_errors, roll_errors, tick_s = [], [], [], np.zeros(ticks)
    fz_totals = np.zeros(ticks)
    saturated_ticks, fell, ground_z, ticks_done = 0, False, 0.0, 0
    wall_start = time.perf_counter()
    for k in range(ticks):
        t = k * dt
        if not payload_on and scenario.payload_kg > 0 and t >= scenario.payload_at_s:
            robot.set_payload(payload)
            payload_on = True
        if scenario.adaptive_at_s is not None and t >= scenario.adaptive_at_s and not controller.adaptive:
            controller.set_adaptive(True)
        t0 = time.perf_counter()
        joint_command = controller.step(state, command, dt)
        tick_s[k] = time.perf_counter() - t0
        state = robot.exchange(joint_command)
        ticks_done = k + 1
        out = controller.output
        saturated_ticks += out.saturated_joints > 0
        fz_totals[k] = out.forces_n[2::3].sum()

        pose = robot.true_pose()
        rpy = rpy_from_rot(quat_to_rot(pose.quat_wxyz))
        if k % 20 == 0:
            ground_z = robot.ground_height_m(pose.pos_m) if scenario.terrain not in FLOOR_TERRAINS else 0.0
        if pose.pos_m[2] - ground_z < FALL_HEIGHT_M or np.degrees(max(abs(rpy[0]), abs(rpy[1]))) > FALL_TILT_DEG:
            fell = True
            break
        z_error = pose.pos_m[2] - ground_z - out.desired_height_m
        if t + dt >= SETTLE_S:
            z_errors.append(abs(z_error))
            pitch_errors.append(abs(np.degrees(rpy[1])))
            roll_errors.append(abs(np.degrees(rpy[0])))
        if trace is not None and k % trace.every == 0:
            l1 = controller.l1.state
            trace.rows.append([t, z_error, np.degrees(rpy[1]), np.degrees(rpy[0]), float(out.forces_n[2::3].sum()),
                               l1.theta_hat[2], l1.theta_hat[3], l1.theta_hat[4], out.u2[2], out.u2[3], out.u2[4]])
        if progress is not None and k % 500 == 0:
            progress(t / scenario.duration_s)
    wall_s = time.perf_counter() - wall_start
    if progress is not None:
        progress(1.0)

    end_pose = robot.true_pose()
    displacement = end_pose.pos_m - start_pose.pos_m
    end_yaw = float(rpy_from_rot(quat_to_rot(end_pose.quat_wxyz))[2])
    z_arr = np.array(z_errors) if z_errors else np.zeros(1)
    final_n = max(1, int(FINAL_WINDOW_S / dt))
    ticks_measured = tick_s[:ticks_done]
    l1_state = controller.l1.state
    return {
        "controller": scenario.controller,
        "gait": scenario.gait,
        "terrain": scenario.terrain,
        "world": scenario.world,
        "random_world": random_world.summary() if random_world else None,
        "payload_kg": scenario.payload_kg,
        "duration_s": scenario.duration_s,
        "simulated_s": round(ticks_done * dt, 4),
        "fell": fell,
        "z_err_rms_m": float(np.sqrt(np.mean(z_arr**2))),
        "z_err_max_m": float(np.max(z_arr)),
        "z_err_final_m": float(np.mean(z_arr[-final_n:])),
        "pitch_err_max_deg": float(max(pitch_errors, default=0.0)),
        "roll_err_max_deg": float(max(roll_errors, default=0.0)),
        "forward_m": float(displacement @ heading_x),
        "lateral_m": float(displacement @ heading_y),
        "yaw_change_deg": float(np.degrees((end_yaw - start_yaw + np.pi) % (2 * np.pi) - np.pi)),
        "torque_saturation_frac": saturated_ticks / max(ticks_done, 1),
        "tick_us_p50": float(np.percentile(ticks_measured, 50) * 1e6),
        "tick_us_p99": float(np.percentile(ticks_measured, 99) * 1e6),
        "real_time_factor": ticks_done * dt / wall_s if wall_s > 0 else 0.0,
        "fz_total_final_n": float(np.mean(fz_totals[max(ticks_done - final_n, 0):ticks_done])),
        "theta_hat_final": [float(x) for x in l1_state.theta_hat],
        "u1_final": [float(x) for x in controller.output.u1],
        "u2_final": [float(x) for x in controller.output.u2],
    }
