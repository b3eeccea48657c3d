"""The A1 hardware adapter against the SDK 3.2/3.3 low-level field layout, without a robot."""

from __future__ import annotations

import ctypes
import struct
import subprocess
import sys
from types import SimpleNamespace

import numpy as np

from a1studio.link import protocol as p
from a1studio.link.hardware import (
    MODE_SERVO,
    POS_STOP_F,
    VEL_STOP_F,
    A1LowCmd,
    A1LowState,
    HardwarePlant,
    fill_low_cmd,
    read_low_state,
)
from a1studio.robot import JointCommand

HEAD_BYTES = 1 + 2 + 2 + 4 + 1  # levelFlag, commVersion, robotID, SN, bandWidth
MOTOR_CMD_BYTES, MOTOR_STATE_BYTES, IMU_BYTES = 33, 38, 53


def test_struct_sizes_follow_the_documented_layout():
    assert ctypes.sizeof(A1LowCmd) == HEAD_BYTES + 20 * MOTOR_CMD_BYTES + 4 * 3 + 40 + 4 + 4
    assert ctypes.sizeof(A1LowState) == HEAD_BYTES + IMU_BYTES + 20 * MOTOR_STATE_BYTES + 8 + 8 + 4 + 40 + 4 + 4


def command() -> JointCommand:
    i = np.arange(12, dtype=float)
    return JointCommand(q_des_rad=0.1 * i, dq_des_radps=-0.2 * i, kp_nm_per_rad=10 + i, kd_nms_per_rad=1 + 0.5 * i,
                        tau_ff_nm=3 - i)


def test_low_cmd_bytes_hold_each_motor_in_sdk_order():
    low = A1LowCmd()
    cmd = command()
    fill_low_cmd(low, cmd, p.MODE_ACTIVE)
    raw = bytes(low)
    assert raw[0] == 0xFF  # low level
    for i in range(12):
        mode, q, dq, tau, kp, kd = struct.unpack_from("<B5f", raw, HEAD_BYTES + MOTOR_CMD_BYTES * i)
        assert mode == MODE_SERVO
        np.testing.assert_allclose([q, dq, tau, kp, kd], [cmd.q_des_rad[i], cmd.dq_des_radps[i], cmd.tau_ff_nm[i],
                                                          cmd.kp_nm_per_rad[i], cmd.kd_nms_per_rad[i]], rtol=1e-6)
    unused = raw[HEAD_BYTES + 12 * MOTOR_CMD_BYTES:HEAD_BYTES + 20 * MOTOR_CMD_BYTES]
    assert unused == bytes(len(unused))  # motors 12..19 do not exist on the A1


def test_passive_is_the_sdk_idle_form():
    low = A1LowCmd()
    fill_low_cmd(low, command(), p.MODE_PASSIVE)
    for i in range(12):
        mode, q, dq, tau, kp, kd = struct.unpack_from("<B5f", bytes(low), HEAD_BYTES + MOTOR_CMD_BYTES * i)
        assert mode == MODE_SERVO and (tau, kp, kd) == (0.0, 0.0, 0.0)
        assert q == np.float32(POS_STOP_F) and dq == VEL_STOP_F


def low_state_bytes() -> bytes:
    """A LowState written field by field at the documented offsets."""
    raw = bytearray(ctypes.sizeof(A1LowState))
    imu = HEAD_BYTES
    struct.pack_into("<4f3f3f3f", raw, imu, 0.9, 0.1, -0.2, 0.3, 0.01, 0.02, 0.03, 0.5, -0.4, 9.7, 0, 0, 0)
    motors = imu + IMU_BYTES
    for i in range(12):
        struct.pack_into("<B7f", raw, motors + MOTOR_STATE_BYTES * i, MODE_SERVO, 0.1 * i, -0.05 * i, 0.0, 2.0 - i,
                         0, 0, 0)
    feet = motors + 20 * MOTOR_STATE_BYTES
    struct.pack_into("<4h4hI", raw, feet, 10, 20, 30, 40, 0, 0, 0, 0, 123456)
    return bytes(raw)


