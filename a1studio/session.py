"""The studio session: one robot, one parameter store, one controller, one control loop.

There is one `Session` per studio process: a loop and a façade. Its
background thread owns the robot backend and the controller and drives them
through the one stepper (`loop.ClosedLoop`) at the backend's tick (1 kHz of
simulated time), paced to real time times `speed` (1/4x..4x); it can pause
and single-step. Everything else (UI callbacks, the scene streamer, tests)
talks to it through thread-safe entry points:

- parameter changes go into the `ParamStore`; the loop takes a snapshot at a
  tick boundary and applies all changes of one version at once, all or
  nothing for the controller (a refused change is put back and reported);
- actions (reset, push, payload on/off, reset adaptation, ...) are posted as
  callables that the loop runs at a tick boundary; an exception in one is
  kept as a message for the page and never stops the loop;
- arming, the e-stop and the deadman are `arming.ArmingControl`'s; while
  disarmed the embedded simulation holds damping and a linked robot is only
  polled;
- fall detection (`fall_watch.FallWatch`, the `fall.*` limits): while the
  controller drives, a robot found down latches "fallen": the page says
  `robot fell`, the controller stops and the robot holds damping (kp = 0,
  no feed-forward, kd = `fall.damping_kd_nms_per_rad`; a linked robot is
  disarmed, its bridge holds damping). `recover()` clears the latch: a
  simulated robot is first reset to standing where it lies (x, y, yaw) and
  an embedded one is driven again at once; a linked robot stays disarmed
  until the operator, having put it up, arms it again (an arm taken while
  the fall is latched is refused);
- telemetry goes out through a preallocated ring buffer (`Telemetry`), the
  latest pose for the scene through an immutable `Frame`;
- every input the loop takes at a tick boundary is kept with its tick
  (`log`, a `record.session_log.SessionLog`); `start_recording` /
  `stop_recording` write the ticks, inputs and events to an MCAP file
  (a1studio.record), and `replay` re-runs recorded inputs tick by tick
  (`a1studio resim`).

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
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from a1studio.arming import ArmingControl, LinkedRobot
from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Controller
from a1studio.control.model_facts import RobotFacts
from a1studio.control.rotation import quat_to_rot, yaw_of
from a1studio.fall_watch import FallLimits, FallWatch, is_fallen
from a1studio.live_params import LiveParams, command_from
from a1studio.loop import ClosedLoop, Pacer
from a1studio.messages import MessageLog
from a1studio.params import REGISTRY, ParamStore, Value, defaults, validate
from a1studio.record.session_log import SessionLog
from a1studio.robot import RobotBackend, RobotUnavailable
from a1studio.session_views import Frame, SessionStats, make_frame, robot_capabilities, telemetry_values
from a1studio.sim_controls import SimControls, heading_to_world, push_settings
from a1studio.sim_extras import Drag, Draggable, Payload, Push
from a1studio.telemetry import Telemetry

if TYPE_CHECKING:
    from a1studio.record.recorder import RecordConfig, Recorder

log = logging.getLogger(__name__)

SPEED_MIN, SPEED_MAX = 0.25, 4.0
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)


@dataclass(frozen=True)
class SessionConfig:
    """Loop settings. `paced=False` runs as fast as possible (benchmarks)."""

    speed: float = 1.0
    paced: bool = True
    telemetry_s: float = 62.0  # the longest plot window (ui.plots.WINDOW_RANGE_S) and a little more
    telemetry_every_ticks: int = 5
    frame_every_ticks: int = 5
    max_lag_s: float = 0.05  # further behind real time than this: count an overrun, drop the lag
    link_poll_s: float = 0.02  # disarmed over a link: read the latest state this often
    retry_s: float = 0.2  # after a failed exchange, wait this long before the next one


class Session:
    """Owns the robot, the parameters and the controller; runs the control loop (see module docstring)."""

    def __init__(
        self,
        robot: RobotBackend,
        params: ParamStore,
        config: SessionConfig = SessionConfig(),
        facts: RobotFacts | None = None,
        base: Mapping[str, Value] | None = None,
    ):
        """`facts`: the robot's body as the controller sees it (default: models/a1.xml). `base`: the base setting
        over the registry's defaults (the world the session started in and the robot's calibration, no preset):
        what `load_setting` gives every saved value a preset leaves out."""
        _check_speed(config.speed)
        self.robot, self.params, self.config = robot, params, config
        self.base: dict[str, Value] = defaults() | validate(base or {})
        self.facts_given = facts is not None  # the controller's body: the given facts, or models/a1.xml
        self.sim = robot.sim_extras
        self.dt_s = float(robot.dt_s)
        self.messages = MessageLog()
        self.telemetry = Telemetry(int(config.telemetry_s / (self.dt_s * config.telemetry_every_ticks)) + 1)
        self.clients = 0
        self._link = robot if isinstance(robot, LinkedRobot) else None
        self.sim_controls = SimControls(self.sim, robot.kind, embedded=self._link is None)
        self.arming = ArmingControl(self._link, self.messages.add)
        self.link_error = ""  # the last robot I/O failure, "" once exchanges work again
        self.link_failures = 0
        self.overruns = 0
        self.live = LiveParams(params, self.messages.add)
        self.values_at_start = dict(self.live.applied)
        self.log = SessionLog()
        self.command_source = "start"  # who set the operator command last
        self._was_armed: bool | None = None
        self._link_state: str | None = None
        self.fall_watch = FallWatch(self.sim)
        self.fall_limits = FallLimits.from_values(self.live.applied)
        self.loop = ClosedLoop(robot, Controller(ControllerConfig.from_values(self.live.applied), facts))
        self.controller = self.loop.controller
        self.messages.listener = lambda m: self.log.event(
            "/events/message", self.tick, {"level": m.level, "text": m.text}
        )
        self.command = command_from(self.live.applied)
        self._actions: queue.SimpleQueue[tuple[str, Callable[[], None]]] = queue.SimpleQueue()
        self._pacer = Pacer(config.speed)
        self._paused, self._wake, self._stop = threading.Event(), threading.Event(), threading.Event()
        self._steps_requested = 0
        self._thread: threading.Thread | None = None
        self._rtf_samples: collections.deque[tuple[float, float]] = collections.deque(maxlen=12)
        self.sim_controls.sync_payload(self.live.applied)
        self.sim_controls.sync_world(self.live.applied)
        self.frame = self._make_frame()

    # -- lifecycle ---------------------------------------------------------------
    def start(self) -> Session:
        """Start the control loop thread (once)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="a1studio-control-loop", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the loop thread and wait for it."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None
        for name in list(self.log.recorders):
            self.stop_recording(name)

    def __enter__(self) -> Session:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        """Whether the loop thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    @property
    def tick(self) -> int:
        """Ticks the robot has advanced under this session."""
        return self.loop.counters.ticks

    @property
    def capabilities(self) -> frozenset[str]:
        """See `robot_capabilities`."""
        return robot_capabilities("sim" if self.sim is not None else "real", self._link is None)

    def link_status(self) -> dict | None:
        """The link's health (see `LinkedRobot`), or None for an embedded robot."""
        return self._link.link_status() if self._link is not None else None

    # -- arming (any thread; stops act at once) ---------------------------------------
    def arm(self, holder: Hashable | None = None) -> None:
        """Let the loop drive the robot (clears a latched e-stop); `holder` (a browser) holds the deadman.
        The loop arms the link at its next tick boundary and sends the first command right after; it refuses
        the arm, with a message, while a fall is latched then (`recover()` first)."""
        if self.arming.request_arm(holder):
            self._wake.set()

    def disarm(self, reason: str = "disarmed") -> None:
        """Stop driving the robot now: it holds damping (see `ArmingControl.disarm`)."""
        self.arming.disarm(reason)

    def estop(self, reason: str = "E-STOP pressed") -> None:
        """Latch an emergency stop: damping until the next `arm()`."""
        self.arming.estop(reason)

    def client_left(self, holder: Hashable) -> None:
        """A browser went away: the deadman disarms if it armed the robot."""
        self.arming.holder_left(holder)

    # -- entry points for UI threads ----------------------------------------------
    def set_param(self, name: str, value: object, source: str = "api") -> tuple[Value, bool]:
        """Change one parameter (applied at the next tick boundary); `source` says who (recorded). Numbers out of
        range are clamped; the result says so. Raises ParamError for bad values."""
        return self.live.set(name, value, self.tick, source)

    def update_params(self, values: dict[str, Value], source: str = "api") -> None:
        """Change several validated parameters in one step (e.g. a preset)."""
        self.live.update(values, self.tick, source)

    def update_params_if(self, values: dict[str, Value], expected: Mapping[str, Value], source: str) -> bool:
        """`update_params`, only while the parameters in `expected` still hold those values (checked and set in one
        step: a drive source never overwrites another input); returns whether it did."""
        return self.live.update_if(values, expected, self.tick, source)

    def load_setting(self, values: Mapping[str, Value], source: str = "preset") -> dict[str, Value]:
        """Set every saved parameter in one step (a preset): from `values` where given, else the base setting, so
        nothing set before (a fuzzed world or calibration value) outlives the load. Returns what was set."""
        setting = {s.name: values[s.name] if s.name in values else self.base[s.name] for s in REGISTRY if s.persist}
        self.update_params(setting, source)
        return setting

    @property
    def param_apply_ticks(self) -> int:
        """Control ticks from the latest parameter change to its application."""
        return self.live.apply_ticks

    @property
    def payload_on(self) -> bool:
        """Whether the payload is on the robot."""
        return self.sim_controls.payload_on

    @property
    def push_log(self) -> collections.deque[Push]:
        """The latest pushes, oldest first."""
        return self.sim_controls.push_log

    def post(self, label: str, action: Callable[[], None]) -> None:
        """Run `action` in the loop thread at the next tick boundary."""
        self._actions.put((label, action))
        self._wake.set()

    def set_speed(self, speed: float) -> None:
        """Simulated seconds per wall-clock second, 1/4 to 4 (raises ValueError outside)."""
        _check_speed(speed)

        def apply() -> None:
            self._pacer.speed = float(speed)
            self._pacer.rebase(self.loop.state.time_s)

        self.post("speed", apply)

    def pause(self, paused: bool) -> None:
        """Pause or resume the loop (while paused, `step` advances it)."""
        (self._paused.set if paused else self._paused.clear)()
        self._wake.set()

    @property
    def paused(self) -> bool:
        """Whether the loop is paused."""
        return self._paused.is_set()

    def step(self, ticks: int = 1) -> None:
        """While paused, advance `ticks` control ticks."""
        self.post("step", lambda: self._request_steps(ticks))

    def reset(self) -> None:
        """Put a simulated robot back to its start and zero the QP, saturation and overrun counters (refused, with
        a message, on a real robot)."""
        self.post("reset", self._reset)

    def recover(self) -> None:
        """After a fall: a simulated robot stands up where it lies (x, y, yaw), the latch and the counters are
        cleared; a real robot only has the latch cleared (it stays disarmed until armed again)."""
        self.post("recover", self._recover)

    @property
    def fallen(self) -> bool:
        """Whether a fall is latched (the robot holds damping until `recover()`)."""
        return self.fall_watch.fallen

    def reset_adaptation(self) -> None:
        """Forget the L1 estimates (theta_hat = 0) at the next tick."""
        self.post("reset adaptation", self._reset_adaptation)

    def set_payload_on(self, on: bool) -> None:
        """Put the payload (the `payload.*` parameters) on the robot or take it off."""
        self.post("payload on/off", lambda: self._apply_payload_on(bool(on)))

    def push(
        self,
        direction: str | None = None,
        force_n: float | None = None,
        duration_s: float | None = None,
        point: str | None = None,
    ) -> None:
        """Push the trunk now; arguments left out come from the `push.*` parameters (ParamError if bad).
        The direction is the trunk's own ("front" is where it faces at the tick the push starts)."""
        force, duration, point = push_settings(self.params.snapshot(), direction, force_n, duration_s, point)
        self.post(
            "push",
            lambda: self._apply_push(
                Push(heading_to_world(force, self.loop.state.quat_wxyz), self.loop.state.time_s, duration, point)
            ),
        )

    def drag(self, point_trunk_m: tuple[float, float, float], target_m: tuple[float, float, float]) -> None:
        """Drag to push (an embedded simulation only): from the next tick a spring pulls the trunk's point
        `point_trunk_m` (trunk frame [m]) toward `target_m` (world [m]), stiffness and force cap from the `drag.*`
        parameters; it replaces the spring held before. Refused with a message on any other robot."""
        values = self.params.snapshot()
        drag = Drag(
            (float(point_trunk_m[0]), float(point_trunk_m[1]), float(point_trunk_m[2])),
            (float(target_m[0]), float(target_m[1]), float(target_m[2])),
            float(values["drag.stiffness_n_per_m"]),
            float(values["drag.max_force_n"]),
        )
        self.post("drag", lambda: self._apply_drag(drag))

    def release_drag(self) -> None:
        """Let go of the drag-to-push spring (at the next tick)."""
        self.post("drag", lambda: self._apply_drag(None))

    # -- recording (any thread) -------------------------------------------------------------
    @property
    def recorder(self) -> Recorder | None:
        """The file recording in progress, or None."""
        return self.log.recorders.get("file")

    def start_recording(self, config: RecordConfig, name: str = "file", **header: object) -> Recorder:
        """Start a recording `name` ("file": the MCAP file, "live": the Foxglove websocket); RecordError if the
        writer cannot start. The writer process starts in the caller's thread, the loop attaches it at its next
        tick boundary. `header`: extra run-header fields (the preset). A file holds every input since the session
        started, so it re-simulates from the session's start."""
        from a1studio.record.header import model_attachments, session_header
        from a1studio.record.recorder import Recorder

        if name in self.log.recorders:
            raise RuntimeError(f"already recording ({name}): stop that recording first")
        if self.config.paced:  # a real-time loop: its writer yields the CPU, a full ring drops rows
            config = replace(config, real_time=True)
        inputs_before = self.log.inputs()
        tick = self.tick
        sim_config = session_sim_config(self.robot, self._link is None)
        recorder = Recorder(
            config,
            session_header(self, config.every_ticks, inputs_before, tick, sim_config, header),
            self.dt_s,
            model_attachments(sim_config),
            start_tick=tick,
        )
        recorder.command_source = self.command_source

        def attach() -> None:
            self.log.attach(name, recorder, len(inputs_before))
            self.loop.recorder = self.log

        self.post(f"record {name} on", attach)
        return recorder

    def stop_recording(self, name: str = "file", timeout_s: float = 5.0) -> dict | None:
        """Finish recording `name` (the loop detaches it at a tick boundary); returns the writer's summary, None
        when not recording."""
        detached = threading.Event()
        box: list[Recorder | None] = []

        def detach() -> None:
            box.append(self.log.detach(name))
            if not self.log.recorders:
                self.loop.recorder = None
            detached.set()

        if self.running:
            self.post(f"record {name} off", detach)
            if not detached.wait(timeout_s):
                detach()
                time.sleep(0.05)  # a tick in flight finishes its capture
        else:
            detach()
        recorder = box[0] if box else None
        return recorder.close() if recorder is not None else None

    def stats(self) -> SessionStats:
        """The status readout now."""
        loop, samples = self.loop, list(self._rtf_samples)
        rtf = 0.0
        if len(samples) >= 2 and samples[-1][0] > samples[0][0]:
            rtf = (samples[-1][1] - samples[0][1]) / (samples[-1][0] - samples[0][0])
        return SessionStats(
            sim_time_s=loop.state.time_s,
            tick=self.tick,
            real_time_factor=max(rtf, 0.0),
            tick_ms_p50=loop.tick_s.percentile_us(50) / 1e3,
            tick_ms_p99=loop.tick_s.percentile_us(99) / 1e3,
            overruns=self.overruns,
            qp_status=self.controller.output.qp_status,
            qp_failures=loop.counters.qp_failures,
            saturation_ticks=loop.counters.saturation_ticks,
            controller="adaptive (L1)" if self.controller.adaptive else "baseline",
            clients=self.clients,
            paused=self.paused,
            speed=self._pacer.speed,
            robot_kind=self.robot.kind,
            payload_kg=self.frame.payload.mass_kg,
            payload_on=self.payload_on,
            param_apply_ticks=self.live.apply_ticks,
            fallen=self.fall_watch.fallen,
        )

    # -- the loop -------------------------------------------------------------------
    def _run(self) -> None:
        self._pacer.rebase(self.loop.state.time_s)
        while not self._stop.is_set():
            self._apply_pending()
            if self._link is not None and not self.arming.armed:
                self._poll_link()
                self._idle(self.config.link_poll_s)
            elif self.paused:
                if self._steps_requested > 0:
                    self._steps_requested -= 1
                    self._guarded_tick()
                else:
                    self._idle(0.05)
            elif self.config.paced and self.loop.state.time_s > self._pacer.due_s():
                ahead_s = self.loop.state.time_s - self._pacer.due_s()
                self._wake.wait(min(ahead_s / self._pacer.speed, 0.005))
                self._wake.clear()
            else:
                if self.config.paced and self._pacer.due_s() - self.loop.state.time_s > self.config.max_lag_s:
                    self.overruns += 1
                    self._pacer.rebase(self.loop.state.time_s)
                self._guarded_tick()

    def _idle(self, wait_s: float) -> None:
        """Wait (woken early by a posted action or a stop), then resume pacing from now."""
        self._wake.wait(wait_s)
        self._wake.clear()
        self._pacer.rebase(self.loop.state.time_s)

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
            self.log.event("/events/link", self.tick, {"state": "working", "text": "exchanges work again"})

    def _poll_link(self) -> None:
        """Disarmed over a link: send nothing, keep the latest state (and the scene) fresh."""
        try:
            state = self.loop.poll()
            self.controller.estimator.update(state, np.ones(4, bool), self.dt_s)  # re-initialised on arm
            self.frame = self._make_frame()
        except Exception as err:
            self._robot_failed(err)

    def _robot_failed(self, err: Exception) -> None:
        if self._link is not None and not self.arming.armed:
            log.info("exchange ended by the disarm: %s", err)  # the robot refused the last command, as asked
            return
        text = f"robot link: {err}"
        self.link_failures += 1
        if text != self.link_error:
            log.warning("%s", text, exc_info=err)
            self.messages.add("error", text)
            self.log.event("/events/link", self.tick, {"state": "failed", "text": text})
        self.link_error = text
        status = self.link_status()
        if status is not None and (status.get("estopped") or status.get("armed") is False):
            self.arming.robot_stopped(
                f"the robot stopped accepting commands (mode {status.get('mode')}, e-stopped {status.get('estopped')})",
                bool(status.get("estopped")),
            )

    def _tick(self) -> None:
        armed = self.arming.armed
        if armed != self._was_armed:
            self._was_armed = armed
            state = self.arming.state
            data = {"armed": armed, "estopped": state.estopped, "reason": state.reason}
            self.log.input(self.tick, "armed", data)
            self.log.event("/events/arming", self.tick, data)
        fallen = self.fall_watch.fallen
        if armed and not fallen:
            self.loop.step(self.command)
            self._watch_fall()
        elif fallen:  # the controller never pushes a fallen robot
            self.loop.hold(self.fall_limits.damping_kd_nms_per_rad)
        else:  # embedded and disarmed (a linked robot is polled instead): hold damping, like the bridge
            self.loop.hold()
        tick = self.tick
        if self.arming.armed and not fallen and tick % self.config.telemetry_every_ticks == 0:
            self._record()
        if tick % self.config.frame_every_ticks == 0:
            self.frame = self._make_frame()
        if tick % 100 == 0:
            self._rtf_samples.append((time.perf_counter(), self.loop.state.time_s))
            if self._link is not None:
                self._note_link_state()

    def _watch_fall(self) -> None:
        """Latch a fall seen at this tick: say so, record it, and disarm a linked robot (its bridge damps)."""
        fall = self.fall_watch.check(self.loop.state, self.controller.estimator, self.tick, self.fall_limits)
        if fall is None:
            return
        self.messages.add("error", fall.text())
        self.log.event(
            "/events/fall",
            self.tick,
            {"time_s": fall.time_s, "height_m": fall.height_m, "roll_deg": fall.roll_deg, "pitch_deg": fall.pitch_deg},
        )
        if self._link is not None:
            self.arming.disarm("robot fell")

    def _apply_pending(self) -> None:
        while True:
            try:
                label, action = self._actions.get_nowait()
            except queue.Empty:
                break
            self._run_action(label, action)
        self._run_action("arm", self._arm_if_requested)
        values = self.live.take_change(self.tick)
        if values is not None:
            self._run_action("parameter change", lambda: self._apply_values(values))

    def _run_action(self, label: str, action: Callable[[], None]) -> None:
        try:
            action()
        except Exception as err:  # reported, never fatal to the loop
            if isinstance(err, RobotUnavailable):  # the robot's link is down or refused it: not a defect here
                log.warning("%s failed: %s", label, err)
            else:
                log.exception("%s failed", label)
            self.messages.add("error", f"{label} failed: {err}")

    def _arm_if_requested(self) -> None:
        if self.fall_watch.fallen:
            if self.arming.drop_request():
                self.messages.add("warning", "robot fell: put it up and click Recover before arming")
            return
        self._stand_up_before_arming()
        if self.arming.arm_if_requested():  # the link is armed now: the first command follows at once
            self.log.input(self.tick, "arm", {})
            self.controller.reset()
            self._pacer.rebase(self.loop.state.time_s)

    def _stand_up_before_arming(self) -> None:
        """An embedded simulation that sat down in damping while disarmed (an E-STOP, a studio waiting for its
        operator) stands again where it is before it is armed, instead of latching a fall at the first tick.
        A real or linked robot is put up by hand; a fall while driving still latches."""
        if self._link is not None or self.sim is None or not self.arming.arm_requested:
            return
        height_m, rpy_rad = self.fall_watch.trunk_height_and_rpy(self.loop.state, self.controller.estimator, self.tick)
        if is_fallen(height_m, rpy_rad, self.fall_limits):
            self._recover()

    def _apply_values(self, values: dict[str, Value], sources: dict[str, str] | None = None) -> None:
        old, adaptive, payload = self.live.applied, self.controller.adaptive, self.sim_controls.payload_sent
        sources = self.live.taken_sources if sources is None else sources
        changed = self.live.apply(values, self.controller)
        self.command = command_from(self.live.applied)
        if any(k.startswith("payload.") for k in changed):
            self.sim_controls.sync_payload(self.live.applied)
        if any(k.startswith("sim.") for k in changed):
            self.sim_controls.sync_world(self.live.applied)
        if any(k.startswith("fall.") for k in changed):
            self.fall_limits = FallLimits.from_values(self.live.applied)
        if not changed:
            return
        new = self.live.applied
        who = {k: sources.get(k, "api") for k in sorted(changed)}
        self.log.input(self.tick, "params", {"values": {k: new[k] for k in who}, "sources": who})
        for k, source in who.items():
            self.log.event(
                "/events/param_change", self.tick, {"name": k, "old": old.get(k), "new": new[k], "source": source}
            )
        commands = [k for k in who if k.startswith("command.")]
        if commands:
            self.command_source = who[commands[-1]]
            self.log.set_command_source(self.command_source)
        self._note_changes(adaptive, payload)

    def _note_changes(self, adaptive: bool, payload: Payload | None) -> None:
        """Events for what an input changed: the controller switched, the load on the robot changed."""
        if self.controller.adaptive != adaptive:
            self.log.event("/events/adaptive", self.tick, {"adaptive": self.controller.adaptive})
        sent = self.sim_controls.payload_sent
        if sent is not None and sent != payload:
            x, y, z = sent.offset_m
            self.log.event(
                "/events/payload",
                self.tick,
                {"mass_kg": sent.mass_kg, "offset_x_m": x, "offset_y_m": y, "offset_z_m": z},
            )

    def _apply_payload_on(self, on: bool) -> None:
        payload = self.sim_controls.payload_sent
        self.sim_controls.payload_on = on
        self.sim_controls.sync_payload(self.live.applied)
        self.log.input(self.tick, "payload_on", {"on": on})
        self._note_changes(self.controller.adaptive, payload)

    def _apply_push(self, push: Push) -> None:
        from a1studio.scenarios import push_event, push_fields

        self.sim_controls.push(push)
        self.log.input(self.tick, "push", push_fields(push))
        self.log.event("/events/push", self.tick, push_event(push))

    def _apply_drag(self, drag: Drag | None) -> None:
        if not isinstance(self.sim, Draggable):
            raise ValueError("drag to push needs the simulation embedded in the studio")
        self.sim.set_drag(drag)
        self.log.input(
            self.tick,
            "drag",
            {}
            if drag is None
            else {  # {}: let go
                "point_trunk_m": list(drag.point_trunk_m),
                "target_m": list(drag.target_m),
                "stiffness_n_per_m": drag.stiffness_n_per_m,
                "max_force_n": drag.max_force_n,
            },
        )

    def _reset_adaptation(self) -> None:
        self.controller.reset_adaptation()
        self.log.input(self.tick, "reset_adaptation", {})
        self.log.event("/events/reset", self.tick, {"what": "adaptation"})

    def _note_link_state(self) -> None:
        status = self.link_status() or {}
        state = str(status.get("state"))
        if state != self._link_state:
            self._link_state = state
            self.log.event("/events/link", self.tick, {"state": state, "text": f"link {state}"})

    def _request_steps(self, ticks: int) -> None:
        self._steps_requested += max(int(ticks), 0)

    def _reset(self, at: tuple[float, float, float] | None = None) -> None:
        """Reset the simulated robot: to its start, or standing at `at` (x, y [m], yaw [rad]: a recovery)."""
        payload = self.sim_controls.payload_sent
        self.loop.state = self.sim_controls.reset(self.live.applied, at)
        self.controller.reset()
        self.fall_watch.clear()
        if at is None:
            self.log.input(self.tick, "reset", {})
        else:
            self.log.input(self.tick, "recover", {"at": list(at)})
        self.log.event("/events/reset", self.tick, {"what": "robot" if at is None else "recover"})
        self._note_changes(self.controller.adaptive, payload)
        self.telemetry.clear()
        self._rtf_samples.clear()
        self._clear_counters()
        self._pacer.rebase(self.loop.state.time_s)
        self.frame = self._make_frame()

    def _clear_counters(self) -> None:
        """Zero the QP failure, torque saturation and overrun counters (a reset or a recovery starts them over)."""
        self.loop.counters.qp_failures = self.loop.counters.saturation_ticks = 0
        self.overruns = 0

    def _recover(self, at: tuple[float, float, float] | None = None) -> None:
        """See `recover`; `at`: where to stand (default: where the simulated trunk is now)."""
        if self.sim is not None:
            if at is None:
                pose = self.sim.true_pose()
                at = (float(pose.pos_m[0]), float(pose.pos_m[1]), yaw_of(quat_to_rot(pose.quat_wxyz)))
            self._reset(at)
            text = "recovered: the robot stands again where it fell"
        else:
            self.fall_watch.clear()
            self.log.input(self.tick, "recover", {"at": None})
            self.log.event("/events/reset", self.tick, {"what": "recover"})
            text = "fall cleared: the robot stays disarmed until you arm it"
            self._clear_counters()
        if self._link is not None and self.sim is not None:
            text += " (it stays disarmed until you arm it)"
        self.messages.add("info", text)

    # -- re-running recorded inputs (a1studio resim) ------------------------------------------
    def replay(self, inputs: list[dict], ticks: int) -> None:
        """Run `ticks` ticks in the caller's thread (the loop thread must not run), taking each recorded input
        {tick, seq, kind, data} at the boundary before its tick, in order, through the same appliers as the loop."""
        if self.running:
            raise RuntimeError("replay: the session's loop thread is running")
        by_tick: dict[int, list[dict]] = {}
        for entry in sorted(inputs, key=lambda e: e["seq"]):
            by_tick.setdefault(int(entry["tick"]), []).append(entry)
        for k in range(self.tick, self.tick + ticks):
            self._apply_pending()
            for entry in by_tick.get(k, []):
                self._replay_input(entry["kind"], entry["data"])
            self._tick()

    def _replay_input(self, kind: str, data: dict) -> None:
        if kind == "params":
            self._apply_values(self.live.applied | data["values"], data.get("sources", {}))
        elif kind == "push":
            force = data["force_n"]
            self._apply_push(
                Push(
                    (force[0], force[1], force[2]), data["start_s"], data["duration_s"], data["point"], data["wave_hz"]
                )
            )
        elif kind == "payload_on":
            self._apply_payload_on(bool(data["on"]))
        elif kind == "reset":
            self._reset()
        elif kind == "recover":
            at = data["at"]
            self._recover(None if at is None else (float(at[0]), float(at[1]), float(at[2])))
        elif kind == "drag":
            self._apply_drag(
                None
                if not data
                else Drag(
                    tuple(data["point_trunk_m"]),
                    tuple(data["target_m"]),
                    data["stiffness_n_per_m"],
                    data["max_force_n"],
                )
            )
        elif kind == "reset_adaptation":
            self._reset_adaptation()
        elif kind == "arm":
            self.arming.request_arm(None)
            self._arm_if_requested()
        elif kind == "armed":
            if not data["armed"]:
                (self.arming.estop if data["estopped"] else self.arming.disarm)(data["reason"])
        else:
            raise ValueError(f"replay: unknown input kind {kind!r}")

    # -- outputs -----------------------------------------------------------------------
    def _make_frame(self) -> Frame:
        return make_frame(
            self.loop.state, self.tick, self.controller, self.sim, list(self.push_log), self.sim_controls.payload
        )

    def _record(self) -> None:
        self.telemetry.write_fields(telemetry_values(self.controller, self.loop.state, self.command))


def session_sim_config(robot: RobotBackend, embedded: bool):
    """The simulation a session drives, as it was built (None unless it runs in this process)."""
    from a1studio.sim.mujoco_robot import SimConfig

    config = getattr(robot, "config", None)
    return config if embedded and isinstance(config, SimConfig) else None


def _check_speed(speed: float) -> None:
    if not SPEED_MIN <= speed <= SPEED_MAX:
        raise ValueError(f"speed {speed:g} is outside [{SPEED_MIN:g}, {SPEED_MAX:g}]")
