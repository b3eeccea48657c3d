"""Wire format of the A1 zenoh link: fixed little-endian `struct` layouts.

Key expressions, all under ``a1studio/<robot_id>/``:

====================  ==================  ===========================================
key                   direction           payload
====================  ==================  ===========================================
``state``             robot -> ctrl       StateMsg, at the control rate (500 Hz)
``cmd``               ctrl -> robot       CmdMsg
``estop``             anyone -> robot     EstopMsg (latches; any payload latches)
``status``            robot -> anyone     StatusMsg, 10 Hz
``remote``            robot -> anyone     RemoteMsg, 50 Hz (a robot with a wireless remote)
``info``              queryable           JSON (kind, protocol version, limits)
``arm``               queryable           ArmMsg -> StatusMsg (or an error: why not)
``alive/bridge``      liveliness token    the bridge is up
``alive/controller``  liveliness token    a controller is up
``sim/*``             sim bridge only     truth (TruthMsg, 1 kHz); payload, push, reset, ground (JSON queryables)
====================  ==================  ===========================================

Every message starts with the same 12-byte header ``<2sBBQ``: magic ``b"A1"``,
protocol version (`VERSION`), message type, sequence number (uint64, counts up
per sender). Bodies (after the header, no padding):

* state  ``<QdQIB`` tick, robot time [s], seq of the last command applied,
  the robot's own tick (u32, 0 for a sim), flags (bit0: foot force in newtons;
  when clear the feet are not calibrated and foot force is NaN), then float32
  arrays: q [rad] x12, dq [rad/s] x12, tau_est [N m] x12, IMU quaternion
  body->world wxyz x4, gyro [rad/s] body x3, accelerometer (specific force)
  [m/s^2] body x3, foot force [N] x4; then ``<4h`` raw foot sensor counts
  (0 for a sim).
* cmd    ``<BH`` mode (0 passive, 1 damping, 2 active), time to live [ms]
  (0 = the bridge's own limit), then float32 arrays x12 each: q_des [rad],
  dq_des [rad/s], kp [N m/rad], kd [N m s/rad], tau_ff [N m].
* status ``<BBQQff`` mode, flags (bit0 armed, bit1 e-stopped, bit2 controller
  alive, bit3 robot lost, bits 4-5 the link's security, index in
  `LINK_SECURITY`: plain on loopback, mutual TLS, plain beyond loopback),
  tick, last accepted command seq, command age [ms] (inf before the first),
  robot age [ms] (since the last fresh robot datagram;
  inf before the first); uint32 counters: accepted, clipped, overruns, then
  one per trip cause (`TRIP_CAUSES` without "none"), then one per
  `REJECT_CAUSES`; then ``<Bffb`` last trip cause (index in `TRIP_CAUSES`),
  the command age at that trip [ms], the measured value that tripped it (unit
  `TRIP_UNITS[cause]`, NaN if none) and its joint (-1 none); then ``<4I`` the
  robot link: robot tick, valid datagrams received, bad datagrams received
  (size or CRC), datagrams sent.
* remote ``<IH5f`` (robot tick, buttons held (bit i = `remote.BUTTONS[i]`),
  sticks lx, ly, rx, ry in [-1, 1], L2 trigger in [0, 1]).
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

from a1studio.link.remote import BUTTONS, RemoteState, buttons_mask
from a1studio.robot import JOINT_NAMES, JointCommand, RobotState

MAGIC = b"A1"
VERSION = 2
MAX_MESSAGE_BYTES = 1024  # anything larger is rejected before it is looked at

HEADER = struct.Struct("<2sBBQ")
STATE_BODY = struct.Struct("<QdQIB" + "f" * 50 + "4h")
CMD_BODY = struct.Struct("<BH" + "f" * 60)
REJECT_CAUSES = ("malformed", "version", "type", "size", "non_finite", "replay", "disarmed", "estopped")
TRIP_CAUSES = (
    "none",
    "stale",
    "liveliness",
    "estop",
    "remote_estop",
    "robot_lost",
    "power",
    "velocity",
    "torque",
    "tilt",
    "temperature",
)
TRIP_UNITS = {
    "stale": "ms",
    "robot_lost": "ms",
    "power": "W",
    "velocity": "rad/s",
    "torque": "N m",
    "tilt": "deg",
    "temperature": "degC",
}  # of `last_trip_value`; the other causes carry no value
STATUS_BODY = struct.Struct("<BBQQff" + "I" * (3 + len(TRIP_CAUSES) - 1 + len(REJECT_CAUSES)) + "Bffb" + "4I")
REMOTE_BODY = struct.Struct("<IH5f")
ESTOP_BODY = struct.Struct("<B")
ARM_BODY = struct.Struct("<B")

MSG_STATE, MSG_CMD, MSG_STATUS, MSG_ESTOP, MSG_ARM, MSG_TRUTH, MSG_REMOTE = 1, 2, 3, 4, 5, 6, 7
MODES = ("passive", "damping", "active")
MODE_PASSIVE, MODE_DAMPING, MODE_ACTIVE = 0, 1, 2
ESTOP_SOURCES = ("unknown", "cli", "ui", "client")
LINK_SECURITY = ("plain", "mtls", "insecure")  # as `config.LinkConfig.security`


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
    names = ("state", "cmd", "estop", "status", "remote", "info", "arm", "alive/bridge", "alive/controller")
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
    """`state.foot_force_n` is NaN when `feet_calibrated` is False; `foot_raw` are the sensor's counts."""

    seq: int
    state: RobotState
    last_cmd_seq: int
    robot_tick: int = 0
    feet_calibrated: bool = True
    foot_raw: tuple[int, int, int, int] = (0, 0, 0, 0)


