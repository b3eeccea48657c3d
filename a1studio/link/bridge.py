"""The robot-side zenoh bridge: a plant (MuJoCo A1 or the real A1) behind the safety gate.

One loop thread owns the plant. Every tick (`dt_s`, 1 ms, paced to the
monotonic clock with sleeps, never a busy wait) it asks the `SafetyGate` for the
command to apply (the latest accepted command, or damping / passive), steps the
plant once, and publishes the state (and, for a sim, the ground truth on
``sim/truth``). Zenoh callbacks (cmd, estop, arm, liveliness, sim extras) run
on zenoh's threads and take the same lock as the loop, so every change lands
at a tick boundary. Status goes out at `status_hz`.

The sim-only channel ``a1studio/<id>/sim/*`` (payload, push, reset, ground
height, truth) exists only when the plant is a simulation. A reset pauses the
sim clock until the next active command, so a scenario starts from the same
state as an in-process run; pushes are windows in the sim's time (seconds
since the last reset).
"""

from __future__ import annotations

import functools
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import zenoh

from a1studio.link import protocol as p
from a1studio.link.config import LinkConfig, open_session
from a1studio.link.safety import SafetyConfig, SafetyGate
from a1studio.params import spec
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM, JointCommand, RobotState
from a1studio.sim_extras import Payload, Push

if TYPE_CHECKING:
    from a1studio.sim.mujoco_robot import SimConfig

RESYNC_BEHIND_S = 0.02  # further behind than this, the pacer stops catching up
LOCKSTEP_WAIT_S = 0.5  # lockstep: a controller silent this long (wall clock) lets time run again
PACES = ("realtime", "lockstep")


class Plant(Protocol):
    """What the bridge drives: one tick per `step`."""

    kind: str  # "sim" or "real"
    dt_s: float

    @property
    def tick(self) -> int:
        """Steps since start (or the last sim reset)."""
        ...

    def read_state(self) -> RobotState:
        """The state after the last step."""
        ...

    def step(self, cmd: JointCommand, mode: int) -> None:
        """Apply `cmd` for one tick; `mode` is the gate's (protocol.MODES)."""
        ...

    def describe(self) -> dict:
        """Extra fields for `info`."""
        ...

    def close(self) -> None:
        """Release the robot."""
        ...


class SimPlant:
    """The MuJoCo A1 as a plant, with the sim-only extras."""

    kind = "sim"

    def __init__(self, config: SimConfig):
        from a1studio.sim.mujoco_robot import MujocoRobot  # only a simulated plant needs MuJoCo

        self.robot = MujocoRobot(config)
        self.dt_s = self.robot.dt_s
        self.paused = False

    @property
    def tick(self) -> int:
        """Physics steps since start (or the last reset)."""
        return self.robot.tick

    def read_state(self) -> RobotState:
        """The simulated sensors now."""
        return self.robot.read_state()

    def describe(self) -> dict:
        """The terrain, for `info`."""
        return {"terrain": self.robot.config.terrain}

    def step(self, cmd: JointCommand, mode: int) -> None:
        """One physics tick under `cmd` (a reset sim waits for the first active command)."""
        if self.paused and mode != p.MODE_ACTIVE:
            return
        self.paused = False
        self.robot.command = cmd
        self.robot.step_physics()

    def reset(self) -> None:
        """Stand keyframe, no payload, clock paused until the next active command."""
        self.robot.set_payload(Payload())
        self.robot.reset()
        self.paused = True

    def close(self) -> None:
        """Release the simulation."""
        self.robot.close()


@dataclass(frozen=True)
class BridgeConfig:
    """The bridge's robot id, link, safety gate, control and status rates [Hz] and pace."""
    robot_id: str = "a1"
    link: LinkConfig = field(default_factory=lambda: LinkConfig(listen=["tcp/127.0.0.1:7447"]))
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    state_hz: float = 500.0  # control rate over the link; physics always steps at 1/dt_s
    status_hz: float = 10.0
    pace: str = "realtime"  # or "lockstep" (sim only, see `Bridge`)

    def validate(self, dt_s: float) -> None:
        """Raise ValueError naming the flag of a bad setting (`dt_s`: the plant's tick)."""
        p.keys(self.robot_id)
        self.link.validate()
        self.safety.validate()
        ratio = 1.0 / (self.state_hz * dt_s) if self.state_hz > 0 else 0.5
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise ValueError(f"--state-hz: expected the tick rate {1 / dt_s:g} Hz divided by a whole number, "
                             f"got {self.state_hz:g}")
        if self.pace not in PACES:
            raise ValueError(f"--pace: expected one of {', '.join(PACES)}, got {self.pace!r}")
        if not (0.5 <= self.status_hz <= 100.0):
            raise ValueError(f"--status-hz: expected 0.5 to 100 Hz, got {self.status_hz:g}")


