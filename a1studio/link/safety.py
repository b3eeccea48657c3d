"""The bridge's command gate, watchdog and robot limits: a pure state machine, no I/O.

Time is whatever clock the caller passes in (`now_s`, seconds).
Modes: passive (zero torque), damping (q_des = q, kp = 0, kd = `damping_kd`),
active (the latest accepted command, clipped). Flags: armed, e-stopped (latched).

* The bridge starts disarmed and passive. `arm()` clears a latched e-stop,
  opens a fresh sequence window and holds damping until the first command;
  it is refused (returns the reason) while the robot is lost.
* A command is accepted only when it unpacks (right magic, version, type,
  size, finite values), its seq is above the last accepted one since arming,
  the gate is armed and not e-stopped (checked in this order: format,
  e-stop, armed, seq). Everything else is counted by cause in
  `rejected`, never raised.
* Accepted targets are clipped: q_des to the A1 joint limits, tau_ff to
  +-33.5 N m, kp to [0, kp_max], kd to [0, kd_max], dq_des to +-dq_max
  (`clipped` counts commands that needed it; q_des counts only where kp > 0).
* Ramp: each time the gate goes active from damping or passive (after
  arming, or when commands resume after a stale trip), kp and q_des are
  blended in over `ramp_s`: kp * r and q0 + r (q_des - q0), r going from 0 to
  1, q0 the joint angles when the ramp started.
* Watchdog: active with no accepted command for min(stale_ms, the command's
  ttl_ms) -> damping (a "stale" trip; commands that resume recover active).
  Damping for `passive_after_ms` with no command -> passive and disarmed.
  The controller's liveliness lost -> damping at once, disarmed (a
  "liveliness" trip). E-stop (from the link, or the robot's own remote,
  "remote_estop") -> damping, disarmed, latched until `arm()`.
* Robot limits (`limits.LimitMonitor`: robot lost, power, joint velocity,
  torque, tilt, motor temperature): while armed, a breach -> damping and
  disarmed, a trip with the breach's cause, value and joint.

Every trip is counted per cause (`TRIP_CAUSES`) and remembered as the last trip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from a1studio.link import protocol as p
from a1studio.link.limits import Breach, LimitConfig, LimitMonitor, RobotReading
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, TORQUE_LIMIT_NM, JointCommand


@dataclass(frozen=True)
class SafetyConfig:
    """The watchdog's times [ms], the damping gain, the clipping limits, the ramp [s] and the robot limits."""

    stale_ms: float = 50.0
    passive_after_ms: float = 1000.0
    damping_kd: float = 1.5  # N m s/rad
    kp_max: float = 200.0  # N m/rad
    kd_max: float = 10.0  # N m s/rad
    dq_max_radps: float = 21.0
    ramp_s: float = 0.5
    limits: LimitConfig = field(default_factory=LimitConfig)

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if not (1.0 <= self.stale_ms <= 1000.0):
            raise ValueError(f"--stale-ms: expected 1 to 1000 ms, got {self.stale_ms}")
        if not (0.0 <= self.passive_after_ms <= 60000.0):
            raise ValueError(f"--passive-after-ms: expected 0 to 60000 ms, got {self.passive_after_ms}")
        if not (0.0 <= self.ramp_s <= 10.0):
            raise ValueError(f"--ramp-s: expected 0 to 10 s, got {self.ramp_s}")
        self.limits.validate()


@dataclass
class Counters:
    """Accepted, clipped and rejected (by cause) commands, and trips by cause."""

    accepted: int = 0
    clipped: int = 0
    trips: dict[str, int] = field(default_factory=lambda: dict.fromkeys(p.TRIP_CAUSES[1:], 0))
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(p.REJECT_CAUSES, 0))


@dataclass(frozen=True)
class Trip:
    """The last trip: cause (`TRIP_CAUSES`), the command age then [ms], the measured value
    (unit by cause, see `protocol.TRIP_UNITS`; NaN when the cause has none) and the joint (-1: none)."""

    cause: str = "none"
    cmd_age_ms: float = 0.0
    value: float = math.nan
    joint: int = -1


