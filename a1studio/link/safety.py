"""The bridge's command gate and watchdog: a pure state machine, no I/O.

Time is whatever monotonic clock the caller passes in (`now_s`, seconds).
Modes: passive (zero torque), damping (q_des = q, kp = 0, kd = `damping_kd`),
active (the latest accepted command, clipped). Flags: armed, e-stopped (latched).

* The bridge starts disarmed and passive. `arm()` clears a latched e-stop,
  opens a fresh sequence window and holds damping until the first command.
* A command is accepted only when it unpacks (right magic, version, type,
  size, finite values), its seq is above the last accepted one since arming,
  the gate is armed and not e-stopped (checked in this order: format,
  e-stop, armed, seq). Everything else is counted by cause in
  `rejected`, never raised.
* Accepted targets are clipped: q_des to the A1 joint limits, tau_ff to
  +-33.5 N m, kp to [0, kp_max], kd to [0, kd_max], dq_des to +-dq_max
  (`clipped` counts commands that needed it; q_des counts only where kp > 0).
* Watchdog: active with no accepted command for min(stale_ms, the command's
  ttl_ms) -> damping (a "stale" trip; commands that resume recover active).
  Damping for `passive_after_ms` with no command -> passive and disarmed.
  The controller's liveliness lost -> damping at once, disarmed (a
  "liveliness" trip). E-stop -> damping, disarmed, latched until `arm()`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1studio.link import protocol as p
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM, JointCommand


@dataclass(frozen=True)
class SafetyConfig:
    """The watchdog's times [ms], the damping gain and the clipping limits of accepted commands."""
    stale_ms: float = 50.0
    passive_after_ms: float = 1000.0
    damping_kd: float = 1.5  # N m s/rad
    kp_max: float = 200.0  # N m/rad
    kd_max: float = 10.0  # N m s/rad
    dq_max_radps: float = 21.0

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if not (1.0 <= self.stale_ms <= 1000.0):
            raise ValueError(f"--stale-ms: expected 1 to 1000 ms, got {self.stale_ms}")
        if not (0.0 <= self.passive_after_ms <= 60000.0):
            raise ValueError(f"--passive-after-ms: expected 0 to 60000 ms, got {self.passive_after_ms}")


@dataclass
class Counters:
    """Accepted, clipped and rejected (by cause) commands and watchdog trips."""
    accepted: int = 0
    clipped: int = 0
    stale_trips: int = 0
    liveliness_trips: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(p.REJECT_CAUSES, 0))


