"""The studio session: one robot, one parameter store, one controller, one control loop.

There is one `Session` per studio process. Its background thread owns the
robot backend and the controller: it runs the control law at the backend's
tick (1 kHz of simulated time), paced to real time times `speed` (1/4x..4x),
and can pause and single-step. Everything else (UI callbacks, the scene
streamer, tests) talks to it through thread-safe entry points:

- parameter changes go into the `ParamStore`; the loop takes a snapshot at a
  tick boundary and applies all changes of one version at once;
- actions (reset, push, payload on/off, reset adaptation, ...) are posted as
  callables that the loop runs at a tick boundary; an exception in one is
  kept as a message for the page and never stops the loop;
- telemetry goes out through a preallocated ring buffer (`Telemetry`), and
  the latest pose for the scene through an immutable `Frame`.

Arming: the loop sends the controller's commands only while the session is
armed. An embedded simulation starts armed (there is nothing to protect); a
robot over a link (`LinkedRobot`, e.g. the zenoh bridge) starts disarmed and
is armed by an explicit `arm()`. `disarm()` and `estop()` take effect at
once from any thread: the link is told right away, and the loop stops sending
commands at the next tick. While disarmed the embedded simulation holds
damping (q_des = q, kp = 0, small kd), as the bridge does; a linked robot is
only polled for its state. An e-stop latches until the next `arm()`.

A failure of the robot I/O (a `LinkError`, a timeout) never ends the loop: it
is shown once in the page, and the exchange is retried every `retry_s`. When
the link says the robot no longer accepts commands (e-stopped or disarmed on
the robot side), the session disarms too and waits for a new arm.

Units: seconds, metres, newtons, radians; forces and positions in the world
frame (the simulation's, or the estimator's odometry frame on hardware).
"""

from __future__ import annotations

import collections
import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.params import ParamStore, Value, spec
from a1studio.robot import JointCommand, RobotBackend
from a1studio.sim.payload import Payload
from a1studio.sim.push import PUSH_DIRECTIONS, Push
from a1studio.sim.world import WorldConfig
from a1studio.telemetry import TELEMETRY_COLUMNS, Telemetry

log = logging.getLogger(__name__)

SPEED_MIN, SPEED_MAX = 0.25, 4.0
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)
_LIVE_GROUPS = ("command", "payload", "push", "sim")  # read every change; never reconfigure the controller

@dataclass(frozen=True)
class Frame:
    """What the scene draws, copied by the loop: the pose of the robot (MuJoCo
    qpos layout: trunk position [m], quaternion wxyz, 12 joint angles [rad]),
    foot forces (12, world, ground on foot) [N] with contact flags, the
    desired trunk position [m] and yaw [rad], the active push force [N] and
    its point name, the payload on the robot, and the footholds (4, 3) [m]: where
    each stance foot is pinned or each swing foot will land."""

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


@dataclass(frozen=True)
class SessionConfig:
    """Loop settings. `paced=False` runs as fast as possible (benchmarks)."""

    speed: float = 1.0
    paced: bool = True
    telemetry_s: float = 12.0
    telemetry_every_ticks: int = 5
    frame_every_ticks: int = 5
    max_lag_s: float = 0.05  # further behind real time than this: count an overrun, drop the lag
    link_poll_s: float = 0.02  # disarmed over a link: read the latest state this often
    retry_s: float = 0.2  # after a failed exchange, wait this long before the next one


@runtime_checkable
class LinkedRobot(Protocol):
    """A robot behind a link with its own safety gate (the zenoh bridge): it must be
    armed to accept commands, and reports the link's health."""

    def arm(self) -> object: ...
    def disarm(self) -> object: ...
    def estop(self, source: str = "ui") -> None: ...
    def link_status(self) -> dict: ...


@dataclass(frozen=True)
class Arming:
    """Whether the loop sends the controller's commands, and why not."""

    armed: bool
    estopped: bool
    reason: str  # why the session is disarmed ("" when armed)