class SafetyGate:
    """The command gate, watchdog, ramp and robot limits (see module docstring)."""

    def __init__(self, config: SafetyConfig = SafetyConfig()):
        config.validate()
        self.config = config
        self.mode = p.MODE_PASSIVE
        self.armed = False
        self.estopped = False
        self.controller_alive = False
        self.counters = Counters()
        self.last_cmd_seq = 0
        self.last_trip = Trip()
        self.monitor = LimitMonitor(config.limits)
        self._command = JointCommand()
        self._limit_s = config.stale_ms / 1000.0
        self._last_valid_s: float | None = None
        self._damping_since_s = 0.0
        self._ramp_start_s: float | None = None  # set when going active; q0 taken at the next update
        self._ramp_q0: np.ndarray | None = None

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
        limit_ms = min(self.config.stale_ms, msg.ttl_ms) if msg.ttl_ms else self.config.stale_ms
        self._limit_s = limit_ms / 1000.0
        self._last_valid_s = now_s
        self._enter(msg.mode, now_s)
        return True

    def arm(self, now_s: float) -> str:
        """Arm (clears a latched e-stop); returns "" or why arming is refused."""
        if self.monitor.robot_lost(now_s):
            age_s = self.monitor.robot_age_s(now_s)
            heard = f"for {1000.0 * age_s:.0f} ms" if math.isfinite(age_s) else "yet"
            return f"cannot arm: robot_lost (no valid datagram from the robot {heard})"
        self.estopped = False
        self.armed = True
        self.last_cmd_seq = 0
        self._last_valid_s = None
        self._enter(p.MODE_DAMPING, now_s)
        self._damping_since_s = now_s  # arming restarts the wait for a first command, even from damping
        return ""

    def disarm(self, now_s: float) -> None:
        """Stop accepting commands: damping."""
        self.armed = False
        self._enter(p.MODE_DAMPING, now_s)

    def estop(self, now_s: float, cause: str = "estop") -> None:
        """Latch an e-stop; `cause` is "estop" (from the link) or "remote_estop" (the robot's remote)."""
        self.estopped = True
        self._stop(cause, now_s)

    def controller_presence(self, alive: bool, now_s: float) -> None:
        """The controller's liveliness token appeared (True) or disappeared (False)."""
        was_alive, self.controller_alive = self.controller_alive, alive
        if was_alive and not alive and self.armed:
            self._stop("liveliness", now_s)

    def update(self, now_s: float, reading: RobotReading) -> JointCommand:
        """Run the limits and the watchdog on the latest reading; return the command the motors apply."""
        breach = self.monitor.check(now_s, reading)
        if breach is not None and self.armed:
            self._stop(breach.cause, now_s, breach)
        if self.mode == p.MODE_ACTIVE and self.cmd_age_s(now_s) > self._limit_s:
            self._trip("stale", now_s)
            self._enter(p.MODE_DAMPING, now_s)
        if (
            self.mode == p.MODE_DAMPING
            and now_s - self._damping_since_s > self.config.passive_after_ms / 1000.0
            and self.cmd_age_s(now_s) > self.config.passive_after_ms / 1000.0
        ):
            self.armed = False
            self._enter(p.MODE_PASSIVE, now_s)
        if self.mode == p.MODE_ACTIVE:
            return self._ramped(now_s, reading.q_rad)
        if self.mode == p.MODE_DAMPING:
            return JointCommand.damping(reading.q_rad, self.config.damping_kd)
        return JointCommand(q_des_rad=np.array(reading.q_rad, dtype=float))

    # -- views -------------------------------------------------------------------
    def cmd_age_s(self, now_s: float) -> float:
        """Seconds since the last accepted command (inf before any)."""
        return float("inf") if self._last_valid_s is None else now_s - self._last_valid_s

    def status(self, seq: int, tick: int, now_s: float, overruns: int = 0) -> p.StatusMsg:
        """The status message for the bridge to publish."""
        c, t = self.counters, self.last_trip
        return p.StatusMsg(
            seq=seq,
            mode=self.mode,
            armed=self.armed,
            estopped=self.estopped,
            controller_alive=self.controller_alive,
            robot_lost=self.monitor.robot_lost(now_s),
            tick=tick,
            last_cmd_seq=self.last_cmd_seq,
            cmd_age_ms=1000.0 * self.cmd_age_s(now_s),
            robot_age_ms=1000.0 * self.monitor.robot_age_s(now_s),
            accepted=c.accepted,
            clipped=c.clipped,
            overruns=overruns,
            trips=dict(c.trips),
            rejected=dict(c.rejected),
            last_trip=t.cause,
            last_trip_cmd_age_ms=t.cmd_age_ms,
            last_trip_value=t.value,
            last_trip_joint=t.joint,
        )

    # -- internals -----------------------------------------------------------------
    def _reject(self, cause: str) -> bool:
        self.counters.rejected[cause] += 1
        return False

    def _stop(self, cause: str, now_s: float, breach: Breach | None = None) -> None:
        self.armed = False
        self._trip(cause, now_s, breach)
        self._enter(p.MODE_DAMPING, now_s)

    def _trip(self, cause: str, now_s: float, breach: Breach | None = None) -> None:
        self.counters.trips[cause] += 1
        age_s = self.cmd_age_s(now_s)
        age_ms = 1000.0 * age_s if math.isfinite(age_s) else 0.0
        if breach is not None:
            self.last_trip = Trip(cause, age_ms, breach.value, breach.joint)
        else:
            self.last_trip = Trip(cause, age_ms, age_ms if cause == "stale" else math.nan)

    def _enter(self, mode: int, now_s: float) -> None:
        if mode == p.MODE_DAMPING and self.mode != p.MODE_DAMPING:
            self._damping_since_s = now_s
        if mode == p.MODE_ACTIVE and self.mode != p.MODE_ACTIVE:
            self._ramp_start_s, self._ramp_q0 = now_s, None
        self.mode = mode

    def _ramped(self, now_s: float, q_rad: np.ndarray) -> JointCommand:
        """The active command with kp and q_des blended in after going active (see module docstring)."""
        if self._ramp_start_s is None:
            return self._command
        if self._ramp_q0 is None:
            self._ramp_q0 = np.array(q_rad, dtype=float)
        r = (now_s - self._ramp_start_s) / self.config.ramp_s if self.config.ramp_s > 0 else 1.0
        if r >= 1.0:
            self._ramp_start_s = self._ramp_q0 = None
            return self._command
        r = max(r, 0.0)
        cmd = self._command
        return JointCommand(
            q_des_rad=self._ramp_q0 + r * (cmd.q_des_rad - self._ramp_q0),
            dq_des_radps=cmd.dq_des_radps,
            kp_nm_per_rad=r * cmd.kp_nm_per_rad,
            kd_nms_per_rad=cmd.kd_nms_per_rad,
            tau_ff_nm=cmd.tau_ff_nm,
        )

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
            not np.array_equal(a, b)
            for a, b in zip(
                (cmd.dq_des_radps, cmd.kp_nm_per_rad, cmd.kd_nms_per_rad, cmd.tau_ff_nm),
                (clipped.dq_des_radps, clipped.kp_nm_per_rad, clipped.kd_nms_per_rad, clipped.tau_ff_nm),
                strict=True,
            )
        )
        return clipped, changed
