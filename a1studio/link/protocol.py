"""Wire format of the A1 zenoh link: fixed little-endian `struct` layouts.

Key expressions, all under ``a1studio/<robot_id>/``:

====================  ==================  ===========================================
key                   direction           payload
====================  ==================  ===========================================
``state``             robot -> ctrl       StateMsg, 1 kHz
``cmd``               ctrl -> robot       CmdMsg
``estop``             anyone -> robot     EstopMsg (latches; any payload latches)
``status``            robot -> anyone     StatusMsg, 10 Hz
``info``              queryable           JSON (kind, protocol version, limits)
``arm``               queryable           ArmMsg -> StatusMsg
``alive/bridge``      liveliness token    the bridge is up
``alive/controller``  liveliness token    a controller is up
``sim/*``             sim bridge only     truth (TruthMsg, 1 kHz); payload, push, reset, ground (JSON queryables)
====================  ==================  ===========================================

Every message starts with the same 12-byte header ``<2sBBQ``: magic ``b"A1"``,
protocol version (`VERSION`), message type, sequence number (uint64, counts up
per sender). Bodies (after the header, no padding):

* state  ``<QdQ`` tick, robot time [s], seq of the last command applied, then
  float32 arrays: q [rad] x12, dq [rad/s] x12, tau_est [N m] x12, IMU quaternion
  body->world wxyz x4, gyro [rad/s] body x3, accelerometer (specific force)
  [m/s^2] body x3, foot force [N] x4.
* cmd    ``<BH`` mode (0 passive, 1 damping, 2 active), time to live [ms]
  (0 = the bridge's own limit), then float32 arrays x12 each: q_des [rad],
  dq_des [rad/s], kp [N m/rad], kd [N m s/rad], tau_ff [N m].
* status ``<BBQQf`` mode, flags (bit0 armed, bit1 e-stopped, bit2 controller
  alive), tick, last accepted command seq, command age [ms] (inf before the first); then uint32
  counters: accepted, clipped, stale trips, liveliness trips, overruns, then one
  per `REJECT_CAUSES`; then ``<Bf`` last trip cause (index in `TRIP_CAUSES`, 0 none)
  and the command age at that trip [ms].
* estop  ``<B`` source (0 unknown, 1 cli, 2 ui, 3 client api).
* arm    ``<B`` 1 arm (clears a latched e-stop), 0 disarm (-> damping).
* truth  ``<Q14d`` (sim only) tick, trunk position [m] x3, quaternion wxyz x4,
  linear velocity [m/s] x3, angular velocity [rad/s] x3 (world), ground height [m].

Joint order is Unitree's: FR, FL, RR, RL x (hip, thigh, calf).
`unpack_*` raise `ProtocolError` with a `cause` (one of `REJECT_CAUSES`) on
anything that is not exactly a well-formed message of the expected type.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

from a1studio.robot import JointCommand, RobotState

MAGIC = b"A1"
VERSION = 1
MAX_MESSAGE_BYTES = 1024  # anything larger is rejected before it is looked at

HEADER = struct.Struct("<2sBBQ")
STATE_BODY = struct.Struct("<QdQ" + "f" * 50)
CMD_BODY = struct.Struct("<BH" + "f" * 60)
REJECT_CAUSES = ("malformed", "version", "type", "size", "non_finite", "replay", "disarmed", "estopped")
TRIP_CAUSES = ("none", "stale", "liveliness", "estop", "passive")
STATUS_BODY = struct.Struct("<BBQQf" + "I" * (5 + len(REJECT_CAUSES)) + "Bf")
ESTOP_BODY = struct.Struct("<B")
ARM_BODY = struct.Struct("<B")

MSG_STATE, MSG_CMD, MSG_STATUS, MSG_ESTOP, MSG_ARM = 1, 2, 3, 4, 5
MODES = ("passive", "damping", "active")
MODE_PASSIVE, MODE_DAMPING, MODE_ACTIVE = 0, 1, 2
ESTOP_SOURCES = ("unknown", "cli", "ui", "client")


class ProtocolError(ValueError):
    """A message that is not what it claims to be; `cause` is one of REJECT_CAUSES."""

    def __init__(self, cause: str, message: str):
        super().__init__(f"{cause}: {message}")
        self.cause = cause


def keys(robot_id: str) -> dict[str, str]:
    """All key expressions of one robot."""
    if not robot_id or any(c in robot_id for c in "/*$?#"):
        raise ValueError(f"--robot-id: expected a plain name without / * $ ? #, got {robot_id!r}")
    base = f"a1studio/{robot_id}"
    names = ("state", "cmd", "estop", "status", "info", "arm", "alive/bridge", "alive/controller")
    return {name: f"{base}/{name}" for name in names} | {"sim": f"{base}/sim"}


def _pack(msg_type: int, seq: int, body: bytes) -> bytes:
    return HEADER.pack(MAGIC, VERSION, msg_type, seq) + body


def _unpack_header(data: bytes, msg_type: int, body: struct.Struct) -> tuple[int, tuple]:
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError("size", f"{len(data)} bytes is over the {MAX_MESSAGE_BYTES}-byte limit")
    if len(data) < HEADER.size:
        raise ProtocolError("malformed", f"{len(data)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, got_type, seq = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError("malformed", f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise ProtocolError("version", f"protocol version {version}, this build speaks {VERSION}")
    if got_type != msg_type:
        raise ProtocolError("type", f"message type {got_type}, expected {msg_type}")
    expected = HEADER.size + body.size
    if len(data) != expected:
        raise ProtocolError("size", f"{len(data)} bytes, a type-{msg_type} message has {expected}")
    return seq, body.unpack_from(data, HEADER.size)


def _finite(values: tuple, what: str) -> None:
    if not all(math.isfinite(v) for v in values):
        raise ProtocolError("non_finite", f"{what} holds NaN or infinity")


# -- state ---------------------------------------------------------------------
@dataclass(frozen=True)
class StateMsg:
    """A state message: sequence number, the robot's state, the last command it applied."""
    seq: int
    state: RobotState
    last_cmd_seq: int