def pack_state(
    seq: int,
    state: RobotState,
    last_cmd_seq: int,
    robot_tick: int = 0,
    feet_calibrated: bool = True,
    foot_raw=(0, 0, 0, 0),
) -> bytes:
    """Bytes of a state message."""
    arrays = np.concatenate(
        [
            state.q_rad,
            state.dq_radps,
            state.tau_est_nm,
            state.quat_wxyz,
            state.gyro_radps,
            state.acc_mps2,
            state.foot_force_n,
        ]
    )
    return _pack(
        MSG_STATE,
        seq,
        STATE_BODY.pack(
            state.tick, state.time_s, last_cmd_seq, robot_tick, int(feet_calibrated), *arrays.tolist(), *foot_raw
        ),
    )


def unpack_state(data: bytes) -> StateMsg:
    """The state message in `data`; raises ProtocolError (with its cause) for anything else."""
    seq, fields = _unpack_header(data, MSG_STATE, STATE_BODY)
    tick, time_s, last_cmd_seq, robot_tick, flags = fields[:5]
    calibrated = bool(flags & 1)
    _finite(fields[1:2] + fields[5 : 55 if calibrated else 51], "state")  # uncalibrated feet are NaN
    a = np.array(fields[5:55], dtype=float)
    state = RobotState(
        time_s=time_s,
        tick=tick,
        q_rad=a[0:12],
        dq_radps=a[12:24],
        tau_est_nm=a[24:36],
        quat_wxyz=a[36:40],
        gyro_radps=a[40:43],
        acc_mps2=a[43:46],
        foot_force_n=a[46:50],
    )
    return StateMsg(seq, state, last_cmd_seq, robot_tick, calibrated, tuple(fields[55:59]))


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
    arrays = np.concatenate(
        [command.q_des_rad, command.dq_des_radps, command.kp_nm_per_rad, command.kd_nms_per_rad, command.tau_ff_nm]
    )
    return _pack(MSG_CMD, seq, CMD_BODY.pack(mode, ttl_ms, *arrays.tolist()))


