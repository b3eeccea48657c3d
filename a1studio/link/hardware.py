"""The real A1 as a bridge plant, over unitree_legged_sdk 3.2/3.3 (low level, UDP).

The SDK's Python binding (`robot_interface`, built from the SDK's
python_wrapper) is imported only by `HardwarePlant.open`, so nothing else
needs it. Each `step` receives one LowState, fills one LowCmd from the safety
gate's command and, only when `live`, passes it through the SDK's
`PositionLimit` / `PowerProtect` and sends it. Without `live` (the default)
the command is packed and counted but never sent: a dry run.

Field layout of the A1 low-level structs (SDK 3.2/3.3 ``comm.h``, packed,
little-endian), mirrored by `A1LowCmd` / `A1LowState` for tests and tools:

* MotorCmd (33 B): mode u8 (0x0A servo, 0x00 idle), q, dq, tau, Kp, Kd f32,
  reserve u32 x3. LowCmd: levelFlag u8 (0xff low level), commVersion u16,
  robotID u16, SN u32, bandWidth u8, motorCmd[20], led[4] (r, g, b u8),
  wirelessRemote u8 x40, reserve u32, crc u32.
* MotorState (38 B): mode u8, q, dq, ddq, tauEst, q_raw, dq_raw, ddq_raw f32,
  temperature i8, reserve u32 x2. IMU (53 B): quaternion f32 x4 (w, x, y, z),
  gyroscope f32 x3 [rad/s], accelerometer f32 x3 [m/s^2], rpy f32 x3,
  temperature i8. LowState: levelFlag, commVersion, robotID, SN, bandWidth,
  imu, motorState[20], footForce i16 x4, footForceEst i16 x4, tick u32,
  wirelessRemote u8 x40, reserve u32, crc u32.

Motor index i of the SDK (FR_0 = 0 ... RL_2 = 11) is joint i of
`a1studio.robot` (same order). Foot force is the sensor's raw reading.
"""

from __future__ import annotations

import ctypes
from types import ModuleType
from typing import Any

import numpy as np

from a1studio.link import protocol as p
from a1studio.robot import JointCommand, RobotState

LOWLEVEL = 0xFF
MODE_SERVO = 0x0A
POS_STOP_F = 2.146e9  # "no position target" in the SDK
VEL_STOP_F = 16000.0  # "no velocity target"
ROBOT_IP = "192.168.123.10"
ROBOT_PORT, LOCAL_PORT = 8007, 8080
POWER_PROTECT_LEVEL = 1  # 1..10, SDK PowerProtect factor


class _Packed(ctypes.LittleEndianStructure):
    _pack_ = 1


class MotorCmd(_Packed):
    """One motor's command in the SDK's low-level layout."""
    _fields_ = [("mode", ctypes.c_uint8), ("q", ctypes.c_float), ("dq", ctypes.c_float), ("tau", ctypes.c_float),
                ("Kp", ctypes.c_float), ("Kd", ctypes.c_float), ("reserve", ctypes.c_uint32 * 3)]


class LED(_Packed):
    """An LED colour in the SDK's layout."""
    _fields_ = [("r", ctypes.c_uint8), ("g", ctypes.c_uint8), ("b", ctypes.c_uint8)]


_HEAD: list[tuple[str, Any]] = [("levelFlag", ctypes.c_uint8), ("commVersion", ctypes.c_uint16),
                                 ("robotID", ctypes.c_uint16), ("SN", ctypes.c_uint32), ("bandWidth", ctypes.c_uint8)]
_TAIL: list[tuple[str, Any]] = [("wirelessRemote", ctypes.c_uint8 * 40), ("reserve", ctypes.c_uint32),
                                 ("crc", ctypes.c_uint32)]


class A1LowCmd(_Packed):
    """The SDK's LowCmd for the A1."""
    _fields_ = [*_HEAD, ("motorCmd", MotorCmd * 20), ("led", LED * 4), *_TAIL]


class MotorState(_Packed):
    """One motor's state in the SDK's layout."""
    _fields_ = [("mode", ctypes.c_uint8), ("q", ctypes.c_float), ("dq", ctypes.c_float), ("ddq", ctypes.c_float),
                ("tauEst", ctypes.c_float), ("q_raw", ctypes.c_float), ("dq_raw", ctypes.c_float),
                ("ddq_raw", ctypes.c_float), ("temperature", ctypes.c_int8), ("reserve", ctypes.c_uint32 * 2)]