def pack_state(seq: int, state: RobotState, last_cmd_seq: int) -> bytes:
    """Bytes of a state message."""
    arrays = np.concatenate([state.q_rad, state.dq_radps, state.tau_est_nm, state.quat_wxyz,
                             state.gyro_radps, state.acc_mps2, state.foot_force_n])
    return _pack(MSG_STATE, seq, STATE_BODY.pack(state.tick, state.time_s, last_cmd_seq, *arrays.tolist()))


def unpack_state(data: bytes) -> StateMsg:
    """The state message in `data`; raises ProtocolError (with its cause) for anything else."""
    seq, fields = _unpack_header(data, MSG_STATE, STATE_BODY)
    tick, time_s, last_cmd_seq = fields[:3]
    _finite(fields[1:], "state")
    a = np.array(fields[3:], dtype=float)
    state = RobotState(time_s=time_s, tick=tick, q_rad=a[0:12], dq_radps=a[12:24], tau_est_nm=a[24:36],
                       quat_wxyz=a[36:40], gyro_radps=a[40:43], acc_mps2=a[43:46], foot_force_n=a[46:50])
    return StateMsg(seq, state, last_cmd_seq)


# -- cmd -----------------------------------------------------------------------
@dataclass(frozen=True)
class CmdMsg:
    """A command message: sequence number, mode, time to live [ms] (0: the bridge's default) and the joint command."""
    seq: int
    mode: int
    ttl_ms: int
    command: JointCommand


def pack_cmd(seq: int, command: JointCommand, mode: int = MODE_ACTIVE, ttl_ms: int = 0) -> bytes:
    """Bytes of a command message."""
    arrays = np.concatenate([command.q_des_rad, command.dq_des_radps, command.kp_nm_per_rad,
                             command.kd_nms_per_rad, command.tau_ff_nm])
    return _pack(MSG_CMD, seq, CMD_BODY.pack(mode, ttl_ms, *arrays.tolist()))


def unpack_cmd(data: bytes) -> CmdMsg:
    """The command message in `data`; raises ProtocolError (format, version, size, non-finite values)."""
    seq, fields = _unpack_header(data, MSG_CMD, CMD_BODY)
    mode, ttl_ms = fields[:2]
    if mode >= len(MODES):
        raise ProtocolError("malformed", f"mode {mode}, expected 0..{len(MODES) - 1}")
    _finite(fields[2:], "command")
    a = np.array(fields[2:], dtype=float)
    command = JointCommand(q_des_rad=a[0:12], dq_des_radps=a[12:24], kp_nm_per_rad=a[24:36],
                           kd_nms_per_rad=a[36:48], tau_ff_nm=a[48:60])
    return CmdMsg(seq, mode, ttl_ms, command)


# -- status --------------------------------------------------------------------
@dataclass(frozen=True)
class StatusMsg:
    """The bridge's status: mode, flags, command age [ms], counters and the last watchdog trip."""
    seq: int = 0
    mode: int = MODE_PASSIVE
    armed: bool = False
    estopped: bool = False
    controller_alive: bool = False
    tick: int = 0
    last_cmd_seq: int = 0
    cmd_age_ms: float = float("inf")
    accepted: int = 0
    clipped: int = 0
    stale_trips: int = 0
    liveliness_trips: int = 0
    overruns: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REJECT_CAUSES, 0))
    last_trip: str = "none"
    last_trip_cmd_age_ms: float = 0.0

    def as_dict(self) -> dict:
        """JSON-ready view (what `a1studio status --json` prints)."""
        age = self.cmd_age_ms if math.isfinite(self.cmd_age_ms) else None
        return {
            "mode": MODES[self.mode], "armed": self.armed, "estopped": self.estopped,
            "controller_alive": self.controller_alive, "tick": self.tick, "last_cmd_seq": self.last_cmd_seq,
            "cmd_age_ms": age, "accepted": self.accepted, "clipped": self.clipped,
            "watchdog_trips": self.stale_trips + self.liveliness_trips,
            "watchdog_trips_by_cause": {"stale": self.stale_trips, "liveliness": self.liveliness_trips},
            "overruns": self.overruns, "rejected": dict(self.rejected), "last_trip": self.last_trip,
            "last_trip_cmd_age_ms": self.last_trip_cmd_age_ms,
        }