def unpack_cmd(data: bytes) -> CmdMsg:
    """The command message in `data`; raises ProtocolError (format, version, size, non-finite values)."""
    seq, fields = _unpack_header(data, MSG_CMD, CMD_BODY)
    mode, ttl_ms = fields[:2]
    if mode >= len(MODES):
        raise ProtocolError("malformed", f"mode {mode}, expected 0..{len(MODES) - 1}")
    _finite(fields[2:], "command")
    a = np.array(fields[2:], dtype=float)
    command = JointCommand(
        q_des_rad=a[0:12], dq_des_radps=a[12:24], kp_nm_per_rad=a[24:36], kd_nms_per_rad=a[36:48], tau_ff_nm=a[48:60]
    )
    return CmdMsg(seq, mode, ttl_ms, command)


# -- status --------------------------------------------------------------------
@dataclass(frozen=True)
class StatusMsg:
    """The bridge's status: mode, flags, ages [ms], counters, trips by cause, the last trip and the robot link."""

    seq: int = 0
    mode: int = MODE_PASSIVE
    armed: bool = False
    estopped: bool = False
    controller_alive: bool = False
    robot_lost: bool = False
    tick: int = 0
    last_cmd_seq: int = 0
    cmd_age_ms: float = float("inf")
    robot_age_ms: float = float("inf")
    accepted: int = 0
    clipped: int = 0
    overruns: int = 0
    trips: dict[str, int] = field(default_factory=lambda: dict.fromkeys(TRIP_CAUSES[1:], 0))
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REJECT_CAUSES, 0))
    last_trip: str = "none"
    last_trip_cmd_age_ms: float = 0.0
    last_trip_value: float = float("nan")
    last_trip_joint: int = -1
    robot_tick: int = 0
    rx_valid: int = 0
    rx_bad: int = 0
    tx_frames: int = 0
    link_security: str = "plain"

    def as_dict(self) -> dict:
        """JSON-ready view (what `a1studio status --json` prints)."""

        def ms(value: float) -> float | None:
            return value if math.isfinite(value) else None

        value = self.last_trip_value if math.isfinite(self.last_trip_value) else None
        return {
            "mode": MODES[self.mode],
            "armed": self.armed,
            "estopped": self.estopped,
            "controller_alive": self.controller_alive,
            "robot_lost": self.robot_lost,
            "tick": self.tick,
            "last_cmd_seq": self.last_cmd_seq,
            "cmd_age_ms": ms(self.cmd_age_ms),
            "robot_age_ms": ms(self.robot_age_ms),
            "accepted": self.accepted,
            "clipped": self.clipped,
            "watchdog_trips": self.trips["stale"] + self.trips["liveliness"],
            "trips": dict(self.trips),
            "overruns": self.overruns,
            "rejected": dict(self.rejected),
            "last_trip": self.last_trip,
            "last_trip_cmd_age_ms": self.last_trip_cmd_age_ms,
            "last_trip_value": value,
            "last_trip_unit": TRIP_UNITS.get(self.last_trip),
            "last_trip_joint": JOINT_NAMES[self.last_trip_joint]
            if 0 <= self.last_trip_joint < len(JOINT_NAMES)
            else None,
            "robot_tick": self.robot_tick,
            "rx_valid": self.rx_valid,
            "rx_bad": self.rx_bad,
            "tx_frames": self.tx_frames,
            "link_security": self.link_security,
        }


def pack_status(status: StatusMsg) -> bytes:
    """Bytes of a status message."""
    flags = (
        int(status.armed)
        | int(status.estopped) << 1
        | int(status.controller_alive) << 2
        | int(status.robot_lost) << 3
        | LINK_SECURITY.index(status.link_security) << 4
    )
    body = STATUS_BODY.pack(
        status.mode,
        flags,
        status.tick,
        status.last_cmd_seq,
        status.cmd_age_ms,
        status.robot_age_ms,
        status.accepted,
        status.clipped,
        status.overruns,
        *(status.trips[c] for c in TRIP_CAUSES[1:]),
        *(status.rejected[c] for c in REJECT_CAUSES),
        TRIP_CAUSES.index(status.last_trip),
        status.last_trip_cmd_age_ms,
        status.last_trip_value,
        status.last_trip_joint,
        status.robot_tick,
        status.rx_valid,
        status.rx_bad,
        status.tx_frames,
    )
    return _pack(MSG_STATUS, status.seq, body)