class IMU(_Packed):
    """The IMU block of the SDK's LowState."""
    _fields_ = [("quaternion", ctypes.c_float * 4), ("gyroscope", ctypes.c_float * 3),
                ("accelerometer", ctypes.c_float * 3), ("rpy", ctypes.c_float * 3), ("temperature", ctypes.c_int8)]


class A1LowState(_Packed):
    """The SDK's LowState for the A1."""
    _fields_ = [*_HEAD, ("imu", IMU), ("motorState", MotorState * 20), ("footForce", ctypes.c_int16 * 4),
                ("footForceEst", ctypes.c_int16 * 4), ("tick", ctypes.c_uint32), *_TAIL]


def fill_low_cmd(low_cmd, cmd: JointCommand, mode: int) -> None:
    """Write the gate's command into an SDK LowCmd (the binding's or `A1LowCmd`).

    Passive: servo mode with no target, zero gains and torque (the SDK's idle).
    """
    low_cmd.levelFlag = LOWLEVEL
    motors = low_cmd.motorCmd
    for i in range(12):
        m = motors[i]
        m.mode = MODE_SERVO
        if mode == p.MODE_PASSIVE:
            m.q, m.dq, m.tau, m.Kp, m.Kd = POS_STOP_F, VEL_STOP_F, 0.0, 0.0, 0.0
        else:
            m.q, m.dq, m.tau = float(cmd.q_des_rad[i]), float(cmd.dq_des_radps[i]), float(cmd.tau_ff_nm[i])
            m.Kp, m.Kd = float(cmd.kp_nm_per_rad[i]), float(cmd.kd_nms_per_rad[i])
    low_cmd.motorCmd = motors  # bindings that hand out copies need the array written back


def read_low_state(low_state, tick: int, time_s: float) -> RobotState:
    """Our `RobotState` from an SDK LowState (the binding's or `A1LowState`)."""
    motors = low_state.motorState
    imu = low_state.imu
    return RobotState(
        time_s=time_s, tick=tick,
        q_rad=np.array([motors[i].q for i in range(12)], dtype=float),
        dq_radps=np.array([motors[i].dq for i in range(12)], dtype=float),
        tau_est_nm=np.array([motors[i].tauEst for i in range(12)], dtype=float),
        quat_wxyz=np.array(list(imu.quaternion), dtype=float),
        gyro_radps=np.array(list(imu.gyroscope), dtype=float),
        acc_mps2=np.array(list(imu.accelerometer), dtype=float),
        foot_force_n=np.array(list(low_state.footForce), dtype=float),
    )


class HardwarePlant:
    """The real A1 behind the bridge; a dry run unless `live`."""

    kind = "real"
    dt_s = 0.001

    def __init__(self, sdk: ModuleType, live: bool):
        self.sdk, self.live = sdk, live
        self.udp = sdk.UDP(LOWLEVEL, LOCAL_PORT, ROBOT_IP, ROBOT_PORT)
        self.safety = sdk.Safety(sdk.LeggedType.A1)
        self.low_cmd, self.low_state = sdk.LowCmd(), sdk.LowState()
        self.udp.InitCmdData(self.low_cmd)
        self.tick = 0
        self._receive()
        self.sent = 0
        self.packed = 0

    @classmethod
    def open(cls, live: bool) -> HardwarePlant:
        """Open the robot through the SDK binding (`live`: really send torques); raises ImportError without it."""
        try:
            import robot_interface  # unitree_legged_sdk's python_wrapper
        except ImportError:
            raise ImportError("--hardware needs unitree_legged_sdk 3.2/3.3's Python binding `robot_interface` "
                              "(build the SDK's python_wrapper and put it on PYTHONPATH); it is not installed") \
                from None
        return cls(robot_interface, live)

    def describe(self) -> dict:
        """Whether torques are sent, for `info`."""
        return {"live": self.live}

    def read_state(self) -> RobotState:
        """The state of the last LowState received (one is received at open and every step)."""
        return read_low_state(self.low_state, self.tick, self.tick * self.dt_s)

    def _receive(self) -> None:
        self.udp.Recv()
        self.udp.GetRecv(self.low_state)

    def step(self, cmd: JointCommand, mode: int) -> None:
        """One tick: receive the state, pack the gate's command, send it only when live."""
        self._receive()
        fill_low_cmd(self.low_cmd, cmd, mode)
        self.packed += 1
        if self.live:
            self.safety.PositionLimit(self.low_cmd)
            self.safety.PowerProtect(self.low_cmd, self.low_state, POWER_PROTECT_LEVEL)
            self.udp.SetSend(self.low_cmd)
            self.udp.Send()
            self.sent += 1
        self.tick += 1

    def close(self) -> None:
        """Nothing to release: the SDK's UDP object closes with the process."""
