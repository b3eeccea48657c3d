"""The controller side of the zenoh link: `ZenohRobot`, a robot backend served by a bridge.

`exchange(cmd)` publishes the command and blocks (on a condition variable,
never a busy wait) until a state arrives that the bridge produced after
applying that command (its `last_cmd_seq` acknowledges it). Against a sim
bridge the robot also offers the scenario extras (payload, pushes, ground
truth) over ``a1studio/<id>/sim/*``; against a real robot they raise.

Link state for the page: "connected" (a state within `STALE_AFTER_S`),
"stale" (none for longer), "lost" (none for `LOST_AFTER_S`, or the bridge's
liveliness token is gone). A real robot's bridge also publishes the robot's
wireless remote: `remote()` is its latest state (None if none came within
`STALE_AFTER_S`). `rtt_ms` is the time from publishing a command to
receiving the state that acknowledges it (so it includes up to one bridge
tick), or the round trip of the last query when no command flows.

Over a secure link (`LinkConfig.tls`) the bridge's access control drops what
this certificate's role may not do, without a word: a query it denies ends
at once with no reply while the bridge is alive, and a command is never
acknowledged. The client reports both as refused (LinkError) and counts them
by cause (the query's last key segment, e.g. ``arm``, or ``cmd``) in
`link_status()["refused"]`; the bridge sees none of them.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import zenoh

from a1studio.link import protocol as p
from a1studio.link.acl import FULL_ROLES
from a1studio.link.config import LinkConfig, TlsConfig, open_session
from a1studio.link.remote import RemoteState
from a1studio.robot import JointCommand, RobotState, RobotUnavailable
from a1studio.sim_extras import Payload, Push, TruePose

if TYPE_CHECKING:
    from a1studio.sim.world import WorldConfig

_IDENTITY_3 = np.eye(3)  # the truth's angular velocity is already in the world frame

STALE_AFTER_S = 0.1
LOST_AFTER_S = 1.0


class Undeclarable(Protocol):
    """A declared zenoh entity (publisher, subscriber, token)."""

    def undeclare(self) -> None:
        """Withdraw it from the session."""
        ...


class LinkError(RobotUnavailable, ValueError):
    """The bridge did not answer, refused, or stopped the robot."""


@dataclass(frozen=True)
class ClientConfig:
    """How to reach a bridge, and the waits [s] before a missing answer is an error."""

    robot_id: str = "a1"
    link: LinkConfig = LinkConfig()
    connect_timeout_s: float = 5.0
    state_timeout_s: float = 2.0  # no state at all for this long -> LinkError
    ack_timeout_s: float = 0.25  # states flow but none acknowledges the command -> LinkError
    query_timeout_s: float = 2.0
    auto_arm: bool = False  # arm on the first exchange (scenarios); the studio arms on a click


class ZenohRobot:
    """A robot backend over zenoh (see module docstring)."""

    def __init__(self, config: ClientConfig):
        self.config = config
        self.keys = p.keys(config.robot_id)
        self._cond = threading.Condition()
        self._state: p.StateMsg | None = None
        self._state_rx_s = 0.0
        self._truth: p.TruthMsg | None = None
        self._status: p.StatusMsg | None = None
        self._remote: p.RemoteMsg | None = None
        self._remote_rx_s = 0.0
        self._bridge_alive = False
        self._cmd_seq = 0
        self._other_seq = 0
        self._rtt_ms: float | None = None
        self._returned_state_seq = 0
        self._stops = 0  # counts this client's disarms and e-stops: an exchange in flight ends at once
        self._refused: dict[str, int] = {}  # secure link: what the access control dropped, by cause
        self._session = open_session(config.link)
        try:
            self._declare()
            self.info = self._wait_for_info()
            with self._cond:
                if not self._cond.wait_for(lambda: self._status is not None, config.state_timeout_s):
                    raise LinkError(f"no status on {self.keys['status']} within {config.state_timeout_s:g} s")
        except BaseException:
            self._session.close()
            raise
        self.kind: str = self.info["kind"]
        self.dt_s: float = float(self.info["dt_s"])

    def _declare(self) -> None:
        s, k = self._session, self.keys
        self._cmd_pub = s.declare_publisher(
            k["cmd"], congestion_control=zenoh.CongestionControl.DROP, priority=zenoh.Priority.REAL_TIME, express=True
        )
        self._entities: list[Undeclarable] = [
            self._cmd_pub,
            s.declare_subscriber(k["state"], self._on_state),
            s.declare_subscriber(f"{k['sim']}/truth", self._on_truth),
            s.declare_subscriber(k["status"], self._on_status),
            s.declare_subscriber(k["remote"], self._on_remote),
            s.liveliness().declare_subscriber(k["alive/bridge"], self._on_bridge, history=True),
            s.liveliness().declare_token(k["alive/controller"]),
        ]

    # -- zenoh callbacks ----------------------------------------------------------------
    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_state(sample.payload.to_bytes())
        except p.ProtocolError:
            return  # not from a bridge of this protocol version: ignore
        with self._cond:
            if self._state is not None and msg.seq < self._state.seq:  # a new bridge: its states count from 1 again
                self._returned_state_seq = 0
            self._state, self._state_rx_s = msg, time.monotonic()
            self._cond.notify_all()

    def _on_truth(self, sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_truth(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with self._cond:
            self._truth = msg
            self._cond.notify_all()

    def _on_status(self, sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_status(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with self._cond:
            self._status = msg
            self._cond.notify_all()

    def _on_remote(self, sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_remote(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with self._cond:
            self._remote, self._remote_rx_s = msg, time.monotonic()

    def _on_bridge(self, sample: zenoh.Sample) -> None:
        with self._cond:
            self._bridge_alive = sample.kind == zenoh.SampleKind.PUT
            self._cond.notify_all()

    # -- queries ------------------------------------------------------------------------
    def _query(self, key: str, payload: bytes | str | None = None, timeout_s: float | None = None) -> bytes:
        timeout_s = self.config.query_timeout_s if timeout_s is None else timeout_s
        t0 = time.monotonic()
        replies = (
            self._session.get(key, timeout=timeout_s)
            if payload is None
            else self._session.get(key, timeout=timeout_s, payload=payload)
        )
        for reply in replies:
            if reply.ok is None:
                error = reply.err.payload.to_string() if reply.err is not None else "no reply"
                raise LinkError(f"{key}: {error}")
            self._rtt_ms = 1000.0 * (time.monotonic() - t0)
            return reply.ok.payload.to_bytes()
        tls = self.config.link.tls
        with self._cond:
            alive = self._bridge_alive
        if tls is not None and alive:
            raise self._refusal(
                key.rsplit("/", 1)[-1],
                f"{key}: refused by the link's access control (this certificate's role {tls.role!r} may not)",
            )
        raise LinkError(f"no reply from {key} within {timeout_s:g} s (is the bridge running and reachable?)")

    def _refusal(self, cause: str, message: str) -> LinkError:
        with self._cond:
            self._refused[cause] = self._refused.get(cause, 0) + 1
        return LinkError(message)

    def _wait_for_info(self) -> dict:
        deadline = time.monotonic() + self.config.connect_timeout_s
        while True:
            try:
                return json.loads(self._query(self.keys["info"], timeout_s=0.5))
            except LinkError:
                if time.monotonic() > deadline:
                    raise LinkError(
                        f"no bridge answered {self.keys['info']} within "
                        f"{self.config.connect_timeout_s:g} s (connect {self.config.link.connect})"
                    ) from None

    def _next_seq(self) -> int:
        self._other_seq += 1
        return self._other_seq

    def arm(self) -> p.StatusMsg:
        """Ask the bridge to accept commands (clears a latched e-stop); raises LinkError with the
        bridge's reason when it refuses (e.g. the robot is lost)."""
        status = p.unpack_status(self._query(self.keys["arm"], p.pack_arm(self._next_seq(), True)))
        with self._cond:
            self._status = status
            self._cmd_seq = 0  # arming opens a fresh sequence window
        return status

    def _stopping(self) -> None:
        """This client stops driving the robot: an exchange waiting for its acknowledgement ends now
        (the bridge will not accept that command), instead of after the state timeout."""
        with self._cond:
            self._stops += 1
            self._cond.notify_all()

    def disarm(self) -> p.StatusMsg:
        """Stop accepting commands; the bridge holds damping."""
        self._stopping()
        status = p.unpack_status(self._query(self.keys["arm"], p.pack_arm(self._next_seq(), False)))
        with self._cond:
            self._status = status
        return status

    def estop(self, source: str = "client") -> None:
        """Latch the bridge's e-stop (damping until `arm`)."""
        self._stopping()
        self._session.put(
            self.keys["estop"],
            p.pack_estop(self._next_seq(), source),
            congestion_control=zenoh.CongestionControl.BLOCK,
            priority=zenoh.Priority.REAL_TIME,
        )

    # -- the robot interface --------------------------------------------------------------
    def read_state(self) -> RobotState:
        """The latest state from the bridge (waits up to `state_timeout_s` for the first)."""
        with self._cond:
            if not self._cond.wait_for(lambda: self._state is not None, self.config.state_timeout_s):
                raise LinkError(f"no state on {self.keys['state']} within {self.config.state_timeout_s:g} s")
            assert self._state is not None
            return self._state.state

    def exchange(self, cmd: JointCommand) -> RobotState:
        """Publish `cmd` and return the first state that acknowledges it (see module docstring).

        Raises LinkError when no state acknowledges it in time, or at once when this
        client disarms or e-stops the robot while it waits.
        """
        if self.config.auto_arm and self._cmd_seq == 0 and not (self._status and self._status.armed):
            self.arm()
        self._cmd_seq += 1
        seq, stops = self._cmd_seq, self._stops
        t0 = time.monotonic()
        self._cmd_pub.put(p.pack_cmd(seq, cmd))
        with self._cond:
            done = self._cond.wait_for(lambda: self._acked(seq) or self._stops != stops, self.config.ack_timeout_s)
            if not done:
                self._raise_unacked(seq, stops, t0)
            if not self._acked(seq):
                raise LinkError("the exchange ended: this client disarmed or e-stopped the robot")
            assert self._state is not None
            self._rtt_ms = 1000.0 * (time.monotonic() - t0)
            self._returned_state_seq = self._state.seq
            return self._state.state

    def _acked(self, seq: int) -> bool:
        s = self._state
        if s is None or s.last_cmd_seq < seq or s.seq <= self._returned_state_seq:
            return False
        return self.kind != "sim" or (self._truth is not None and self._truth.tick >= s.state.tick)

    def _raise_unacked(self, seq: int, stops: int, t0: float) -> None:
        wait_s = self.config.state_timeout_s - self.config.ack_timeout_s
        self._cond.wait_for(lambda: self._acked(seq) or self._stops != stops, max(wait_s, 0.0))
        if self._acked(seq) or self._stops != stops:
            return
        if self._state is None or self._state_rx_s < t0:
            raise LinkError(f"no state from the bridge within {self.config.state_timeout_s:g} s")
        if not self.may_drive:
            self._refused["cmd"] = self._refused.get("cmd", 0) + 1
            raise LinkError("cmd: refused by the link's access control (this certificate's role may not command)")
        st = self._status.as_dict() if self._status else {}
        raise LinkError(
            f"the bridge is not accepting commands (mode {st.get('mode')}, armed {st.get('armed')}, "
            f"e-stopped {st.get('estopped')})"
        )

    # -- sim-only extras ------------------------------------------------------------------
    @property
    def may_drive(self) -> bool:
        """Whether this client's certificate role may arm, command and change a sim (always on a plain link)."""
        tls = self.config.link.tls
        return tls is None or tls.role in FULL_ROLES

    @property
    def sim_extras(self) -> ZenohRobot | None:
        """This robot's `SimExtras` when the bridge serves a simulation (and this client may change it, not a
        viewer), None for a real robot."""
        return self if self.kind == "sim" and self.may_drive else None

    def _sim(self, name: str, request: dict) -> dict:
        if self.kind != "sim":
            raise LinkError(f"{name}: the robot behind this bridge is {self.kind!r}; sim extras only exist in a sim")
        return json.loads(self._query(f"{self.keys['sim']}/{name}", json.dumps(request)))

    def reset(self, at: tuple[float, float, float] | None = None) -> RobotState:
        """Put the sim back to the stand keyframe without payload (standing at `at` = (x [m], y [m], yaw [rad])
        when given); its clock waits for the next command."""
        self._sim("reset", {} if at is None else {"at": [float(v) for v in at]})
        with self._cond:
            self._state = self._truth = None
            self._returned_state_seq = 0
            fresh = self._cond.wait_for(
                lambda: (
                    self._state is not None
                    and self._state.state.tick == 0
                    and self._truth is not None
                    and self._truth.tick == 0
                ),
                self.config.state_timeout_s,
            )
            if not fresh:
                raise LinkError("no state from the bridge after the sim reset")
            assert self._state is not None
            return self._state.state

    def set_payload(self, payload: Payload) -> None:
        """Put `payload` on the simulated robot (sim bridge only)."""
        self._sim(
            "payload", {"mass_kg": payload.mass_kg, "offset_m": list(payload.offset_m), "size_m": list(payload.size_m)}
        )

    def add_push(self, push: Push) -> None:
        """Schedule `push` in the bridge's simulation time (sim bridge only)."""
        self._sim(
            "push",
            {
                "force_n": list(push.force_n),
                "start_s": push.start_s,
                "duration_s": push.duration_s,
                "point": push.point,
                "wave_hz": push.wave_hz,
            },
        )

    def set_world(self, world: WorldConfig) -> None:
        """Refused: a sim bridge's world is set where it runs (`a1studio bridge --sim --world ...`)."""
        raise RuntimeError(
            "set_world: a sim bridge's world is its own; start it with a1studio bridge --sim --world NAME|PATH"
        )

    def true_pose(self) -> TruePose:
        """The latest ground truth the sim bridge published."""
        with self._cond:
            if self.kind != "sim" or self._truth is None:
                raise LinkError("true_pose: no ground truth (only a sim bridge publishes it)")
            t = self._truth
            return TruePose(t.pos_m.copy(), t.quat_wxyz.copy(), t.linvel_mps.copy(), t.angvel_radps.copy())

    def true_pose_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The latest ground truth as the recorder reads it (see `SimExtras.true_pose_views`): the angular
        velocity is already in the world frame."""
        t = self.true_pose()
        return (np.concatenate((t.pos_m, t.quat_wxyz)), np.concatenate((t.linvel_mps, t.angvel_radps)), _IDENTITY_3)

    def ground_height_m(self, point_m: np.ndarray) -> float:
        """Terrain height [m] below a world point: the bridge's own ray cast under the trunk, or a query."""
        with self._cond:
            t = self._truth
        if t is not None and np.allclose(np.asarray(point_m)[:2], t.pos_m[:2], atol=1e-9):
            return t.ground_z_m  # the bridge ray-casts below the trunk every tick
        return float(self._sim("ground", {"point_m": [float(x) for x in point_m]})["height_m"])

    def remote(self) -> RemoteState | None:
        """The robot's wireless remote, if the bridge published it within `STALE_AFTER_S`."""
        with self._cond:
            if self._remote is None or time.monotonic() - self._remote_rx_s > STALE_AFTER_S:
                return None
            return self._remote.remote

    # -- for the page -----------------------------------------------------------------------
    def link_status(self) -> dict:
        """The link's health for the page: state (connected / stale / lost), rtt_ms, the bridge's command age, mode
        and flags, whether the robot is lost and the last trip."""
        with self._cond:
            age_s = time.monotonic() - self._state_rx_s if self._state is not None else float("inf")
            if not self._bridge_alive or age_s > LOST_AFTER_S:
                link = "lost"
            elif age_s > STALE_AFTER_S:
                link = "stale"
            else:
                link = "connected"
            st = self._status.as_dict() if self._status else {}
            return {
                "state": link,
                "rtt_ms": self._rtt_ms,
                "cmd_age_ms": st.get("cmd_age_ms"),
                "mode": st.get("mode"),
                "armed": st.get("armed"),
                "estopped": st.get("estopped"),
                "robot_lost": st.get("robot_lost"),
                "last_trip": st.get("last_trip"),
                "kind": self.kind,
                "link_security": st.get("link_security"),
                "refused": dict(self._refused),
            }

    def close(self) -> None:
        """Undeclare everything and close the zenoh session."""
        try:
            for entity in reversed(self._entities):
                entity.undeclare()
        finally:
            self._session.close()