def robot_capabilities(kind: str, embedded: bool) -> frozenset[str]:
    """What the page may offer for a robot: "sim" (payload, pushes, reset of the
    physics) for a simulated robot, wherever it runs; "embedded" (speed, pause,
    single step) when the simulation runs inside this process."""
    return frozenset({"sim"} if kind == "sim" else set()) | frozenset({"embedded"} if embedded else set())


@dataclass(frozen=True)
class Message:
    wall_time_s: float
    level: str  # "info", "warning" or "error"
    text: str


class MessageLog:
    """The last few messages for the page (thread-safe)."""

    def __init__(self, keep: int = 30):
        self._messages: collections.deque[Message] = collections.deque(maxlen=keep)
        self._lock = threading.Lock()
        self.count = 0

    def add(self, level: str, text: str) -> None:
        getattr(log, "error" if level == "error" else "warning" if level == "warning" else "info")(text)
        with self._lock:
            self._messages.append(Message(time.time(), level, text))
            self.count += 1

    def latest(self, n: int = 5) -> list[Message]:
        with self._lock:
            return list(self._messages)[-n:]


@dataclass
class _Pacer:
    """Maps wall time to the simulated time the loop should have reached."""

    speed: float
    wall_anchor_s: float = 0.0
    sim_anchor_s: float = 0.0

    def rebase(self, sim_time_s: float) -> None:
        self.wall_anchor_s = time.perf_counter()
        self.sim_anchor_s = sim_time_s

    def due_s(self) -> float:
        return self.sim_anchor_s + self.speed * (time.perf_counter() - self.wall_anchor_s)


@dataclass
class _LoopCounters:
    overruns: int = 0
    qp_failures: int = 0
    saturation_ticks: int = 0
    tick_cost_s: np.ndarray = field(default_factory=lambda: np.zeros(2000))
    rtf_samples: collections.deque = field(default_factory=lambda: collections.deque(maxlen=12))