class SafetyGate:
    """The command gate and watchdog (see module docstring)."""
    def __init__(self, config: SafetyConfig = SafetyConfig()):
        config.validate()
        self.config = config
        self.mode = p.MODE_PASSIVE
        self.armed = False
        self.estopped = False
        self.controller_alive = False
        self.counters = Counters()
        self.last_cmd_seq = 0
        self.last_trip = "none"
        self.last_trip_cmd_age_ms = 0.0
        self._command = JointCommand()
        self._cmd_mode = p.MODE_PASSIVE
        self._limit_s = config.stale_ms / 1000.0
        self._last_valid_s: float | None = None
        self._damping_since_s = 0.0

    # -- events ----------------------------------------------------------------
    def submit(self, data: bytes, now_s: float) -> bool:
        """Offer the raw bytes of one `cmd` message; True when accepted."""
        try:
            msg = p.unpack_cmd(data)
        except p.ProtocolError as err:
            return self._reject(err.cause)
        if self.estopped:
            return self._reject("estopped")
        if not self.armed:
            return self._reject("disarmed")
        if msg.seq <= self.last_cmd_seq:
            return self._reject("replay")
        self.last_cmd_seq = msg.seq
        self._command, clipped = self._clip(msg.command)
        self.counters.accepted += 1
        self.counters.clipped += clipped
        self._cmd_mode = msg.mode
        limit_ms = min(self.config.stale_ms, msg.ttl_ms) if msg.ttl_ms else self.config.stale_ms
        self._limit_s = limit_ms / 1000.0
        self._last_valid_s = now_s
        self._enter(msg.mode, now_s)
        return True

    def arm(self, now_s: float) -> None:
        """Accept commands again (clears a latched e-stop); damping until the first one."""
        self.estopped = False
        self.armed = True
        self.last_cmd_seq = 0
        self._last_valid_s = None
        self._enter(p.MODE_DAMPING, now_s)
        self._damping_since_s = now_s  # arming restarts the wait for a first command, even from damping

    def disarm(self, now_s: float) -> None:
        """Stop accepting commands: damping."""
        self.armed = False
        self._enter(p.MODE_DAMPING, now_s)

    def estop(self, now_s: float) -> None:
        """Latch the e-stop: damping, disarmed, until `arm`."""
        self.estopped = True
        self.armed = False
        self._trip("estop", now_s)
        self._enter(p.MODE_DAMPING, now_s)

    def controller_presence(self, alive: bool, now_s: float) -> None:
        """The controller's liveliness token appeared (True) or disappeared (False)."""
        was_alive, self.controller_alive = self.controller_alive, alive
        if was_alive and not alive and self.armed:
            self.armed = False
            self.counters.liveliness_trips += 1
            self._trip("liveliness", now_s)
            self._enter(p.MODE_DAMPING, now_s)

    def update(self, now_s: float, q_rad: np.ndarray) -> JointCommand:
        """Run the watchdog and return the command the motors apply this tick."""
        if self.mode == p.MODE_ACTIVE and self.cmd_age_s(now_s) > self._limit_s:
            self.counters.stale_trips += 1
            self._trip("stale", now_s)
            self._enter(p.MODE_DAMPING, now_s)
        if self.mode == p.MODE_DAMPING and now_s - self._damping_since_s > self.config.passive_after_ms / 1000.0 \
                and self.cmd_age_s(now_s) > self.config.passive_after_ms / 1000.0:
            self.armed = False
            self._enter(p.MODE_PASSIVE, now_s)
        if self.mode == p.MODE_ACTIVE:
            return self._command
        if self.mode == p.MODE_DAMPING:
            return JointCommand.damping(q_rad, self.config.damping_kd)
        return JointCommand(q_des_rad=np.array(q_rad, dtype=float))

    # -- views -------------------------------------------------------------------
    def cmd_age_s(self, now_s: float) -> float:
        """Seconds since the last accepted command (inf before any)."""
        return float("inf") if self._last_valid_s is None else now_s - self._last_valid_s

    def status(self, seq: int, tick: int, now_s: float, overruns: int = 0) -> p.StatusMsg:
        """The status message for the bridge to publish."""
        c = self.counters
        return p.StatusMsg(seq=seq, mode=self.mode, armed=self.armed, estopped=self.estopped,
                           controller_alive=self.controller_alive, tick=tick, last_cmd_seq=self.last_cmd_seq,
                           cmd_age_ms=1000.0 * self.cmd_age_s(now_s), accepted=c.accepted, clipped=c.clipped,
                           stale_trips=c.stale_trips, liveliness_trips=c.liveliness_trips, overruns=overruns,
                           rejected=dict(c.rejected), last_trip=self.last_trip,
                           last_trip_cmd_age_ms=self.last_trip_cmd_age_ms)

    # -- internals -----------------------------------------------------------------
    def _reject(self, cause: str) -> bool:
        self.counters.rejected[cause] += 1
        return False

    def _trip(self, cause: str, now_s: float) -> None:
        self.last_trip = cause
        age_s = self.cmd_age_s(now_s)
        self.last_trip_cmd_age_ms = 1000.0 * age_s if age_s != float("inf") else 0.0

    def _enter(self, mode: int, now_s: float) -> None:
        if mode == p.MODE_DAMPING and self.mode != p.MODE_DAMPING:
            self._damping_since_s = now_s
        self.mode = mode

    def _clip(self, cmd: JointCommand) -> tuple[JointCommand, bool]:
        c = self.config
        clipped = JointCommand(
            q_des_rad=np.clip(cmd.q_des_rad, JOINT_LOWER_RAD, JOINT_UPPER_RAD),
            dq_des_radps=np.clip(cmd.dq_des_radps, -c.dq_max_radps, c.dq_max_radps),
            kp_nm_per_rad=np.clip(cmd.kp_nm_per_rad, 0.0, c.kp_max),
            kd_nms_per_rad=np.clip(cmd.kd_nms_per_rad, 0.0, c.kd_max),
            tau_ff_nm=np.clip(cmd.tau_ff_nm, -TORQUE_LIMIT_NM, TORQUE_LIMIT_NM),
        )
        held = cmd.kp_nm_per_rad > 0  # q_des only matters where kp pulls towards it
        changed = not np.array_equal(cmd.q_des_rad[held], clipped.q_des_rad[held]) or any(
            not np.array_equal(a, b) for a, b in zip(
                (cmd.dq_des_radps, cmd.kp_nm_per_rad, cmd.kd_nms_per_rad, cmd.tau_ff_nm),
                (clipped.dq_des_radps, clipped.kp_nm_per_rad, clipped.kd_nms_per_rad, clipped.tau_ff_nm), strict=True))
        return clipped, changed