def pack_status(status: StatusMsg) -> bytes:
    """Bytes of a status message."""
    flags = int(status.armed) | int(status.estopped) << 1 | int(status.controller_alive) << 2
    body = STATUS_BODY.pack(status.mode, flags, status.tick, status.last_cmd_seq, status.cmd_age_ms, status.accepted,
                            status.clipped, status.stale_trips, status.liveliness_trips, status.overruns,
                            *(status.rejected[c] for c in REJECT_CAUSES),
                            TRIP_CAUSES.index(status.last_trip), status.last_trip_cmd_age_ms)
    return _pack(MSG_STATUS, status.seq, body)


def unpack_status(data: bytes) -> StatusMsg:
    """The status message in `data`; raises ProtocolError."""
    seq, f = _unpack_header(data, MSG_STATUS, STATUS_BODY)
    mode, flags, tick, last_cmd_seq, age = f[:5]
    accepted, clipped, stale, live, overruns = f[5:10]
    n = len(REJECT_CAUSES)
    rejected = dict(zip(REJECT_CAUSES, f[10:10 + n], strict=True))
    trip, trip_age = f[10 + n:]
    if mode >= len(MODES) or trip >= len(TRIP_CAUSES):
        raise ProtocolError("malformed", f"status mode {mode} / trip cause {trip} out of range")
    if math.isnan(age) or not math.isfinite(trip_age):
        raise ProtocolError("non_finite", "status holds NaN")
    return StatusMsg(seq, mode, bool(flags & 1), bool(flags & 2), bool(flags & 4), tick, last_cmd_seq,
                     age, accepted, clipped, stale, live,
                     overruns, rejected, TRIP_CAUSES[trip], trip_age)


# -- estop and arm -------------------------------------------------------------
def pack_estop(seq: int, source: str = "unknown") -> bytes:
    """Bytes of an e-stop message from `source` (one of ESTOP_SOURCES)."""
    return _pack(MSG_ESTOP, seq, ESTOP_BODY.pack(ESTOP_SOURCES.index(source)))


def unpack_estop(data: bytes) -> str:
    """The source of a well-formed e-stop (the bridge latches on any payload anyway)."""
    _, (source,) = _unpack_header(data, MSG_ESTOP, ESTOP_BODY)
    if source >= len(ESTOP_SOURCES):
        raise ProtocolError("malformed", f"e-stop source {source} out of range")
    return ESTOP_SOURCES[source]


def pack_arm(seq: int, arm: bool) -> bytes:
    """Bytes of an arm (True) or disarm (False) request."""
    return _pack(MSG_ARM, seq, ARM_BODY.pack(int(arm)))


def unpack_arm(data: bytes) -> bool:
    """Whether `data` asks to arm (True) or disarm (False); raises ProtocolError."""
    _, (action,) = _unpack_header(data, MSG_ARM, ARM_BODY)
    if action > 1:
        raise ProtocolError("malformed", f"arm action {action}, expected 0 (disarm) or 1 (arm)")
    return bool(action)


# -- sim-only ground truth (``sim/truth``, never on a real robot) --------------
TRUTH_BODY = struct.Struct("<Q14d")
MSG_TRUTH = 6


@dataclass(frozen=True)
class TruthMsg:
    """Trunk pose in the world at robot `tick`: position [m], quaternion wxyz,
    linear velocity [m/s], angular velocity [rad/s] (world), terrain height
    below the trunk [m]."""

    seq: int
    tick: int
    pos_m: np.ndarray
    quat_wxyz: np.ndarray
    linvel_mps: np.ndarray
    angvel_radps: np.ndarray
    ground_z_m: float


def pack_truth(seq: int, tick: int, pos_m, quat_wxyz, linvel_mps, angvel_radps, ground_z_m: float) -> bytes:
    """Bytes of a ground-truth message (sim bridges): trunk pose and velocity, world frame, and the terrain height
    below [m]."""
    values = np.concatenate([pos_m, quat_wxyz, linvel_mps, angvel_radps, [ground_z_m]])
    return _pack(MSG_TRUTH, seq, TRUTH_BODY.pack(tick, *values.tolist()))


def unpack_truth(data: bytes) -> TruthMsg:
    """The ground-truth message in `data`; raises ProtocolError."""
    seq, fields = _unpack_header(data, MSG_TRUTH, TRUTH_BODY)
    _finite(fields[1:], "truth")
    a = np.array(fields[1:])
    return TruthMsg(seq, fields[0], a[0:3], a[3:7], a[7:10], a[10:13], float(a[13]))
