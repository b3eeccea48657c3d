"""The Unitree A1 low-level UDP datagrams (SDK 3.2 - 3.3.4), in pure Python.

The PC sends a 610-byte command (LowCmd) and the robot answers with a
771-byte state (LowState). Both are little-endian without padding and end
with a CRC. This module turns the dict form of those structs (field names as
in the SDK and in ``tests/data/a1_wire_vectors.json``) into wire bytes and
back:

* `encode_cmd(fields) -> bytes` and `decode_state(data) -> dict`: the PC side;
* `decode_cmd(data) -> dict` and `encode_state(fields) -> bytes`: the robot
  side (what `a1studio fake-a1` speaks).

Command encoding, per motor: q and dq are float32 bit copies; tau, Kp and Kd
are rounded to float32, multiplied by 256, 32 and 16, truncated toward zero to
an int32 and cut to their low 16 bits. That wraps and never saturates (tau
200 N m goes out as -56 N m). A scaled value that is NaN, infinite or outside
(-2^31, 2^31) gives 0, as the vendor's x86-64 library does. Nothing is
clamped here: limits belong upstream (the bridge's safety gate).

CRC: CRC-32, polynomial 0x04C11DB7, initial 0xFFFFFFFF, no reflection, no
final XOR, over floor(len/4) - 1 little-endian 32-bit words from offset 0,
most significant bit first (command: bytes 0-603, state: bytes 0-763),
stored little-endian in the last 4 bytes.

Motor order of the 20 slots: FR_0, FR_1, FR_2, FL_0, ... RL_2 (12 used on the
A1; slots 12-19 are encoded like the others). Foot order: FR, FL, RR, RL.
Units: rad, rad/s, N m, N m/rad, N m s/rad; foot force in raw sensor counts;
tick in the robot's own time base (the SDK header says us).
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np

CMD_BYTES, STATE_BYTES = 610, 771
NUM_MOTORS, NUM_FEET, REMOTE_BYTES = 20, 4, 40
LOWLEVEL = 0xFF  # levelFlag of low-level control
MODE_SERVO, MODE_STOP = 0x0A, 0x00
POS_STOP_F = 2.146e9  # "no position target" (float32 bits 0x4EFFD2B9)
VEL_STOP_F = 16000.0  # "no velocity target"
TAU_SCALE, KP_SCALE, KD_SCALE = 256, 32, 16  # fixed-point steps 1/256 N m, 1/32 N m/rad, 1/16 N m s/rad
_GAIN_SCALES = np.array([[TAU_SCALE], [KP_SCALE], [KD_SCALE]])

_HEAD = "BHHIB"  # levelFlag, commVersion, robotID, SN, bandWidth
_MOTOR_CMD = "BIIHHH3I"  # mode, q bits, dq bits, tau, Kp, Kd (16-bit fixed point), reserve x3
_CMD_TAIL = "12B" + "40B" + "I" + "I"  # LEDs, wirelessRemote, reserve, crc
_CMD = struct.Struct("<" + _HEAD + _MOTOR_CMD * NUM_MOTORS + _CMD_TAIL)
_CMD_READ = struct.Struct("<" + _HEAD + "BffHHH3I" * NUM_MOTORS + _CMD_TAIL)  # q, dq as floats
_IMU = "4f3f3f3fb"
_MOTOR_STATE = "Bffhhffhb2I"  # mode, q, dq, ddq, tauEst (x256), q_raw, dq_raw, ddq_raw, temperature, reserve x2
_STATE = struct.Struct("<" + _HEAD + _IMU + _MOTOR_STATE * NUM_MOTORS + "4h" + "4h" + "I" + "40B" + "I" + "I")
assert _CMD.size == _CMD_READ.size == CMD_BYTES and _STATE.size == STATE_BYTES

HEADER_FIELDS = ("levelFlag", "commVersion", "robotID", "SN", "bandWidth")
MOTOR_CMD_FIELDS = ("mode", "q", "dq", "tau", "Kp", "Kd", "reserve")
CMD_FIELDS = HEADER_FIELDS + ("motorCmd", "led", "wirelessRemote", "reserve", "crc")
MOTOR_STATE_FIELDS = ("mode", "q", "dq", "ddq", "tauEst", "q_raw", "dq_raw", "ddq_raw", "temperature", "reserve")
IMU_FIELDS = ("quaternion", "gyroscope", "accelerometer", "rpy", "temperature")
STATE_FIELDS = HEADER_FIELDS + (
    "imu",
    "motorState",
    "footForce",
    "footForceEst",
    "tick",
    "wirelessRemote",
    "reserve",
    "crc",
)


class WireError(ValueError):
    """Bytes or fields that are not a valid A1 low-level datagram (the message says why)."""


# -- CRC ----------------------------------------------------------------------------
_BIT_REVERSED = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_words(data: bytes | bytearray, words: int) -> int:
    """The SDK's CRC over the first `words` little-endian 32-bit words of `data`.

    Bit-serial, it is MSB-first CRC-32/MPEG-2 over each word. Feeding word w
    MSB-first equals feeding the bit-reversed word LSB-first, which is what
    zlib's reflected CRC-32 does (it also complements its result): so the
    CRC is bit_reverse(~zlib.crc32(bytes of the bit-reversed words)).
    """
    span = bytes(data[: 4 * words]).translate(_BIT_REVERSED)  # bit-reverse every byte ...
    reversed_words = np.frombuffer(span, dtype="<u4").byteswap().tobytes()  # ... and the byte order of each word
    folded = zlib.crc32(reversed_words) ^ 0xFFFFFFFF
    return int(f"{folded:032b}"[::-1], 2)


def _crc_of(data: bytes | bytearray) -> int:
    return crc32_words(data, len(data) // 4 - 1)


def _check_crc(data: bytes, what: str) -> int:
    stored = int.from_bytes(data[-4:], "little")
    computed = _crc_of(data)
    if stored != computed:
        raise WireError(f"{what}: bad CRC (stored 0x{stored:08X}, computed 0x{computed:08X})")
    return stored


def _check_size(data: bytes, expected: int, what: str) -> None:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise WireError(f"{what}: expected bytes, got {type(data).__name__}")
    if len(data) != expected:
        raise WireError(f"{what}: {len(data)} bytes, expected {expected}")


# -- fixed point ------------------------------------------------------------------------
def fixed16(values, scale) -> np.ndarray:
    """The 16-bit wire value of each number: float32, times `scale` (a power of two, broadcast
    against `values`), truncated toward zero to int32, low 16 bits kept (x86-64 rules)."""
    with np.errstate(over="ignore", invalid="ignore"):
        f32 = np.asarray(values, dtype=float).astype(np.float32)
        scaled = f32 * np.asarray(scale, dtype=np.float32)
        valid = np.isfinite(scaled) & (scaled > -(2.0**31)) & (scaled < 2.0**31)
        whole = np.where(valid, np.trunc(np.where(valid, scaled, 0.0)), -(2.0**31)).astype(np.int64)
    return (whole & 0xFFFF).astype(np.uint16)


def _float32_bits(values) -> np.ndarray:
    """float32 bit patterns of doubles, rounded to nearest as a C assignment does (overflow -> inf)."""
    with np.errstate(over="ignore"):
        return np.asarray(values, dtype=float).astype(np.float32).view(np.uint32)


def _signed16(raw: int) -> int:
    return raw - 0x10000 if raw & 0x8000 else raw


# -- the command, PC side --------------------------------------------------------------------
def init_cmd() -> dict:
    """The command the SDK's `InitCmdData` prepares: low level, every motor in servo mode with
    no position or velocity target and zero torque and gains, everything else zero."""
    motor = {
        "mode": MODE_SERVO,
        "q": POS_STOP_F,
        "dq": VEL_STOP_F,
        "tau": 0.0,
        "Kp": 0.0,
        "Kd": 0.0,
        "reserve": [0, 0, 0],
    }
    return {
        "levelFlag": LOWLEVEL,
        "commVersion": 0,
        "robotID": 0,
        "SN": 0,
        "bandWidth": 0,
        "motorCmd": [dict(motor, reserve=[0, 0, 0]) for _ in range(NUM_MOTORS)],
        "led": [{"r": 0, "g": 0, "b": 0} for _ in range(NUM_FEET)],
        "wirelessRemote": [0] * REMOTE_BYTES,
        "reserve": 0,
    }


def _unknown(fields: dict, known: tuple, what: str) -> None:
    extra = set(fields) - set(known)
    if extra:
        raise WireError(f"{what}: unknown field(s) {', '.join(sorted(map(str, extra)))} (expected {', '.join(known)})")


def _listed(fields: dict, name: str, length: int, what: str) -> list:
    value = fields.get(name, None)
    if value is None:
        return []
    if not isinstance(value, (list, tuple)) or len(value) > length:
        raise WireError(f"{what}.{name}: expected a list of at most {length} entries")
    return list(value)


def encode_cmd(fields: dict) -> bytes:
    """610 wire bytes of a LowCmd given as a dict (the SDK's field names).

    Fields left out are zero, as in a zero-initialised struct; `motorCmd` may
    list fewer than 20 motors (the rest are zero). The `crc` field is ignored:
    the CRC is computed. Raises `WireError` for unknown fields, integers out
    of their type's range, or values that are not numbers.
    """
    if not isinstance(fields, dict):
        raise WireError(f"command: expected a dict of LowCmd fields, got {type(fields).__name__}")
    _unknown(fields, CMD_FIELDS, "command")
    motors = _listed(fields, "motorCmd", NUM_MOTORS, "command")
    leds = _listed(fields, "led", NUM_FEET, "command")
    remote = _listed(fields, "wirelessRemote", REMOTE_BYTES, "command")
    columns = {name: [0.0] * NUM_MOTORS for name in ("q", "dq", "tau", "Kp", "Kd")}
    modes, motor_reserve = [0] * NUM_MOTORS, [[0, 0, 0] for _ in range(NUM_MOTORS)]
    for i, motor in enumerate(motors):
        if not isinstance(motor, dict):
            raise WireError(f"command.motorCmd[{i}]: expected a dict")
        _unknown(motor, MOTOR_CMD_FIELDS, f"command.motorCmd[{i}]")
        modes[i] = motor.get("mode", 0)
        for name, column in columns.items():
            column[i] = motor.get(name, 0.0)
        reserve = list(motor.get("reserve", (0, 0, 0)))
        if len(reserve) != 3:
            raise WireError(f"command.motorCmd[{i}].reserve: expected 3 words, got {len(reserve)}")
        motor_reserve[i] = reserve
    led_bytes = [0] * (3 * NUM_FEET)
    for k, led in enumerate(leds):
        if not isinstance(led, dict):
            raise WireError(f"command.led[{k}]: expected a dict with r, g, b")
        _unknown(led, ("r", "g", "b"), f"command.led[{k}]")
        led_bytes[3 * k : 3 * k + 3] = (led.get("r", 0), led.get("g", 0), led.get("b", 0))
    try:
        q_bits, dq_bits = _float32_bits([columns["q"], columns["dq"]]).tolist()
        tau, kp, kd = fixed16([columns["tau"], columns["Kp"], columns["Kd"]], _GAIN_SCALES).tolist()
    except (TypeError, ValueError) as err:
        raise WireError(f"command.motorCmd: q, dq, tau, Kp and Kd must be numbers ({err})") from None
    values: list = [fields.get(name, 0) for name in HEADER_FIELDS]
    for i in range(NUM_MOTORS):
        values += [modes[i], q_bits[i], dq_bits[i], tau[i], kp[i], kd[i], *motor_reserve[i]]
    values += led_bytes + remote + [0] * (REMOTE_BYTES - len(remote)) + [fields.get("reserve", 0), 0]
    try:
        buffer = bytearray(_CMD.pack(*values))
    except struct.error as err:
        raise WireError(f"command: {_integer_culprit(fields, motors, leds, remote) or err}") from None
    struct.pack_into("<I", buffer, CMD_BYTES - 4, _crc_of(buffer))
    return bytes(buffer)


_INT_RANGES = {"levelFlag": 8, "commVersion": 16, "robotID": 16, "SN": 32, "bandWidth": 8, "reserve": 32}


def _integer_culprit(fields: dict, motors: list, leds: list, remote: list) -> str:
    """Name the integer field that does not fit its type (only called once packing failed)."""

    def bad(value, bits: int) -> bool:
        return not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2**bits

    for name, bits in _INT_RANGES.items():
        if bad(fields.get(name, 0), bits):
            return f"{name}: expected an integer 0..{2**bits - 1}, got {fields.get(name)!r}"
    for i, motor in enumerate(motors):
        if bad(motor.get("mode", 0), 8):
            return f"motorCmd[{i}].mode: expected an integer 0..255, got {motor.get('mode')!r}"
        if any(bad(w, 32) for w in motor.get("reserve", ())):
            return f"motorCmd[{i}].reserve: expected 32-bit unsigned integers, got {motor.get('reserve')!r}"
    for k, led in enumerate(leds):
        if any(bad(v, 8) for v in led.values()):
            return f"led[{k}]: expected r, g, b in 0..255, got {led!r}"
    if any(bad(b, 8) for b in remote):
        return "wirelessRemote: expected bytes 0..255"
    return ""


# -- the state, PC side ---------------------------------------------------------------------
def decode_state(data: bytes) -> dict:
    """The LowState dict of a 771-byte state datagram; raises `WireError` on a wrong size or a bad CRC.

    Every field is decoded as the SDK's `GetRecv` does (tauEst = raw / 256;
    ddq and ddq_raw are the raw int16 as floats), except that `footForceEst`
    and `crc` carry the wire's bytes (`GetRecv` leaves them untouched).
    """
    _check_size(data, STATE_BYTES, "state datagram")
    crc = _check_crc(data, "state datagram")
    v = _STATE.unpack(data)
    out = dict(zip(HEADER_FIELDS, v[0:5], strict=True))
    out["imu"] = {
        "quaternion": list(v[5:9]),
        "gyroscope": list(v[9:12]),
        "accelerometer": list(v[12:15]),
        "rpy": list(v[15:18]),
        "temperature": v[18],
    }
    motors, at = [], 19
    for _ in range(NUM_MOTORS):
        mode, q, dq, ddq, tau_raw, q_raw, dq_raw, ddq_raw, temperature, r0, r1 = v[at : at + 11]
        motors.append(
            {
                "mode": mode,
                "q": q,
                "dq": dq,
                "ddq": float(ddq),
                "tauEst": tau_raw / TAU_SCALE,
                "q_raw": q_raw,
                "dq_raw": dq_raw,
                "ddq_raw": float(ddq_raw),
                "temperature": temperature,
                "reserve": [r0, r1],
            }
        )
        at += 11
    out["motorState"] = motors
    out["footForce"] = list(v[at : at + 4])
    out["footForceEst"] = list(v[at + 4 : at + 8])
    out["tick"] = v[at + 8]
    out["wirelessRemote"] = list(v[at + 9 : at + 49])
    out["reserve"] = v[at + 49]
    out["crc"] = crc
    return out


# -- the robot side (a fake A1) -----------------------------------------------------------------
def decode_cmd(data: bytes) -> dict:
    """The LowCmd dict of a 610-byte command datagram, as a robot reads it; raises `WireError`
    on a wrong size or a bad CRC. The SDK does not say how the robot reads the 16-bit fields;
    this reads tau as signed (-128 .. 127.996 N m) and Kp, Kd as unsigned."""
    _check_size(data, CMD_BYTES, "command datagram")
    crc = _check_crc(data, "command datagram")
    v = _CMD_READ.unpack(data)
    out = dict(zip(HEADER_FIELDS, v[0:5], strict=True))
    motors, at = [], 5
    for _ in range(NUM_MOTORS):
        mode, q, dq, tau, kp, kd, r0, r1, r2 = v[at : at + 9]
        motors.append(
            {
                "mode": mode,
                "q": q,
                "dq": dq,
                "tau": _signed16(tau) / TAU_SCALE,
                "Kp": kp / KP_SCALE,
                "Kd": kd / KD_SCALE,
                "reserve": [r0, r1, r2],
            }
        )
        at += 9
    out["motorCmd"] = motors
    led = v[at : at + 12]
    out["led"] = [{"r": led[3 * k], "g": led[3 * k + 1], "b": led[3 * k + 2]} for k in range(NUM_FEET)]
    out["wirelessRemote"] = list(v[at + 12 : at + 52])
    out["reserve"] = v[at + 52]
    out["crc"] = crc
    return out


def _int16_of(value: float, scale: int = 1) -> int:
    """A robot-side reading as int16: scaled, rounded to nearest, saturated (NaN -> 0)."""
    if not math.isfinite(value):
        return 0 if math.isnan(value) else (32767 if value > 0 else -32768)
    return max(-32768, min(32767, round(value * scale)))


def encode_state(fields: dict) -> bytes:
    """771 wire bytes of a LowState dict (the form `decode_state` returns), with its CRC.

    Fields left out are zero. tauEst is sent as round(tauEst * 256) and ddq,
    ddq_raw and footForce as rounded integers, each saturated to int16: what a
    robot's firmware would have to do, since the SDK only shows the decoding.
    The `crc` field is ignored (computed).
    """
    if not isinstance(fields, dict):
        raise WireError(f"state: expected a dict of LowState fields, got {type(fields).__name__}")
    _unknown(fields, STATE_FIELDS, "state")
    imu = fields.get("imu", {})
    _unknown(imu, IMU_FIELDS, "state.imu")
    values: list = [fields.get(name, 0) for name in HEADER_FIELDS]
    for name, n in (("quaternion", 4), ("gyroscope", 3), ("accelerometer", 3), ("rpy", 3)):
        vec = list(imu.get(name, [0.0] * n))
        if len(vec) != n:
            raise WireError(f"state.imu.{name}: expected {n} numbers, got {len(vec)}")
        values += vec
    values.append(imu.get("temperature", 0))
    motors = _listed(fields, "motorState", NUM_MOTORS, "state")
    for i in range(NUM_MOTORS):
        m = motors[i] if i < len(motors) else {}
        _unknown(m, MOTOR_STATE_FIELDS, f"state.motorState[{i}]")
        reserve = list(m.get("reserve", (0, 0)))
        values += [
            m.get("mode", 0),
            m.get("q", 0.0),
            m.get("dq", 0.0),
            _int16_of(m.get("ddq", 0.0)),
            _int16_of(m.get("tauEst", 0.0), TAU_SCALE),
            m.get("q_raw", 0.0),
            m.get("dq_raw", 0.0),
            _int16_of(m.get("ddq_raw", 0.0)),
            m.get("temperature", 0),
            *reserve,
        ]
    for name in ("footForce", "footForceEst"):
        feet = list(fields.get(name, [0] * NUM_FEET))
        if len(feet) != NUM_FEET:
            raise WireError(f"state.{name}: expected 4 numbers (FR, FL, RR, RL), got {len(feet)}")
        values += [_int16_of(float(f)) for f in feet]
    remote = _listed(fields, "wirelessRemote", REMOTE_BYTES, "state")
    values += [fields.get("tick", 0), *remote, *[0] * (REMOTE_BYTES - len(remote)), fields.get("reserve", 0), 0]
    try:
        with np.errstate(over="ignore"):
            buffer = bytearray(_STATE.pack(*values))
    except (struct.error, TypeError, OverflowError) as err:
        raise WireError(f"state: a field does not fit its type ({err})") from None
    struct.pack_into("<I", buffer, STATE_BYTES - 4, _crc_of(buffer))
    return bytes(buffer)
