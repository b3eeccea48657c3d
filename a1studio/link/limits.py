"""Limits on what the robot itself reports, checked next to the robot: a pure state machine, no I/O.

Every control tick the bridge hands the latest `RobotReading` to
`LimitMonitor.check(now_s, reading)`, which returns the first limit the
robot is past (a `Breach`: cause, value in the cause's unit, joint index or
-1), or None. Time is the caller's clock (`now_s`, seconds).

* robot_lost: no fresh reading (a valid datagram whose tick advanced) for
  more than `robot_lost_ms` [ms]. Also true before the first fresh reading.
* power: sum over the joints of |tau_est * dq| above `power_limit_w` [W]
  continuously for more than `power_hold_ms` [ms] (the SDK's PowerProtect
  idea, as a trip instead of an `exit()`).
* velocity: any |dq| above `dq_limit_radps` [rad/s].
* torque: any |tau_est| above `torque_limit_nm` [N m].
* tilt: roll or pitch of the IMU orientation beyond `tilt_limit_deg` [deg].
* temperature: any motor above `temperature_limit_c` [deg C] (robots that
  report temperatures; a simulation has none).

While the robot is lost, no other limit is judged: its last reading is old.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from a1studio.robot import JOINT_NAMES, TORQUE_LIMIT_NM

UNITS = {"robot_lost": "ms", "power": "W", "velocity": "rad/s", "torque": "N m", "tilt": "deg", "temperature": "degC"}


@dataclass(frozen=True)
class LimitConfig:
    """The limits of the module docstring, in the units of their names."""

    robot_lost_ms: float = 10.0
    power_limit_w: float = 1000.0
    power_hold_ms: float = 50.0
    dq_limit_radps: float = 30.0
    torque_limit_nm: float = TORQUE_LIMIT_NM + 1.5
    tilt_limit_deg: float = 60.0
    temperature_limit_c: float = 70.0

    def validate(self) -> None:
        """Raise ValueError naming the flag of a limit out of its sane range."""
        checks = (
            ("--robot-lost-ms", self.robot_lost_ms, 1.0, 1000.0),
            ("--power-limit-w", self.power_limit_w, 1.0, 1e4),
            ("--power-hold-ms", self.power_hold_ms, 0.0, 10000.0),
            ("--dq-limit", self.dq_limit_radps, 0.1, 100.0),
            ("--torque-limit", self.torque_limit_nm, 0.1, 100.0),
            ("--tilt-limit", self.tilt_limit_deg, 1.0, 180.0),
            ("--temperature-limit", self.temperature_limit_c, 0.0, 150.0),
        )
        for flag, value, lo, hi in checks:
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{flag}: expected {lo:g} to {hi:g}, got {value:g}")


@dataclass(frozen=True)
class RobotReading:
    """What the robot reported at one tick (units of `a1studio.robot.RobotState`).

    `fresh`: a new valid datagram with an advanced tick arrived since the last
    reading (always True for a simulation). `temperature_c`: per motor [deg C],
    or None when the robot does not report temperatures.
    """

    q_rad: np.ndarray
    dq_radps: np.ndarray
    tau_est_nm: np.ndarray
    quat_wxyz: np.ndarray
    temperature_c: np.ndarray | None = None
    fresh: bool = True


@dataclass(frozen=True)
class Breach:
    """A limit the robot is past: its cause, the measured value and the joint."""

    cause: str  # a key of UNITS
    value: float  # in UNITS[cause]
    joint: int = -1  # index in JOINT_NAMES, -1 when not one joint's

    def describe(self) -> str:
        """One line, e.g. "velocity: 31.0 rad/s on RR_thigh"."""
        where = f" on {JOINT_NAMES[self.joint]}" if self.joint >= 0 else ""
        return f"{self.cause}: {self.value:.1f} {UNITS[self.cause]}{where}"


def roll_pitch_yaw_rad(quat_wxyz) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] of a body->world quaternion (w, x, y, z), R = Rz(yaw) Ry(pitch) Rx(roll);
    plain math, so the bridge needs no compiled kernels."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    norm = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return (
        math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
        math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z)))),
        math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
    )


def tilt_deg(quat_wxyz) -> float:
    """The larger of |roll| and |pitch| [deg]."""
    roll, pitch, _ = roll_pitch_yaw_rad(quat_wxyz)
    return math.degrees(max(abs(roll), abs(pitch)))


def _worst(values: np.ndarray, limit: float, signed: bool = False) -> tuple[int, float] | None:
    """(index, value) of the largest |value| (or value, if `signed`) when it is above `limit`
    (NaN counts as above)."""
    magnitude = np.asarray(values, dtype=float) if signed else np.abs(np.asarray(values, dtype=float))
    bad = ~(magnitude <= limit)
    if not bad.any():
        return None
    index = int(np.argmax(np.where(np.isnan(magnitude), np.inf, magnitude)))
    return index, float(magnitude[index])


class LimitMonitor:
    """See the module docstring; `robot_lost` and `robot_age_s` are views for the status."""

    def __init__(self, config: LimitConfig = LimitConfig()):
        config.validate()
        self.config = config
        self._fresh_s: float | None = None  # when the last fresh reading came
        self._power_since_s: float | None = None  # when the power went above the limit
        self.power_w = 0.0

    def robot_age_s(self, now_s: float) -> float:
        """Time since the last fresh reading [s] (inf before the first)."""
        return math.inf if self._fresh_s is None else now_s - self._fresh_s

    def robot_lost(self, now_s: float) -> bool:
        """No fresh reading for more than `robot_lost_ms`."""
        return self.robot_age_s(now_s) > self.config.robot_lost_ms / 1000.0

    def check(self, now_s: float, reading: RobotReading) -> Breach | None:
        """Take one reading; the first limit it is past, or None."""
        c = self.config
        if reading.fresh:
            self._fresh_s = now_s
        if self.robot_lost(now_s):
            self._power_since_s = None
            age_s = self.robot_age_s(now_s)
            return Breach("robot_lost", 1000.0 * age_s if math.isfinite(age_s) else math.inf)
        self.power_w = float(np.sum(np.abs(reading.tau_est_nm * reading.dq_radps)))
        if not self.power_w <= c.power_limit_w:
            if self._power_since_s is None:
                self._power_since_s = now_s
            if now_s - self._power_since_s >= c.power_hold_ms / 1000.0:
                return Breach("power", self.power_w)
        else:
            self._power_since_s = None
        for cause, values, limit in (
            ("velocity", reading.dq_radps, c.dq_limit_radps),
            ("torque", reading.tau_est_nm, c.torque_limit_nm),
        ):
            worst = _worst(values[:12], limit)
            if worst is not None:
                return Breach(cause, worst[1], worst[0])
        tilt = tilt_deg(reading.quat_wxyz)
        if not tilt <= c.tilt_limit_deg:
            return Breach("tilt", tilt)
        if reading.temperature_c is not None:
            worst = _worst(reading.temperature_c[:12], c.temperature_limit_c, signed=True)
            if worst is not None:
                return Breach("temperature", worst[1], worst[0])
        return None