@contextlib.contextmanager
def open_zenoh_robot(
    connect: list[str],
    listen: list[str],
    robot_id: str,
    *,
    reset_sim: bool = True,
    auto_arm: bool = False,
    mode: str = "peer",
    tls: TlsConfig | None = None,
) -> Iterator[ZenohRobot]:
    """Connect, reset a sim bridge, and disarm on exit. `auto_arm` arms on the first command:
    for scripted runs that are an explicit request (scenarios, benchmarks), never for the studio. `tls`: a secure
    link (a viewer's certificate neither resets the sim nor disarms: it may not)."""
    if not connect and not listen:
        raise ValueError("--robot zenoh: give the bridge's endpoint with --connect (e.g. tcp/127.0.0.1:7447)")
    link = LinkConfig(connect=list(connect), listen=list(listen), mode=mode, tls=tls)
    robot = ZenohRobot(ClientConfig(robot_id=robot_id, link=link, auto_arm=auto_arm))
    try:
        if reset_sim and robot.may_drive and robot.kind == "sim":
            robot.reset()
        else:
            robot.read_state()
        yield robot
    finally:
        try:
            if robot.may_drive:
                robot.disarm()
        except LinkError:
            pass  # the bridge is gone: its watchdog has already stopped the robot
        finally:
            robot.close()