def unpack_status(data: bytes) -> StatusMsg:
    """The status message in `data`; raises ProtocolError."""
    seq, f = _unpack_header(data, MSG_STATUS, STATUS_BODY)
    mode, flags, tick, last_cmd_seq, age, robot_age = f[:6]
    accepted, clipped, overruns = f[6:9]
    n_trips, n_rejects = len(TRIP_CAUSES) - 1, len(REJECT_CAUSES)
    trips = dict(zip(TRIP_CAUSES[1:], f[9 : 9 + n_trips], strict=True))
    at = 9 + n_trips
    rejected = dict(zip(REJECT_CAUSES, f[at : at + n_rejects], strict=True))
    trip, trip_age, trip_value, trip_joint, robot_tick, rx_valid, rx_bad, tx = f[at + n_rejects :]
    security = flags >> 4 & 3
    if (
        mode >= len(MODES)
        or trip >= len(TRIP_CAUSES)
        or not -1 <= trip_joint < len(JOINT_NAMES)
        or security >= len(LINK_SECURITY)
    ):
        raise ProtocolError("malformed", f"status mode {mode} / trip cause {trip} / joint {trip_joint} out of range")
    if math.isnan(age) or math.isnan(robot_age) or not math.isfinite(trip_age):
        raise ProtocolError("non_finite", "status holds NaN")
    return StatusMsg(
        seq,
        mode,
        bool(flags & 1),
        bool(flags & 2),
        bool(flags & 4),
        bool(flags & 8),
        tick,
        last_cmd_seq,
        age,
        robot_age,
        accepted,
        clipped,
        overruns,
        trips,
        rejected,
        TRIP_CAUSES[trip],
        trip_age,
        trip_value,
        trip_joint,
        robot_tick,
        rx_valid,
        rx_bad,
        tx,
        LINK_SECURITY[security],
    )


# -- remote (the robot's own wireless remote) --------------------------------------------
@dataclass(frozen=True)
class RemoteMsg:
    """The robot's wireless remote at the robot's `robot_tick`."""

    seq: int
    robot_tick: int
    remote: RemoteState


def pack_remote(seq: int, robot_tick: int, remote: RemoteState) -> bytes:
    """Bytes of a remote message."""
    return _pack(
        MSG_REMOTE,
        seq,
        REMOTE_BODY.pack(
            robot_tick, buttons_mask(remote.buttons), remote.lx, remote.ly, remote.rx, remote.ry, remote.l2
        ),
    )


def unpack_remote(data: bytes) -> RemoteMsg:
    """The remote message in `data`; raises ProtocolError."""
    seq, (robot_tick, mask, lx, ly, rx, ry, l2) = _unpack_header(data, MSG_REMOTE, REMOTE_BODY)
    _finite((lx, ly, rx, ry, l2), "remote")
    held = frozenset(name for bit, name in enumerate(BUTTONS) if mask >> bit & 1)
    return RemoteMsg(seq, robot_tick, RemoteState(held, lx, ly, rx, ry, l2))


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
    """Bytes of a ground-truth message (sim bridges): trunk pose and velocity, world frame, terrain height."""
    values = np.concatenate([pos_m, quat_wxyz, linvel_mps, angvel_radps, [ground_z_m]])
    return _pack(MSG_TRUTH, seq, TRUTH_BODY.pack(tick, *values.tolist()))


def unpack_truth(data: bytes) -> TruthMsg:
    """The ground-truth message in `data`; raises ProtocolError."""
    seq, fields = _unpack_header(data, MSG_TRUTH, TRUTH_BODY)
    _finite(fields[1:], "truth")
    a = np.array(fields[1:])
    return TruthMsg(seq, fields[0], a[0:3], a[3:7], a[7:10], a[10:13], float(a[13]))