def test_low_state_fields_map_to_robot_state():
    low = A1LowState.from_buffer_copy(low_state_bytes())
    assert low.tick == 123456
    state = read_low_state(low, tick=7, time_s=0.007)
    np.testing.assert_allclose(state.q_rad, 0.1 * np.arange(12), rtol=1e-6)
    np.testing.assert_allclose(state.dq_radps, -0.05 * np.arange(12), rtol=1e-6)
    np.testing.assert_allclose(state.tau_est_nm, 2.0 - np.arange(12), rtol=1e-6)
    np.testing.assert_allclose(state.quat_wxyz, [0.9, 0.1, -0.2, 0.3], rtol=1e-6)
    np.testing.assert_allclose(state.gyro_radps, [0.01, 0.02, 0.03], rtol=1e-6)
    np.testing.assert_allclose(state.acc_mps2, [0.5, -0.4, 9.7], rtol=1e-6)
    np.testing.assert_array_equal(state.foot_force_n, [10, 20, 30, 40])
    assert (state.tick, state.time_s) == (7, 0.007)


class RecordingUDP:
    """Stands in for the SDK's UDP socket: hands out a fixed LowState, records what would be sent."""

    def __init__(self, *address):
        self.address, self.calls, self.sent = address, [], []

    def InitCmdData(self, cmd):
        self.calls.append("InitCmdData")

    def Recv(self):
        self.calls.append("Recv")

    def GetRecv(self, state):
        ctypes.memmove(ctypes.addressof(state), low_state_bytes(), ctypes.sizeof(A1LowState))

    def SetSend(self, cmd):
        self.sent.append(bytes(cmd))

    def Send(self):
        self.calls.append("Send")


class RecordingSafety:
    def __init__(self, legged_type):
        self.calls = []

    def PositionLimit(self, cmd):
        self.calls.append("PositionLimit")

    def PowerProtect(self, cmd, state, level):
        self.calls.append(("PowerProtect", level))


def sdk_stand_in():
    return SimpleNamespace(UDP=RecordingUDP, Safety=RecordingSafety, LowCmd=A1LowCmd, LowState=A1LowState,
                           LeggedType=SimpleNamespace(A1="A1"))


def test_dry_run_packs_but_never_sends():
    plant = HardwarePlant(sdk_stand_in(), live=False)
    for _ in range(20):
        plant.step(command(), p.MODE_ACTIVE)
    state = plant.read_state()
    assert state.tick == 20 and plant.packed == 20 and plant.sent == 0
    assert plant.udp.sent == [] and "Send" not in plant.udp.calls and plant.safety.calls == []
    np.testing.assert_allclose(state.q_rad, 0.1 * np.arange(12), rtol=1e-6)


def test_live_sends_through_the_sdk_safety_helpers():
    plant = HardwarePlant(sdk_stand_in(), live=True)
    plant.step(command(), p.MODE_ACTIVE)
    assert plant.udp.calls.count("Send") == 1 and len(plant.udp.sent) == 1
    assert plant.safety.calls == ["PositionLimit", ("PowerProtect", 1)]
    mode, q, *_ = struct.unpack_from("<B5f", plant.udp.sent[0], HEAD_BYTES + MOTOR_CMD_BYTES * 3)
    assert mode == MODE_SERVO and q == np.float32(0.3)
    assert plant.udp.address == (0xFF, 8080, "192.168.123.10", 8007)


def test_hardware_without_the_sdk_says_what_is_missing():
    out = subprocess.run([sys.executable, "-m", "a1studio.cli", "bridge", "--hardware", "--listen",
                          "tcp/127.0.0.1:0"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "robot_interface" in out.stderr and "unitree_legged_sdk" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
