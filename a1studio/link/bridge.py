"""The robot-side zenoh bridge: a plant (MuJoCo A1 or the real A1) behind the safety gate.

One loop thread owns the plant. Every tick (`dt_s`, 1 ms, paced to the
monotonic clock with sleeps, never a busy wait) it takes the plant's latest
reading, asks the `SafetyGate` for the command to apply (the latest
accepted command, ramped, or damping / passive; the gate also runs the robot
limits on the reading), steps the plant once, and publishes the state (and,
for a sim, the ground truth on ``sim/truth``). Zenoh callbacks (cmd, estop,
arm, liveliness, sim extras) run on zenoh's threads and take the same lock as
the loop, so every change lands at a tick boundary. Status goes out at
`status_hz`, the robot's wireless remote (if it has one) at `remote_hz`.

A real robot's state is published only while the robot is not lost (a
valid datagram with an advancing tick within the gate's `robot_lost_ms`):
a silent robot is never republished as if it were alive. Holding the remote
e-stop combination (`remote_estop`, default L2+B) latches the gate's e-stop
at once, whoever else is connected.

The sim-only channel ``a1studio/<id>/sim/*`` (payload, push, reset, ground
height, truth) exists only when the plant is a simulation (`SimulatedPlant`).
This module imports no simulator: the plants live in `sim_plant` and `hardware`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import zenoh

from a1studio.link import protocol as p
from a1studio.link.config import LinkConfig, open_session
from a1studio.link.plant import Plant, Sensed, SimulatedPlant
from a1studio.link.remote import DEFAULT_ESTOP_COMBO
from a1studio.link.safety import SafetyConfig, SafetyGate
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM

RESYNC_BEHIND_S = 0.02  # further behind than this, the pacer stops catching up
LOCKSTEP_WAIT_S = 0.5  # lockstep: a controller silent this long (wall clock) lets time run again
PACES = ("realtime", "lockstep")


@dataclass(frozen=True)
class BridgeConfig:
    """The bridge's robot id, link, safety gate, control / status / remote rates [Hz], pace, remote e-stop."""

    robot_id: str = "a1"
    link: LinkConfig = field(default_factory=lambda: LinkConfig(listen=["tcp/127.0.0.1:7447"]))
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    state_hz: float = 500.0  # control rate over the link; physics always steps at 1/dt_s
    status_hz: float = 10.0
    remote_hz: float = 50.0
    pace: str = "realtime"  # or "lockstep" (a plant that supports it, see `Bridge`)
    remote_estop: tuple[str, ...] = DEFAULT_ESTOP_COMBO  # buttons held together -> latched e-stop; () none

    def validate(self, dt_s: float) -> None:
        """Raise ValueError naming the flag of a bad setting (`dt_s`: the plant's tick)."""
        p.keys(self.robot_id)
        self.link.validate()
        self.safety.validate()
        ratio = 1.0 / (self.state_hz * dt_s) if self.state_hz > 0 else 0.5
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise ValueError(
                f"--state-hz: expected the tick rate {1 / dt_s:g} Hz divided by a whole number, got {self.state_hz:g}"
            )
        if self.pace not in PACES:
            raise ValueError(f"--pace: expected one of {', '.join(PACES)}, got {self.pace!r}")
        if not (0.5 <= self.status_hz <= 100.0):
            raise ValueError(f"--status-hz: expected 0.5 to 100 Hz, got {self.status_hz:g}")
        if not (1.0 <= self.remote_hz <= 1.0 / dt_s):
            raise ValueError(f"--remote-hz: expected 1 to {1 / dt_s:g} Hz, got {self.remote_hz:g}")


