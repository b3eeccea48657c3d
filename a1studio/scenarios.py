"""Headless closed-loop scenarios: the same path the studio, tests and benchmarks use.

A scenario runs the controller against a robot backend as fast as it can
(through the one stepper, `loop.ClosedLoop`) and measures the result from
the simulation's ground truth over t >= `SETTLE_S` (1 s). All errors are
absolute values:

- height: the true height of the trunk above the terrain below it (a ray
  cast; on the floor terrains flat and rough, above the floor: a bump under
  the trunk is no height error) minus the desired height; roll and pitch:
  desired level;
- yaw: the true yaw minus the desired yaw of the trajectory;
- velocity: the true trunk velocity in the heading frame (x forward, y left)
  and the true yaw rate, each a mean over one gait cycle (the walk moves the
  trunk between support triangles within a cycle by design), against the
  command (zero while standing, which ignores the speed command); RMS.

With a goal (`Scenario.goal`, world frame, `--goal X,Y[,YAW]`) the command
comes from the goal-seeking law (a1studio.goal, the studio's `Go to`),
steered every `GOAL_EVERY_TICKS` from the estimated pose; the JSON adds
`goal_err_m` (the true trunk's distance from the goal at the end [m]),
`goal_yaw_err_deg` (None without a goal yaw), `goal_reached` and
`goal_reached_s` (when the law stopped), and has no velocity errors (None:
there is no one command to track).

Effort, over the whole run (also a run that fell): `torque_sq_mean_nm2`, the
mean over ticks and joints of the squared applied torque [N^2 m^2];
`torque_saturation_frac`, the fraction of ticks with a joint at the limit;
`friction_edge_frac`, the fraction of stance-foot ticks whose QP force sits
at the friction pyramid's edge (|f_x| or |f_y| >= `FRICTION_EDGE` mu f_z):
no slack left before the foot would slip on ground of the assumed friction.

A run that falls before `SETTLE_S` measured nothing: its error metrics are
None (`null` in the JSON, NaN in a CSV), never 0. A robot that stops
accepting commands (over a link: its watchdog tripped) ends the run early;
`stopped_by_robot` says why.

The simulated world (`Scenario.world`, presets/worlds/) sets the `sim.*`
parameters under the preset; `Scenario.randomize` draws a random world
around it (a1studio.sim.randomize), after the preset and before the
overrides, and the JSON reports what it drew (`random_world`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.model_facts import RobotFacts, default_facts
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.fall_watch import DEFAULT_LIMITS, FallLimits, is_fallen
from a1studio.goal import Goal, GoalDrive, GoalLaw, Pose2, steered_pose
from a1studio.loop import ClosedLoop
from a1studio.params import DEFAULT_WORLD, Value, defaults, load_preset, spec
from a1studio.robot import RobotBackend, RobotUnavailable
from a1studio.sim.model_loader import FLOOR_TERRAINS, robot_facts
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import sim_config
from a1studio.sim.randomize import randomize_scenario
from a1studio.sim.world import load_world, robot_calibration
from a1studio.sim_extras import Payload, Push, SimExtras, TruePose

if TYPE_CHECKING:
    from a1studio.record.recorder import RecordConfig, Recorder

CONTROLLERS = ("baseline", "adaptive")
FALL_HEIGHT_M = DEFAULT_LIMITS.min_height_m  # the fall rule's defaults (a1studio.fall_watch, `fall.*`)
FALL_TILT_DEG = DEFAULT_LIMITS.max_tilt_deg
SETTLE_S = 1.0
FINAL_WINDOW_S = 2.0
GROUND_RAY_EVERY_TICKS = 20  # the terrain height under the trunk changes slowly: ray-cast this often
ERROR_METRICS = (
    "z_err_rms_m",
    "z_err_max_m",
    "z_err_final_m",
    "pitch_err_max_deg",
    "roll_err_max_deg",
    "pitch_err_rms_deg",
    "roll_err_rms_deg",
    "yaw_err_max_deg",
    "vx_err_rms_mps",
    "vy_err_rms_mps",
    "wz_err_rms_radps",
)
GOAL_EVERY_TICKS = 33  # the goal-seeking law steers at ~30 Hz, as the studio's drive sources do
FRICTION_EDGE = 0.95  # a stance foot's QP force at the friction pyramid's edge: |f_x| or |f_y| >= this * mu f_z


STAND_HEIGHT_M = float(spec("command.height_m").default)


@dataclass
class Scenario:
    """One headless run: controller, gait and command, duration, load, pushes, terrain, parameters."""

    controller: str = "baseline"
    gait: str = "stand"
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    wz_radps: float = 0.0
    height_m: float = STAND_HEIGHT_M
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
    model_path: str | None = None  # the A1 description simulated and driven (None: models/a1.xml)
    world: str = DEFAULT_WORLD  # world name (presets/worlds/) or file: the sim.* values under the preset
    randomize: int | None = None  # seed of a random world around `world` (a1studio.sim.randomize)
    goal: Goal | None = None  # walk there with the goal-seeking law (a1studio.goal), world frame

    def validate(self) -> None:
        """Raise ValueError naming the flag of the first bad field."""
        if self.controller not in CONTROLLERS:
            raise ValueError(f"--controller: expected one of {', '.join(CONTROLLERS)}, got {self.controller!r}")
        if not (0.0 < self.duration_s <= 600.0):
            raise ValueError(f"--duration: expected 0 < seconds <= 600, got {self.duration_s}")
        payload = spec("payload.mass_kg")
        if not (payload.lo <= self.payload_kg <= payload.hi):
            raise ValueError(f"--payload: expected {payload.lo:g} to {payload.hi:g} kg, got {self.payload_kg}")
        if self.payload_at_s < 0:
            raise ValueError(f"--payload-at: expected seconds >= 0, got {self.payload_at_s}")
        if self.goal is not None and (self.vx_mps or self.vy_mps or self.wz_radps):
            raise ValueError("--goal: the goal-seeking law sets the speed command; leave out --vx, --vy and --wz")

    def to_dict(self) -> dict:
        """The scenario as JSON-ready values (a recording's header keeps it)."""
        fields = dataclasses.asdict(self)
        fields["payload_offset_m"] = list(self.payload_offset_m)
        fields["goal"] = None if self.goal is None else self.goal.to_list()
        return fields

    @classmethod
    def from_dict(cls, fields: dict) -> Scenario:
        """The scenario of `to_dict` (ValueError naming a field it does not know)."""
        unknown = sorted(set(fields) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise ValueError(f"scenario: unknown field {unknown[0]!r}")
        values = dict(fields)
        values["pushes"] = [
            Push(tuple(p["force_n"]), p["start_s"], p["duration_s"], p.get("point", "center"), p.get("wave_hz", 0.0))
            for p in fields.get("pushes", [])
        ]
        values["payload_offset_m"] = tuple(fields.get("payload_offset_m", (0.0, 0.0, 0.0)))
        values["goal"] = None if fields.get("goal") is None else Goal.from_list(fields["goal"])
        return cls(**values)


@dataclass
class Trace:
    """Time series of a run, sampled every `every` ticks (for plots and reports)."""

    every: int = 10
    rows: list[list[float]] = field(default_factory=list)
    columns: tuple[str, ...] = (
        "t",
        "z_err",
        "pitch_err_deg",
        "roll_err_deg",
        "fz_total",
        "theta_z",
        "theta_roll",
        "theta_pitch",
        "u2_z",
        "u2_roll",
        "u2_pitch",
    )

    def array(self) -> np.ndarray:
        """The rows as an (n, columns) array."""
        return np.array(self.rows) if self.rows else np.zeros((0, len(self.columns)))


def parameter_values(scenario: Scenario, facts: RobotFacts | None = None) -> dict[str, Value]:
    """Registry defaults, the world and the robot's calibration in it (`robot_calibration`), the robot's
    nominal model (`facts`, default models/a1.xml), the preset, the overrides."""
    facts = facts or default_facts()
    world = load_world(scenario.world)
    values = (
        defaults()
        | world
        | robot_calibration(world, facts.mass_kg)
        | facts.nominal_values()
        | load_preset(scenario.preset)
        | dict(scenario.overrides)
    )
    values["l1.adaptive"] = scenario.controller == "adaptive" and scenario.adaptive_at_s is None
    return values


def warm_up() -> None:
    """Run a few ticks of every controller path so numba compiles (or loads) them now."""
    for controller, gait in (("adaptive", "walk"), ("baseline", "trot")):
        run_scenario(Scenario(controller=controller, gait=gait, duration_s=0.05))


def _wrap_rad(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class _Errors:
    """Tracking errors against ground truth, collected per tick after the settle time.

    Velocities are means over one gait cycle (`window_ticks`): the walk moves the trunk
    between support triangles within a cycle by design, which is no tracking error.
    """

    def __init__(self, window_ticks: int) -> None:
        self.window_ticks = max(int(window_ticks), 1)
        self.z_m: list[float] = []
        self.pitch_deg: list[float] = []
        self.roll_deg: list[float] = []
        self.yaw_deg: list[float] = []
        self.xy_m: list[tuple[float, float]] = []
        self.yaw_rad: list[float] = []  # unwrapped

    def add(self, z_error_m: float, rpy: np.ndarray, desired_yaw_rad: float, pose: TruePose) -> None:
        self.z_m.append(abs(z_error_m))
        self.pitch_deg.append(abs(math.degrees(rpy[1])))
        self.roll_deg.append(abs(math.degrees(rpy[0])))
        self.yaw_deg.append(abs(math.degrees(_wrap_rad(rpy[2] - desired_yaw_rad))))
        self.xy_m.append((float(pose.pos_m[0]), float(pose.pos_m[1])))
        previous = self.yaw_rad[-1] if self.yaw_rad else float(rpy[2])
        self.yaw_rad.append(previous + _wrap_rad(float(rpy[2]) - previous))

    def _velocity_rms(self, dt_s: float, command: tuple[float, float, float]) -> np.ndarray:
        """RMS of (vx, vy, wz) mean over a window minus the command [m/s, m/s, rad/s]."""
        n = min(self.window_ticks, len(self.xy_m) - 1)
        if n < 1:
            return np.zeros(3)
        xy, yaw = np.array(self.xy_m), np.array(self.yaw_rad)
        window_s = n * dt_s
        delta = (xy[n:] - xy[:-n]) / window_s
        heading = 0.5 * (yaw[n:] + yaw[:-n])
        c, s = np.cos(heading), np.sin(heading)
        forward, left = c * delta[:, 0] + s * delta[:, 1], -s * delta[:, 0] + c * delta[:, 1]
        wz = (yaw[n:] - yaw[:-n]) / window_s
        errors = np.stack([forward - command[0], left - command[1], wz - command[2]])
        return np.sqrt(np.mean(errors**2, axis=1))

    def metrics(self, final_n: int, dt_s: float, command: tuple[float, float, float]) -> dict[str, float | None]:
        """The error metrics; all None when nothing was measured (a fall before the settle time)."""
        if not self.z_m:
            return dict.fromkeys(ERROR_METRICS)
        z = np.array(self.z_m)
        velocity_rms = self._velocity_rms(dt_s, command)
        return {
            "z_err_rms_m": float(np.sqrt(np.mean(z**2))),
            "z_err_max_m": float(np.max(z)),
            "z_err_final_m": float(np.mean(z[-final_n:])),
            "pitch_err_max_deg": float(max(self.pitch_deg)),
            "roll_err_max_deg": float(max(self.roll_deg)),
            "pitch_err_rms_deg": float(np.sqrt(np.mean(np.square(self.pitch_deg)))),
            "roll_err_rms_deg": float(np.sqrt(np.mean(np.square(self.roll_deg)))),
            "yaw_err_max_deg": float(max(self.yaw_deg)),
            "vx_err_rms_mps": float(velocity_rms[0]),
            "vy_err_rms_mps": float(velocity_rms[1]),
            "wz_err_rms_radps": float(velocity_rms[2]),
        }


def run_scenario(
    scenario: Scenario,
    progress: Callable[[float], None] | None = None,
    trace: Trace | None = None,
    robot: RobotBackend | None = None,
    record: RecordConfig | None = None,
) -> dict:
    """Run one scenario and return the JSON metrics (see the module docstring).

    `robot` defaults to the embedded MuJoCo simulation of `scenario.model_path`;
    any backend whose `sim_extras` are there (payload, pushes, ground truth)
    can stand in, e.g. a zenoh link to a simulated bridge (the controller then
    drives it as the robot of `scenario.model_path`). With `record`, the run
    is recorded (a1studio.record; the JSON gains `record`, the writer's summary).
    Raises ValueError for a bad scenario or a robot without them, RecordError
    when the recording cannot start.
    """
    scenario.validate()
    recorded_scenario = scenario.to_dict()
    random_world = None
    if scenario.randomize is not None:  # the drawn values go under the scenario's own overrides
        scenario, random_world = randomize_scenario(scenario, parameter_values(scenario))
    if robot is None:
        simulated = MujocoRobot(
            sim_config(scenario.terrain, scenario.seed, parameter_values(scenario), scenario.model_path)
        )
        robot, facts = simulated, simulated.facts
    else:
        facts = robot_facts(scenario.model_path)
    sim: SimExtras | None = robot.sim_extras
    if sim is None:
        raise ValueError(f"--robot: a scenario needs a simulated robot (ground truth), this one is {robot.kind!r}")
    values = parameter_values(scenario, facts)
    dt = float(robot.dt_s)
    ticks = int(round(scenario.duration_s / dt))
    loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(values), facts), timing_ticks=ticks)
    controller = loop.controller
    command = Command(scenario.vx_mps, scenario.vy_mps, scenario.wz_radps, scenario.height_m, scenario.gait)
    moving = scenario.gait != "stand"  # standing ignores the speed command
    commanded = (scenario.vx_mps * moving, scenario.vy_mps * moving, scenario.wz_radps * moving)
    recorder = _start_recording(record, recorded_scenario, values, robot) if record is not None else None
    loop.recorder = recorder
    for push in scenario.pushes:
        sim.add_push(push)
        if recorder is not None:
            recorder.input(0, "push", push_fields(push))
            recorder.event("/events/push", 0, push_event(push))
    payload_on = False

    start_pose = sim.true_pose()
    start_rot = quat_to_rot(start_pose.quat_wxyz)
    start_yaw = float(rpy_from_rot(start_rot)[2])
    heading_x, heading_y = start_rot[:, 0].copy(), start_rot[:, 1].copy()
    heading_x[2] = heading_y[2] = 0.0
    heading_x /= np.linalg.norm(heading_x)
    heading_y /= np.linalg.norm(heading_y)

    cycle_s = controller.config.trot_period_s if scenario.gait == "trot" else controller.config.walk_period_s
    errors = _Errors(int(round(cycle_s / dt)))
    fz_totals = np.zeros(ticks)
    torque_sq_sum, stance_ticks, edge_ticks = 0.0, 0, 0
    mu = controller.config.qp.mu
    fall_limits = FallLimits.from_values(values)
    fell, ground_z, ticks_done, stopped = False, 0.0, 0, None
    tilt_after_switch_deg = None if scenario.adaptive_at_s is None else np.zeros(2)  # |roll|, |pitch| max
    goal_drive = GoalDrive(GoalLaw.from_values(values)) if scenario.goal is not None else None
    goal_reached_s = None
    wall_start = time.perf_counter()
    try:
        for k in range(ticks):
            t = k * dt
            if not payload_on and scenario.payload_kg > 0 and t >= scenario.payload_at_s:
                x, y, z = scenario.payload_offset_m
                payload = Payload(scenario.payload_kg, (float(x), float(y), float(z)))
                sim.set_payload(payload)
                payload_on = True
                if recorder is not None:
                    recorder.input(k, "payload", payload_fields(payload))
                    recorder.event("/events/payload", k, payload_event(payload))
            if scenario.adaptive_at_s is not None and t >= scenario.adaptive_at_s and not controller.adaptive:
                controller.set_adaptive(True)
                if recorder is not None:
                    recorder.input(k, "adaptive", {"on": True})
                    recorder.event("/events/adaptive", k, {"adaptive": True})
            if goal_drive is not None and goal_drive.active and k % GOAL_EVERY_TICKS == 0:
                command = _steer(goal_drive, loop, command)
                goal_reached_s = t if not goal_drive.active else None
            try:
                loop.step(command)
            except RobotUnavailable as err:  # e.g. a bridge's watchdog stopped a starved controller
                stopped = str(err)
                break
            ticks_done = k + 1
            if goal_drive is not None and k == 0 and scenario.goal is not None:  # the estimate starts at tick 0
                shown = sim.true_pose()
                estimate = Pose2.of(controller.estimator.pos_m, loop.state.quat_wxyz)
                goal_drive.set(scenario.goal, Pose2.of(shown.pos_m, shown.quat_wxyz), estimate)
            out = controller.output
            fz_totals[k] = out.forces_n[2::3].sum()
            torque_sq_sum += float(np.mean(np.square(loop.state.tau_est_nm)))
            forces = out.forces_n.reshape(4, 3)[out.contact]
            stance_ticks += len(forces)
            edge_ticks += int(
                np.count_nonzero(
                    np.maximum(np.abs(forces[:, 0]), np.abs(forces[:, 1])) >= FRICTION_EDGE * mu * forces[:, 2]
                )
            )

            pose = sim.true_pose()
            rpy = rpy_from_rot(quat_to_rot(pose.quat_wxyz))
            if k % GROUND_RAY_EVERY_TICKS == 0:
                ground_z = sim.ground_height_m(pose.pos_m) if scenario.terrain not in FLOOR_TERRAINS else 0.0
            if is_fallen(float(pose.pos_m[2] - ground_z), rpy, fall_limits):
                fell = True
                break
            z_error = pose.pos_m[2] - ground_z - out.desired_height_m
            if t + dt >= SETTLE_S:
                errors.add(z_error, rpy, out.desired_yaw_rad, pose)
            if tilt_after_switch_deg is not None and controller.adaptive:
                np.maximum(tilt_after_switch_deg, np.degrees(np.abs(rpy[:2])), out=tilt_after_switch_deg)
            if trace is not None and k % trace.every == 0:
                l1 = controller.l1.state
                trace.rows.append(
                    [
                        t,
                        z_error,
                        np.degrees(rpy[1]),
                        np.degrees(rpy[0]),
                        float(out.forces_n[2::3].sum()),
                        l1.theta_hat[2],
                        l1.theta_hat[3],
                        l1.theta_hat[4],
                        out.u2[2],
                        out.u2[3],
                        out.u2[4],
                    ]
                )
            if progress is not None and k % 500 == 0:
                progress(t / scenario.duration_s)
    except BaseException:
        if recorder is not None:
            recorder.close({"error": "the run ended with an exception"})
        raise
    wall_s = time.perf_counter() - wall_start
    if progress is not None:
        progress(1.0)

    end_pose = sim.true_pose()
    displacement = end_pose.pos_m - start_pose.pos_m
    end_yaw = float(rpy_from_rot(quat_to_rot(end_pose.quat_wxyz))[2])
    final_n = max(1, int(FINAL_WINDOW_S / dt))
    l1_state = controller.l1.state
    result = {
        "controller": scenario.controller,
        "gait": scenario.gait,
        "terrain": scenario.terrain,
        "model": scenario.model_path or "models/a1.xml",
        "world": scenario.world,
        "random_world": random_world.summary() if random_world else None,
        "payload_kg": scenario.payload_kg,
        "duration_s": scenario.duration_s,
        "simulated_s": round(ticks_done * dt, 4),
        "fell": fell,
        "stopped_by_robot": stopped,  # why the robot ended the run early (over a link), None if it did not
        **errors.metrics(final_n, dt, commanded),
        # With --adaptive-at: the largest tilt [deg] from the switch on (None without a switch).
        "roll_err_max_after_switch_deg": None if tilt_after_switch_deg is None else float(tilt_after_switch_deg[0]),
        "pitch_err_max_after_switch_deg": None if tilt_after_switch_deg is None else float(tilt_after_switch_deg[1]),
        "forward_m": float(displacement @ heading_x),
        "lateral_m": float(displacement @ heading_y),
        "yaw_change_deg": float(np.degrees(_wrap_rad(end_yaw - start_yaw))),
        "torque_saturation_frac": loop.counters.saturation_ticks / max(ticks_done, 1),
        "torque_sq_mean_nm2": torque_sq_sum / max(ticks_done, 1),
        "friction_edge_frac": edge_ticks / max(stance_ticks, 1),
        "tick_us_p50": loop.controller_s.percentile_us(50),
        "tick_us_p99": loop.controller_s.percentile_us(99),
        "real_time_factor": ticks_done * dt / wall_s if wall_s > 0 else 0.0,
        "fz_total_final_n": float(np.mean(fz_totals[max(ticks_done - final_n, 0) : ticks_done])),
        "theta_hat_final": [float(x) for x in l1_state.theta_hat],
        "u1_final": [float(x) for x in controller.output.u1],
        "u2_final": [float(x) for x in controller.output.u2],
        **_goal_metrics(scenario.goal, goal_drive, end_pose, goal_reached_s),
    }
    if scenario.goal is not None:  # the command followed the law: there is no one command to track
        result |= dict.fromkeys(("vx_err_rms_mps", "vy_err_rms_mps", "wz_err_rms_radps"))
    if recorder is not None:
        result["record"] = recorder.close(dict(result))
    return result


def _steer(drive: GoalDrive, loop: ClosedLoop, command: Command) -> Command:
    """The command of the goal-seeking law's next step (the height stays the scenario's)."""
    step = drive.step(steered_pose(loop.controller, loop.state.quat_wxyz), command.gait)
    assert step is not None  # the drive is active
    return Command(step.vx_mps, step.vy_mps, step.wz_radps, command.height_m, step.gait)


def _goal_metrics(goal: Goal | None, drive: GoalDrive | None, pose: TruePose, reached_s: float | None) -> dict:
    """How far from the goal the true trunk ended [m] (and from its yaw [deg]), whether the law reached it."""
    if goal is None or drive is None:
        return {}
    yaw = float(rpy_from_rot(quat_to_rot(pose.quat_wxyz))[2])
    return {
        "goal": goal.to_list(),
        "goal_err_m": float(math.hypot(goal.x_m - pose.pos_m[0], goal.y_m - pose.pos_m[1])),
        "goal_yaw_err_deg": None if goal.yaw_rad is None else abs(math.degrees(_wrap_rad(goal.yaw_rad - yaw))),
        "goal_reached": reached_s is not None,
        "goal_reached_s": reached_s,
    }


def _start_recording(
    record: RecordConfig, scenario_fields: dict, values: dict[str, Value], robot: RobotBackend
) -> Recorder:
    """The recorder of a scenario run (its header holds the scenario as asked, before any randomisation)."""
    from a1studio.record.header import model_attachments, run_header
    from a1studio.record.recorder import Recorder

    sim_config = robot.config if isinstance(robot, MujocoRobot) else None
    header = run_header(
        "scenario",
        robot.dt_s,
        robot.kind,
        values,
        sim=sim_config,
        embedded=isinstance(robot, MujocoRobot),
        record_every=record.every_ticks,
        preset=scenario_fields["preset"],
        scenario=scenario_fields,
    )
    recorder = Recorder(record, header, robot.dt_s, model_attachments(sim_config))
    recorder.command_source = "scenario"
    return recorder


def push_fields(push: Push) -> dict:
    """A push as the `push` input holds it (`sim_extras.Push` fields)."""
    return {
        "force_n": list(push.force_n),
        "start_s": push.start_s,
        "duration_s": push.duration_s,
        "point": push.point,
        "wave_hz": push.wave_hz,
    }


def push_event(push: Push) -> dict:
    """A push as `/events/push` shows it."""
    fx, fy, fz = push.force_n
    return {
        "force_x_n": fx,
        "force_y_n": fy,
        "force_z_n": fz,
        "start_s": push.start_s,
        "duration_s": push.duration_s,
        "point": push.point,
        "wave_hz": push.wave_hz,
    }


def payload_fields(payload: Payload) -> dict:
    """A payload as the `payload` input holds it."""
    return {"mass_kg": payload.mass_kg, "offset_m": list(payload.offset_m), "size_m": list(payload.size_m)}


def payload_event(payload: Payload) -> dict:
    """A payload as `/events/payload` shows it."""
    x, y, z = payload.offset_m
    return {"mass_kg": payload.mass_kg, "offset_x_m": x, "offset_y_m": y, "offset_z_m": z}