class Session:
    """Owns the robot, the parameters and the controller; runs the control loop."""

    def __init__(self, robot: RobotBackend, params: ParamStore, config: SessionConfig = SessionConfig()):
        if not SPEED_MIN <= config.speed <= SPEED_MAX:
            raise ValueError(f"speed {config.speed:g} is outside [{SPEED_MIN:g}, {SPEED_MAX:g}]")
        self.robot = robot
        self.params = params
        self.config = config
        self.dt_s = float(robot.dt_s)
        self.messages = MessageLog()
        self.telemetry = Telemetry(int(config.telemetry_s / (self.dt_s * config.telemetry_every_ticks)) + 1)
        self.push_log: collections.deque[Push] = collections.deque(maxlen=20)
        self.clients = 0
        self.tick = 0
        self.payload_on = True
        self._payload_sent: Payload | None = None  # what the robot carries; None: unknown (send ours)
        self._link = robot if isinstance(robot, LinkedRobot) else None
        self._arming_lock = threading.Lock()
        self._arming = Arming(armed=self._link is None, estopped=False,
                              reason="" if self._link is None else "not armed yet: click Arm")
        self._arming_epoch = 0  # counts stops, so an arm that raced a stop is undone
        self.link_error = ""  # the last robot I/O failure, "" once exchanges work again
        self.link_failures = 0
        values = params.snapshot()
        self.controller = Controller(ControllerConfig.from_values(values))
        self.command = _command_from(values)
        self._applied_values = values
        self._seen_version = params.version
        self._param_lock = threading.Lock()
        self._param_set_tick = 0
        self.param_apply_ticks = 0  # control ticks from the latest parameter change to its application
        self._state = robot.read_state()
        self._actions: queue.SimpleQueue[tuple[str, Callable[[], None]]] = queue.SimpleQueue()
        self._pacer = _Pacer(config.speed)
        self._paused = threading.Event()
        self._steps_requested = 0
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._counters = _LoopCounters()
        self._row = np.zeros(len(TELEMETRY_COLUMNS))
        self._sync_payload()
        self._sync_world()
        self.frame = self._make_frame()

    # -- lifecycle ---------------------------------------------------------------
    def start(self) -> "Session":
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="a1studio-control-loop", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None

    def __enter__(self) -> "Session":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def has_sim_extras(self) -> bool:
        return self.robot.kind == "sim" and hasattr(self.robot, "set_payload") and hasattr(self.robot, "add_push")

    @property
    def capabilities(self) -> frozenset[str]:
        """See `robot_capabilities`."""
        return robot_capabilities(self.robot.kind if self.has_sim_extras else "real", self._link is None)

    @property
    def arming(self) -> Arming:
        return self._arming

    def link_status(self) -> dict | None:
        """The link's health (see `LinkedRobot`), or None for an embedded robot."""
        return self._link.link_status() if self._link is not None else None

    # -- arming (any thread; stops act at once) ---------------------------------------
    def arm(self) -> None:
        """Let the loop drive the robot (clears a latched e-stop). Over a link the robot
        is armed first (raises LinkError when it does not answer); the controller
        starts afresh from the current state at the next tick boundary."""
        with self._arming_lock:
            if self._arming.armed:
                self.messages.add("info", "already armed")
                return
            epoch = self._arming_epoch
        if self._link is not None:
            self._link.arm()

        def apply() -> None:
            with self._arming_lock:
                raced = self._arming_epoch != epoch
                if not raced:
                    self._arming = Arming(armed=True, estopped=False, reason="")
                estopped = self._arming.estopped
            if raced:  # a stop came in while the robot was being armed: the stop wins
                if self._link is not None:
                    self._link.estop("ui") if estopped else self._link.disarm()
                raise RuntimeError("arming cancelled: a stop came in at the same time")
            self.controller.reset()
            self._pacer.rebase(self._state.time_s)
            self.messages.add("info", "armed: the controller drives the robot")
        self.post("arm", apply)

    def disarm(self, reason: str = "disarmed") -> None:
        """Stop driving the robot now: it holds damping. Over a link the robot is
        told at once (raises LinkError if it does not answer; its watchdog then
        damps it anyway, since no command follows)."""
        self._stop_driving(reason, estop=False)
        if self._link is not None:
            self._link.disarm()

    def estop(self, reason: str = "E-STOP pressed") -> None:
        """Latch an emergency stop: damping until the next `arm()`."""
        self._stop_driving(reason, estop=True)
        if self._link is not None:
            self._link.estop("ui")

    def _stop_driving(self, reason: str, estop: bool) -> None:
        with self._arming_lock:
            self._arming_epoch += 1
            estopped = estop or self._arming.estopped
            self._arming = Arming(armed=False, estopped=estopped, reason=reason)
        self.messages.add("warning", f"{'E-STOP latched' if estop else 'disarmed'}: {reason} "
                                     f"(the robot holds damping until armed)")

    # -- entry points for UI threads ----------------------------------------------
    def set_param(self, name: str, value: object) -> tuple[Value, bool]:
        """Change one parameter (applied at the next tick boundary). Numbers out of
        range are clamped; the result says so. Raises ParamError for bad values."""
        with self._param_lock:
            set_tick = self.tick
            accepted, clamped = self.params.set(name, value)
            self._param_set_tick = set_tick
        if clamped:
            s = spec(name)
            self.messages.add("warning", f"{s.label or s.name}: {value} is outside {s.range_text()}; "
                                         f"set to {accepted:g}")
        return accepted, clamped

    def update_params(self, values: dict[str, Value]) -> None:
        """Change several validated parameters in one step (e.g. a preset)."""
        with self._param_lock:
            set_tick = self.tick
            self.params.update(values)
            self._param_set_tick = set_tick

    def post(self, label: str, action: Callable[[], None]) -> None:
        """Run `action` in the loop thread at the next tick boundary."""
        self._actions.put((label, action))
        self._wake.set()

    def set_speed(self, speed: float) -> None:
        if not SPEED_MIN <= speed <= SPEED_MAX:
            raise ValueError(f"speed {speed:g} is outside [{SPEED_MIN:g}, {SPEED_MAX:g}]")

        def apply() -> None:
            self._pacer.speed = float(speed)
            self._pacer.rebase(self._state.time_s)
        self.post("speed", apply)

    def pause(self, paused: bool) -> None:
        if paused:
            self._paused.set()
        else:
            self._paused.clear()
        self._wake.set()

    @property
    def paused(self) -> bool:
        return self._paused.is_set()

    def step(self, ticks: int = 1) -> None:
        """While paused, advance `ticks` control ticks."""
        self.post("step", lambda: self._request_steps(ticks))

    def reset(self) -> None:
        self.post("reset", self._reset)

    def reset_adaptation(self) -> None:
        self.post("reset adaptation", self.controller.reset_adaptation)

    def set_payload_on(self, on: bool) -> None:
        def apply() -> None:
            self.payload_on = bool(on)
            self._sync_payload()
        self.post("payload on/off", apply)

    def push(self, direction: str | None = None, force_n: float | None = None, duration_s: float | None = None,
             point: str | None = None) -> None:
        """Push the trunk now; arguments left out come from the `push.*` parameters."""
        values = self.params.snapshot()
        direction = direction or str(values["push.direction"])
        point = point or str(values["push.point"])
        force = float(spec("push.force_n").check(values["push.force_n"] if force_n is None else force_n))
        duration = float(spec("push.duration_s").check(values["push.duration_s"] if duration_s is None else duration_s))
        spec("push.direction").check(direction)
        spec("push.point").check(point)
        vector = tuple(force * c for c in PUSH_DIRECTIONS[direction])

        def apply() -> None:
            self._require_sim("push")
            push = Push(vector, self._state.time_s, duration, point)
            self.robot.add_push(push)  # type: ignore[attr-defined]
            self.push_log.append(push)
        self.post("push", apply)

    def stand_up(self) -> None:
        self.set_param("command.height_m", spec("command.height_m").default)

    def sit_down(self) -> None:
        self.update_params({"command.gait": "stand", "command.vx_mps": 0.0, "command.vy_mps": 0.0,
                            "command.wz_radps": 0.0, "command.height_m": spec("command.height_m").lo})

    def stats(self) -> SessionStats:
        c = self._counters
        kept = c.tick_cost_s[: min(self.tick, len(c.tick_cost_s))]
        p50, p99 = (np.percentile(kept, [50, 99]) * 1e3) if kept.size else (0.0, 0.0)
        samples = list(c.rtf_samples)
        rtf = 0.0
        if len(samples) >= 2 and samples[-1][0] > samples[0][0]:
            rtf = (samples[-1][1] - samples[0][1]) / (samples[-1][0] - samples[0][0])
        out = self.controller.output
        return SessionStats(
            sim_time_s=self._state.time_s, tick=self.tick, real_time_factor=max(rtf, 0.0),
            tick_ms_p50=float(p50), tick_ms_p99=float(p99), overruns=c.overruns, qp_status=out.qp_status,
            qp_failures=c.qp_failures, saturation_ticks=c.saturation_ticks,
            controller="adaptive (L1)" if self.controller.adaptive else "baseline", clients=self.clients,
            paused=self.paused, speed=self._pacer.speed, robot_kind=self.robot.kind,
            payload_kg=self.frame.payload.mass_kg, payload_on=self.payload_on,
            param_apply_ticks=self.param_apply_ticks,
        )

    # -- the loop -------------------------------------------------------------------
    def _run(self) -> None:
        self._pacer.rebase(self._state.time_s)
        while not self._stop.is_set():
            self._apply_pending()
            if self._link is not None and not self._arming.armed:
                self._poll_link()
                self._idle(self.config.link_poll_s)
                continue
            if self.paused:
                if self._steps_requested > 0:
                    self._steps_requested -= 1
                    self._tick()
                else:
                    self._wake.wait(0.05)
                    self._wake.clear()
                    self._pacer.rebase(self._state.time_s)
                continue
            if self.config.paced:
                ahead_s = self._state.time_s - self._pacer.due_s()
                if ahead_s > 0:
                    self._wake.wait(min(ahead_s / self._pacer.speed, 0.005))
                    self._wake.clear()
                    continue
                if -ahead_s > self.config.max_lag_s:
                    self._counters.overruns += 1
                    self._pacer.rebase(self._state.time_s)
            self._guarded_tick()

    def _idle(self, wait_s: float) -> None:
        """Wait (woken early by a posted action or a stop), then resume pacing from now."""
        self._wake.wait(wait_s)
        self._wake.clear()
        self._pacer.rebase(self._state.time_s)

    def _guarded_tick(self) -> None:
        try:
            self._tick()
        except Exception as err:  # the robot I/O failed: shown, retried, never fatal
            self._robot_failed(err)
            self._idle(self.config.retry_s)
            return
        if self.link_error:
            self.link_error = ""
            self.messages.add("info", "robot link: exchanges work again")

    def _poll_link(self) -> None:
        """Disarmed over a link: send nothing, keep the latest state (and the scene) fresh."""
        try:
            self._state = self.robot.read_state()
        except Exception as err:
            self._robot_failed(err)
            return
        self.controller.estimator.update(self._state, np.ones(4, bool), self.dt_s)  # re-initialised on arm
        self.frame = self._make_frame()

    def _robot_failed(self, err: Exception) -> None:
        if self._link is not None and not self._arming.armed:
            log.info("exchange ended by the disarm: %s", err)  # the robot refused the last command, as asked
            return
        text = f"robot link: {err}"
        self.link_failures += 1
        if text != self.link_error:
            log.warning("%s", text, exc_info=err)
            self.messages.add("error", text)
        self.link_error = text
        status = self.link_status()
        if status is not None and (status.get("estopped") or status.get("armed") is False):
            self._stop_driving(f"the robot stopped accepting commands (mode {status.get('mode')}, e-stopped "
                               f"{status.get('estopped')})", estop=bool(status.get("estopped")))

    def _tick(self) -> None:
        t0 = time.perf_counter()
        armed = self._arming.armed
        if armed:
            joint_command = self.controller.step(self._state, self.command, self.dt_s)
        else:  # embedded and disarmed (a linked robot is polled instead): hold damping, like the bridge
            joint_command = JointCommand.damping(self._state.q_rad)
        self._state = self.robot.exchange(joint_command)
        c = self._counters
        c.tick_cost_s[self.tick % len(c.tick_cost_s)] = time.perf_counter() - t0
        self.tick += 1
        out = self.controller.output
        c.qp_failures += armed and not out.qp_solved
        c.saturation_ticks += armed and out.saturated_joints > 0
        if armed and self.tick % self.config.telemetry_every_ticks == 0:
            self._record()
        if self.tick % self.config.frame_every_ticks == 0:
            self.frame = self._make_frame()
        if self.tick % 100 == 0:
            c.rtf_samples.append((time.perf_counter(), self._state.time_s))

    def _apply_pending(self) -> None:
        while True:
            try:
                label, action = self._actions.get_nowait()
            except queue.Empty:
                break
            try:
                action()
            except Exception as err:  # reported, never fatal to the loop
                log.exception("action %s failed", label)
                self.messages.add("error", f"{label} failed: {err}")
        with self._param_lock:
            version, values = self.params.snapshot_if_changed(self._seen_version)
            set_tick = self._param_set_tick
        if values is None:
            return
        self._seen_version = version
        self.param_apply_ticks = self.tick - set_tick
        try:
            self._apply_values(values)
        except Exception as err:
            log.exception("parameter change failed")
            self.messages.add("error", f"parameter change failed: {err}")

    def _apply_values(self, values: dict[str, Value]) -> None:
        changed = {k for k, v in values.items() if self._applied_values.get(k) != v}
        self._applied_values = values
        if any(not k.startswith(_LIVE_GROUPS) for k in changed):
            self.controller.configure(ControllerConfig.from_values(values))
        self.command = _command_from(values)
        if any(k.startswith("payload.") for k in changed):
            self._sync_payload()
        if any(k.startswith("sim.") for k in changed):
            self._sync_world()

    def _sync_world(self) -> None:
        """The `sim.*` values into an embedded simulation (a bridge's world is its own)."""
        if hasattr(self.robot, "set_world"):
            self.robot.set_world(WorldConfig.from_values(self._applied_values))  # type: ignore[attr-defined]

    def _sync_payload(self) -> None:
        if not self.has_sim_extras:
            return
        v = self._applied_values
        wanted = Payload(float(v["payload.mass_kg"]) if self.payload_on else 0.0,
                         (float(v["payload.offset_x_m"]), float(v["payload.offset_y_m"]),
                          float(v["payload.offset_z_m"])))
        if wanted != self._payload_sent:
            self.robot.set_payload(wanted)  # type: ignore[attr-defined]
            self._payload_sent = wanted

    def _request_steps(self, ticks: int) -> None:
        self._steps_requested += max(int(ticks), 0)

    def _require_sim(self, what: str) -> None:
        if not self.has_sim_extras:
            raise RuntimeError(f"{what} needs a simulated robot (this one is {self.robot.kind!r})")

    def _reset(self) -> None:
        self._require_sim("reset")
        self._state = self.robot.reset()  # type: ignore[attr-defined]
        self.controller.reset()
        self.push_log.clear()  # the sim clock starts again at zero
        self._payload_sent = None  # a sim bridge drops the payload on reset: put ours back
        self._sync_payload()
        self.telemetry.clear()
        self._counters.rtf_samples.clear()
        self._pacer.rebase(self._state.time_s)
        self.frame = self._make_frame()

    # -- outputs -----------------------------------------------------------------------
    def _trunk_qpos(self) -> np.ndarray:
        if hasattr(self.robot, "data"):
            return np.array(self.robot.data.qpos[:19])  # type: ignore[attr-defined]
        est = self.controller.estimator
        return np.concatenate([est.pos_m, self._state.quat_wxyz, self._state.q_rad])

    def _make_frame(self) -> Frame:
        out = self.controller.output
        pushes = list(self.push_log)
        push_force = sum((p.force_at(self._state.time_s) for p in pushes), np.zeros(3))
        push_point = pushes[-1].point if pushes else "center"
        payload = self._payload_sent or Payload()
        return Frame(self._state.time_s, self.tick, self._trunk_qpos(), np.array(out.forces_n),
                     np.array(out.contact), np.array(out.desired_pos_m), float(out.desired_yaw_rad),
                     push_force, push_point, payload, np.array(out.footholds_m))

    def _record(self) -> None:
        out, l1 = self.controller.output, self.controller.l1.state
        est = self.controller.estimator
        row = self._row
        row[0] = self._state.time_s
        row[1:13] = out.eta
        row[13:25] = l1.eta_hat
        row[25:31] = l1.theta_hat
        row[31:37] = out.u2
        roll, pitch, yaw = rpy_from_rot(quat_to_rot(self._state.quat_wxyz))
        forward_mps = np.cos(yaw) * est.vel_mps[0] + np.sin(yaw) * est.vel_mps[1]  # heading frame, like the command
        row[37:41] = (out.desired_height_m, est.pos_m[2] - est.ground_height_m(), 0.0, pitch)
        row[41:45] = out.forces_n[2::3]
        row[45:49] = (self.command.vx_mps, forward_mps, float(self.controller.adaptive), out.saturated_joints)
        self.telemetry.write(row)


def _command_from(values: dict[str, Value]) -> Command:
    return Command(float(values["command.vx_mps"]), float(values["command.vy_mps"]),
                   float(values["command.wz_radps"]), float(values["command.height_m"]), str(values["command.gait"]))