class Bridge:
    """Serves one plant over zenoh until `stop` is set.

    Pace "realtime": one physics tick per `dt_s` of the monotonic clock, and
    the safety gate runs on that clock, as on the robot. Pace "lockstep" (a
    plant with `supports_lockstep`: a sim, or `fake-a1` behind a live hardware
    plant that waits for each answer): while a controller is in control
    (active), the plant advances one control period per command and then
    waits for the next one, and the gate runs on the plant's tick clock, so a
    controller starved of CPU slows the simulation down instead of leaving the
    robot unattended; when it falls silent for LOCKSTEP_WAIT_S of wall time,
    or whenever the gate is not active, ticks run in real time again (so the
    watchdog, e-stop, liveliness loss and a lost robot play out as in
    realtime, counted in ticks).
    """

    def __init__(self, plant: Plant, config: BridgeConfig):
        config.validate(plant.dt_s)
        if config.pace == "lockstep" and not plant.supports_lockstep:
            raise ValueError(
                "--pace lockstep: this robot cannot wait for its controller (a simulation, or "
                "--hardware --live against fake-a1 --pace lockstep)"
            )
        self.plant = plant
        self._sim = plant if isinstance(plant, SimulatedPlant) else None
        self.config = config
        self.keys = p.keys(config.robot_id)
        self.gate = SafetyGate(config.safety)
        self.lock = threading.Lock()
        self.changed = threading.Condition(self.lock)  # notified on every gate event
        self.lockstep = config.pace == "lockstep"
        self.overruns = 0
        self._status_seq = 0
        self._robot_tick = 0  # the robot's own tick in its last fresh reading

    def _now(self) -> float:
        """The gate's clock [s]: the plant's ticks in lockstep, the monotonic clock otherwise (hold the lock)."""
        return self.plant.tick * self.plant.dt_s if self.lockstep else time.monotonic()

    # -- zenoh handlers (zenoh threads) ------------------------------------------------
    def _on_cmd(self, sample: zenoh.Sample) -> None:
        data = sample.payload.to_bytes()
        with self.lock:
            if self.gate.submit(data, self._now()) and self._sim is not None:
                self._sim.command_accepted()
            self.changed.notify_all()

    def _on_estop(self, sample: zenoh.Sample) -> None:
        with self.lock:  # any payload latches: a stop that fails to parse still stops
            self.gate.estop(self._now(), "estop")
            self.changed.notify_all()

    def _on_controller(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.gate.controller_presence(sample.kind == zenoh.SampleKind.PUT, self._now())
            self.changed.notify_all()

    def _on_arm(self, query: zenoh.Query) -> None:
        try:
            arm = p.unpack_arm(query.payload.to_bytes() if query.payload is not None else b"")
        except p.ProtocolError as err:
            query.reply_err(str(err))
            return
        with self.lock:
            now = self._now()
            refused = self.gate.arm(now) if arm else ""
            if not arm:
                self.gate.disarm(now)
            self.changed.notify_all()
            reply = p.pack_status(self._status(now))
        if refused:
            query.reply_err(refused)
        else:
            query.reply(query.key_expr, reply)

    def _info(self) -> dict:
        c, lim = self.config.safety, self.config.safety.limits
        return {
            "kind": self.plant.kind,
            "protocol_version": p.VERSION,
            "robot_id": self.config.robot_id,
            "dt_s": 1.0 / self.config.state_hz,
            "physics_dt_s": self.plant.dt_s,
            "state_hz": self.config.state_hz,
            "pace": self.config.pace,
            "joint_lower_rad": JOINT_LOWER_RAD.tolist(),
            "joint_upper_rad": JOINT_UPPER_RAD.tolist(),
            "torque_limit_nm": TORQUE_LIMIT_NM,
            "kp_max": c.kp_max,
            "kd_max": c.kd_max,
            "stale_ms": c.stale_ms,
            "passive_after_ms": c.passive_after_ms,
            "ramp_s": c.ramp_s,
            "robot_lost_ms": lim.robot_lost_ms,
            "power_limit_w": lim.power_limit_w,
            "power_hold_ms": lim.power_hold_ms,
            "dq_limit_radps": lim.dq_limit_radps,
            "torque_trip_nm": lim.torque_limit_nm,
            "tilt_limit_deg": lim.tilt_limit_deg,
            "temperature_limit_c": lim.temperature_limit_c,
            "remote_estop": "+".join(self.config.remote_estop) or "none",
            "link_security": self.config.link.security,
        } | self.plant.describe()

    def _on_info(self, query: zenoh.Query) -> None:
        query.reply(query.key_expr, json.dumps(self._info()))

    def _status(self, now_s: float) -> p.StatusMsg:
        self._status_seq += 1
        status = self.gate.status(self._status_seq, self.plant.tick, now_s, self.overruns)
        c = self.plant.counters()
        return dataclasses.replace(
            status,
            robot_tick=self._robot_tick,
            rx_valid=c.rx_valid,
            rx_bad=c.rx_bad,
            tx_frames=c.tx_frames,
            link_security=self.config.link.security,
        )

    # -- sim-only extras ------------------------------------------------------------------
    def _sim_query(self, action: Callable[[dict], dict]) -> Callable[[zenoh.Query], None]:
        def handler(query: zenoh.Query) -> None:
            try:
                request = json.loads(query.payload.to_string()) if query.payload is not None else {}
                with self.lock:
                    result = action(request)
            except (ValueError, TypeError, KeyError) as err:
                query.reply_err(f"{type(err).__name__}: {err}")
                return
            query.reply(query.key_expr, json.dumps(result))

        return handler

    # -- the loop -------------------------------------------------------------------------------
    def run(self, stop: threading.Event, on_ready: Callable[[], None] | None = None) -> None:
        """Open the zenoh session and serve until `stop` is set; `on_ready` runs once everything is declared."""
        session = open_session(self.config.link)
        try:
            self._serve(session, stop, on_ready)
        finally:
            session.close()

    def _serve(self, session: zenoh.Session, stop: threading.Event, on_ready: Callable[[], None] | None) -> None:
        k = self.keys
        sim = self._sim
        drop = zenoh.CongestionControl.DROP

        def fast_publisher(key: str) -> zenoh.Publisher:
            return session.declare_publisher(
                key, congestion_control=drop, priority=zenoh.Priority.REAL_TIME, express=True
            )

        pubs = _Publishers(
            state=fast_publisher(k["state"]),
            status=session.declare_publisher(k["status"], congestion_control=drop),
            remote=session.declare_publisher(k["remote"], congestion_control=drop),
            truth=fast_publisher(f"{k['sim']}/truth") if sim else None,
        )
        entities: list[Any] = [
            pubs.state,
            pubs.status,
            pubs.remote,
            session.declare_subscriber(k["cmd"], self._on_cmd),
            session.declare_subscriber(k["estop"], self._on_estop),
            session.declare_queryable(k["arm"], self._on_arm),
            session.declare_queryable(k["info"], self._on_info),
            session.liveliness().declare_subscriber(k["alive/controller"], self._on_controller, history=True),
        ]
        if sim is not None:
            entities.append(pubs.truth)
            for name, action in sim.sim_actions().items():
                entities.append(session.declare_queryable(f"{k['sim']}/{name}", self._sim_query(action)))
        entities.append(session.liveliness().declare_token(k["alive/bridge"]))
        try:
            if on_ready is not None:
                on_ready()
            self._loop(stop, pubs)
        finally:
            self.plant.close()  # a real robot gets its damping frames now, before the link goes down
            for entity in reversed(entities):
                entity.undeclare()

    def _remote_estop(self, sensed: Sensed, now_s: float) -> None:
        """Holding the remote's e-stop combination latches the e-stop (again, if re-armed while held)."""
        if sensed.remote is not None and sensed.remote.holds(self.config.remote_estop) and not self.gate.estopped:
            self.gate.estop(now_s, "remote_estop")
            self.changed.notify_all()

    def _loop(self, stop: threading.Event, pubs: _Publishers) -> None:
        dt_s = self.plant.dt_s
        publish_every = int(round(1.0 / (self.config.state_hz * dt_s)))
        remote_every = max(1, int(round(1.0 / (self.config.remote_hz * dt_s))))
        status_period_s = 1.0 / self.config.status_hz
        sensed = self.plant.sense()
        state_seq, remote_seq, applied_seq = 0, 0, 0
        locked = False  # lockstep: this control period runs at the controller's pace, not the clock's
        wait_next = False
        next_s = next_status_s = time.monotonic()
        while not stop.is_set():
            with self.lock:
                if wait_next:
                    wait_next = False
                    if not self.changed.wait_for(functools.partial(self._moved_on, applied_seq), LOCKSTEP_WAIT_S):
                        locked = False  # a silent controller: let time run so the watchdog sees it
                now_s = self._now()
                self._remote_estop(sensed, now_s)
                self.plant.step(self.gate.update(now_s, sensed.reading()), self.gate.mode)
                sensed = self.plant.sense()
                if sensed.fresh:
                    self._robot_tick = sensed.robot_tick
                alive = sensed.fresh or not self.gate.monitor.robot_lost(self._now())
                tick = self.plant.tick
                publish = alive and tick % publish_every == 0
                remote = sensed.remote if alive and sensed.remote is not None and tick % remote_every == 0 else None
                truth = None
                if publish:
                    fresh = self.gate.last_cmd_seq != applied_seq
                    applied_seq = self.gate.last_cmd_seq
                    truth = self.plant.truth() if pubs.truth is not None else None  # type: ignore[attr-defined]
                    locked = wait_next = self.lockstep and self.gate.mode == p.MODE_ACTIVE and (locked or fresh)
                unpaced = locked and self.gate.mode == p.MODE_ACTIVE
                wall_s = time.monotonic()
                status = self._status(self._now()) if wall_s >= next_status_s else None
            if publish:
                state_seq += 1
                pubs.state.put(
                    p.pack_state(
                        state_seq, sensed.state, applied_seq, sensed.robot_tick, sensed.feet_calibrated, sensed.foot_raw
                    )
                )
                if truth is not None and pubs.truth is not None:
                    pubs.truth.put(p.pack_truth(state_seq, sensed.state.tick, *truth))
            if remote is not None:
                remote_seq += 1
                pubs.remote.put(p.pack_remote(remote_seq, sensed.robot_tick, remote))
            if status is not None:
                pubs.status.put(p.pack_status(status))
                next_status_s = wall_s + status_period_s
            if unpaced:  # lockstep: the next tick waits for the controller, not the clock
                next_s = time.monotonic()
                continue
            next_s += dt_s
            delay_s = next_s - time.monotonic()
            if delay_s > 0:
                time.sleep(delay_s)
            elif delay_s < -RESYNC_BEHIND_S:
                self.overruns += 1
                next_s = time.monotonic()

    def _moved_on(self, applied_seq: int) -> bool:
        """Lockstep: a new command came in, or the gate left active (hold the lock)."""
        return self.gate.last_cmd_seq != applied_seq or self.gate.mode != p.MODE_ACTIVE


@dataclass(frozen=True)
class _Publishers:
    """The bridge's publishers (truth only for a simulation)."""

    state: zenoh.Publisher
    status: zenoh.Publisher
    remote: zenoh.Publisher
    truth: zenoh.Publisher | None