class Bridge:
    """Serves one plant over zenoh until `stop` is set.

    Pace "realtime": one physics tick per `dt_s` of the monotonic clock, and
    the safety gate runs on that clock, as on the robot. Pace "lockstep" (sim
    only): while a controller is in control (active), the sim advances one
    control period per command and then waits for the next one, and the gate
    runs on the sim clock, so a controller starved of CPU slows the
    simulation down instead of leaving the robot unattended; when it falls
    silent for LOCKSTEP_WAIT_S of wall time, or whenever the gate is not
    active, the sim runs in real time again (so the watchdog, e-stop and
    liveliness loss play out as in realtime).
    """

    def __init__(self, plant: Plant, config: BridgeConfig):
        config.validate(plant.dt_s)
        self.sim: SimPlant | None = plant if isinstance(plant, SimPlant) else None  # the one "is it a sim?"
        if config.pace == "lockstep" and self.sim is None:
            raise ValueError("--pace lockstep: only a simulated robot can wait for its controller")
        self.plant = plant
        self.config = config
        self.keys = p.keys(config.robot_id)
        self.gate = SafetyGate(config.safety)
        self.lock = threading.Lock()
        self.changed = threading.Condition(self.lock)  # notified on every gate event
        self.lockstep = config.pace == "lockstep"
        self.overruns = 0
        self._status_seq = 0

    def _now(self) -> float:
        """The gate's clock [s]: the sim's in lockstep, the monotonic clock otherwise (hold the lock)."""
        return self.plant.tick * self.plant.dt_s if self.lockstep else time.monotonic()

    # -- zenoh handlers (zenoh threads) ------------------------------------------------
    def _on_cmd(self, sample: zenoh.Sample) -> None:
        data = sample.payload.to_bytes()
        with self.lock:
            self.gate.submit(data, self._now())
            self.changed.notify_all()

    def _on_estop(self, sample: zenoh.Sample) -> None:
        with self.lock:  # any payload latches: a stop that fails to parse still stops
            self.gate.estop(self._now())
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
            self.gate.arm(now) if arm else self.gate.disarm(now)
            self.changed.notify_all()
            reply = p.pack_status(self._status(now))
        query.reply(query.key_expr, reply)

    def _info(self) -> dict:
        c = self.config.safety
        return {"kind": self.plant.kind, "protocol_version": p.VERSION, "robot_id": self.config.robot_id,
                "dt_s": 1.0 / self.config.state_hz, "physics_dt_s": self.plant.dt_s, "state_hz": self.config.state_hz,
                "joint_lower_rad": JOINT_LOWER_RAD.tolist(), "joint_upper_rad": JOINT_UPPER_RAD.tolist(),
                "torque_limit_nm": TORQUE_LIMIT_NM, "kp_max": c.kp_max, "kd_max": c.kd_max,
                "stale_ms": c.stale_ms, "passive_after_ms": c.passive_after_ms} | self.plant.describe()

    def _on_info(self, query: zenoh.Query) -> None:
        query.reply(query.key_expr, json.dumps(self._info()))

    def _status(self, now_s: float) -> p.StatusMsg:
        self._status_seq += 1
        return self.gate.status(self._status_seq, self.plant.tick, now_s, self.overruns)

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

    def _sim_payload(self, r: dict) -> dict:
        payload = Payload(float(r["mass_kg"]), tuple(r.get("offset_m", (0.0, 0.0, 0.0))),
                          tuple(r.get("size_m", Payload().size_m)))
        mass = spec("payload.mass_kg")
        if not (mass.lo <= payload.mass_kg <= mass.hi) or not np.all(np.isfinite(payload.offset_m)):
            raise ValueError(f"payload: expected {mass.lo:g} to {mass.hi:g} kg and a finite offset, got {r}")
        self._sim_plant().robot.set_payload(payload)
        return {"mass_kg": payload.mass_kg}

    def _sim_push(self, r: dict) -> dict:
        fx, fy, fz = (float(f) for f in r["force_n"])
        push = Push((fx, fy, fz), float(r["start_s"]), float(r["duration_s"]),
                    str(r.get("point", "center")), float(r.get("wave_hz", 0.0)))
        if not np.all(np.isfinite([*push.force_n, push.start_s, push.duration_s, push.wave_hz])):
            raise ValueError(f"push: expected finite numbers, got {r}")
        self._sim_plant().robot.add_push(push)
        return {"start_s": push.start_s}

    def _sim_reset(self, r: dict) -> dict:
        self._sim_plant().reset()
        return {"tick": self.plant.tick}

    def _sim_ground(self, r: dict) -> dict:
        point = np.array([float(x) for x in r["point_m"]])
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"ground: expected a finite point_m [x, y, z], got {r}")
        return {"height_m": self._sim_plant().robot.ground_height_m(point)}

    # -- the loop -------------------------------------------------------------------------------
    def run(self, stop: threading.Event, on_ready: Callable[[], None] | None = None) -> None:
        """Open the zenoh session and serve until `stop` is set; `on_ready` runs once everything is declared."""
        session = open_session(self.config.link)
        try:
            self._serve(session, stop, on_ready)
        finally:
            session.close()

    def _serve(self, session: zenoh.Session, stop: threading.Event, on_ready: Callable[[], None] | None) -> None:
        k, sim = self.keys, self.sim is not None

        def fast_publisher(key: str) -> zenoh.Publisher:
            return session.declare_publisher(key, congestion_control=zenoh.CongestionControl.DROP,
                                             priority=zenoh.Priority.REAL_TIME, express=True)
        state_pub = fast_publisher(k["state"])
        truth_pub = fast_publisher(f"{k['sim']}/truth") if sim else None
        status_pub = session.declare_publisher(k["status"], congestion_control=zenoh.CongestionControl.DROP)
        entities: list[Any] = [state_pub, status_pub,
                    session.declare_subscriber(k["cmd"], self._on_cmd),
                    session.declare_subscriber(k["estop"], self._on_estop),
                    session.declare_queryable(k["arm"], self._on_arm),
                    session.declare_queryable(k["info"], self._on_info),
                    session.liveliness().declare_subscriber(k["alive/controller"], self._on_controller, history=True)]
        if sim:
            entities.append(truth_pub)
            for name, action in (("payload", self._sim_payload), ("push", self._sim_push),
                                 ("reset", self._sim_reset), ("ground", self._sim_ground)):
                entities.append(session.declare_queryable(f"{k['sim']}/{name}", self._sim_query(action)))
        entities.append(session.liveliness().declare_token(k["alive/bridge"]))
        try:
            if on_ready is not None:
                on_ready()
            self._loop(stop, state_pub, truth_pub, status_pub)
        finally:
            for entity in reversed(entities):
                entity.undeclare()

    def _loop(self, stop: threading.Event, state_pub, truth_pub, status_pub) -> None:
        dt_s = self.plant.dt_s
        publish_every = int(round(1.0 / (self.config.state_hz * dt_s)))
        status_period_s = 1.0 / self.config.status_hz
        state = self.plant.read_state()
        state_seq, applied_seq, truth = 0, 0, None
        locked = False  # lockstep: this control period runs at the controller's pace, not the clock's
        wait_next = False
        next_s = next_status_s = time.monotonic()
        while not stop.is_set():
            with self.lock:
                if wait_next:
                    wait_next = False
                    if not self.changed.wait_for(functools.partial(self._moved_on, applied_seq), LOCKSTEP_WAIT_S):
                        locked = False  # a silent controller: let time run so the watchdog sees it
                self.plant.step(self.gate.update(self._now(), state.q_rad), self.gate.mode)
                publish = self.plant.tick % publish_every == 0
                if publish:
                    state = self.plant.read_state()
                    fresh = self.gate.last_cmd_seq != applied_seq
                    applied_seq = self.gate.last_cmd_seq
                    truth = self._truth() if truth_pub is not None else None
                    locked = wait_next = self.lockstep and self.gate.mode == p.MODE_ACTIVE and (locked or fresh)
                unpaced = locked and self.gate.mode == p.MODE_ACTIVE
                wall_s = time.monotonic()
                status = self._status(self._now()) if wall_s >= next_status_s else None
            if publish:
                state_seq += 1
                state_pub.put(p.pack_state(state_seq, state, applied_seq))
                if truth is not None:
                    truth_pub.put(p.pack_truth(state_seq, state.tick, *truth))
            if status is not None:
                status_pub.put(p.pack_status(status))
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

    def _sim_plant(self) -> SimPlant:
        if self.sim is None:
            raise ValueError("sim extras: this bridge serves a real robot")
        return self.sim

    def _truth(self) -> tuple:
        pose = self._sim_plant().robot.true_pose()
        return (pose.pos_m, pose.quat_wxyz, pose.linvel_mps, pose.angvel_radps,
                self._sim_plant().robot.ground_height_m(pose.pos_m))
