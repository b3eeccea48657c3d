"""The hardware plant over real UDP sockets on 127.0.0.1, with a plain socket standing where the robot is.

The plant under test is `HardwarePlant` (the bridge's driver of the real
A1); the robot's side is a bound UDP socket that sends state datagrams made
with `a1_wire.encode_state` and reads what the plant sends.
"""

from __future__ import annotations

import contextlib
import select
import socket
import subprocess
import sys
from collections.abc import Iterator

import numpy as np
import pytest
from hardware_fixture import free_udp_port

from a1studio.control.estimator import StateEstimator
from a1studio.link import a1_wire as wire
from a1studio.link import protocol as p
from a1studio.link.feet import FootCalibration
from a1studio.link.hardware import HardwarePlant, UdpConfig, tick_advanced
from a1studio.link.remote import RemoteState, encode_remote
from a1studio.robot import STAND_Q_RAD, JointCommand, RobotState


class Robot:
    """The robot's end of the link: a UDP socket on 127.0.0.1 that sends states to the plant."""

    def __init__(self, plant_port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.5)
        self.port = self.sock.getsockname()[1]
        self.plant_port = plant_port

    def send(self, tick: int, **fields) -> None:
        self.send_bytes(wire.encode_state({"tick": tick, **fields}))

    def send_bytes(self, data: bytes) -> None:
        self.sock.sendto(data, ("127.0.0.1", self.plant_port))

    def received(self) -> list[dict]:
        """Every command datagram that arrived, decoded."""
        frames = []
        self.sock.settimeout(0.05)
        while True:
            try:
                frames.append(wire.decode_cmd(self.sock.recv(2048)))
            except TimeoutError:
                return frames


@contextlib.contextmanager
def plant_and_robot(feet: FootCalibration | None = None, **config) -> Iterator[tuple[HardwarePlant, Robot]]:
    local = free_udp_port()
    robot = Robot(local)
    plant = HardwarePlant(UdpConfig(robot_ip="127.0.0.1", robot_port=robot.port, local_port=local, **config), feet)
    try:
        yield plant, robot
    finally:
        plant.close()
        robot.sock.close()


def settle(plant: HardwarePlant):
    """`sense()` once the datagrams sent so far have arrived (loopback: well within 50 ms)."""
    select.select([plant.sock], [], [], 0.05)
    return plant.sense()


def motor_states(q: np.ndarray, temperature: int = 40) -> list[dict]:
    return [{"q": float(q[i]), "dq": 0.1 * i, "tauEst": -0.5 * i, "temperature": temperature} for i in range(12)]


def test_states_become_robot_state_and_only_advancing_ticks_are_fresh():
    with plant_and_robot() as (plant, robot):
        assert not plant.sense().fresh  # nothing heard yet
        remote = RemoteState(frozenset({"L2", "B"}), lx=0.5, ly=-0.25)
        robot.send(
            1000,
            motorState=motor_states(STAND_Q_RAD),
            imu={
                "quaternion": [0.9, 0.1, -0.2, 0.3],
                "gyroscope": [0.01, 0.02, 0.03],
                "accelerometer": [0.5, -0.4, 9.7],
            },
            footForce=[150, -30, 100, 20],
            wirelessRemote=list(encode_remote(remote)),
        )
        sensed = settle(plant)
        assert sensed.fresh and sensed.robot_tick == 1000 and plant.rx_valid == 1
        s = sensed.state
        np.testing.assert_allclose(s.q_rad, STAND_Q_RAD, rtol=1e-6)
        np.testing.assert_allclose(s.dq_radps, 0.1 * np.arange(12), rtol=1e-6)
        np.testing.assert_allclose(s.tau_est_nm, np.round(-0.5 * np.arange(12) * 256) / 256)
        np.testing.assert_allclose(s.quat_wxyz, [0.9, 0.1, -0.2, 0.3], rtol=1e-6)
        np.testing.assert_allclose(s.acc_mps2, [0.5, -0.4, 9.7], rtol=1e-6)
        np.testing.assert_array_equal(sensed.temperature_c, np.full(12, 40.0))
        assert sensed.foot_raw == (150, -30, 100, 20) and np.isnan(s.foot_force_n).all() and not sensed.feet_calibrated
        assert sensed.remote == RemoteState(frozenset({"L2", "B"}), lx=0.5, ly=-0.25)
        robot.send(1000)  # the same tick again: valid, but the robot's clock did not move
        assert not settle(plant).fresh and plant.rx_valid == 2
        robot.send(3000)
        assert settle(plant).fresh


def test_bad_datagrams_are_counted_and_the_last_good_state_stays():
    with plant_and_robot() as (plant, robot):
        robot.send(5, motorState=motor_states(STAND_Q_RAD))
        settle(plant)
        good = wire.encode_state({"tick": 6, "motorState": motor_states(np.zeros(12))})
        robot.send_bytes(good[:-1])
        robot.send_bytes(good + b"\x00")
        robot.send_bytes(good[:100] + bytes([good[100] ^ 1]) + good[101:])
        sensed = settle(plant)
        assert plant.rx_bad == 3 and plant.rx_valid == 1 and not sensed.fresh
        np.testing.assert_allclose(sensed.state.q_rad, STAND_Q_RAD, rtol=1e-6)


def test_calibrated_feet_read_newtons():
    feet = FootCalibration((100.0, -20.0, 50.0, 0.0), (0.5, 0.25, 1.0, 2.0))
    with plant_and_robot(feet) as (plant, robot):
        robot.send(1, footForce=[140, -20, 45, 30])
        sensed = settle(plant)
        assert sensed.feet_calibrated
        np.testing.assert_allclose(sensed.state.foot_force_n, [20.0, 0.0, 0.0, 60.0])  # below the zero reads 0 N


def test_an_incomplete_calibration_is_refused():
    with pytest.raises(ValueError, match="calibrate-feet scale"):
        HardwarePlant(UdpConfig(robot_ip="127.0.0.1", local_port=free_udp_port()), FootCalibration((0, 0, 0, 0)))


def test_uncalibrated_nan_feet_leave_contact_to_the_gait_schedule():
    """NaN feet never read as pressing, so the estimator falls back to the schedule (all four are NaN)."""
    state = RobotState(foot_force_n=np.full(4, np.nan))
    estimator = StateEstimator()
    estimator.update(state, np.ones(4, bool), 0.001)
    height = estimator.pos_m[2]
    swing_rr = np.array([True, True, False, True])
    for _ in range(50):
        est = estimator.update(state, swing_rr, 0.001)
    assert np.isfinite(est.pos_m).all() and est.pos_m[2] == pytest.approx(height, abs=1e-3)
    np.testing.assert_array_equal(estimator._was_contact, swing_rr)  # the schedule, not "all in the air"


def test_a_dry_run_sends_nothing_and_live_sends_the_sdk_forms():
    cmd = JointCommand(
        q_des_rad=STAND_Q_RAD + 0.01,
        dq_des_radps=np.full(12, 0.5),
        kp_nm_per_rad=np.full(12, 60.0),
        kd_nms_per_rad=np.full(12, 2.5),
        tau_ff_nm=np.linspace(-3, 3, 12),
    )
    with plant_and_robot() as (plant, robot):
        for mode in (p.MODE_PASSIVE, p.MODE_DAMPING, p.MODE_ACTIVE):
            plant.step(cmd, mode)
        assert robot.received() == [] and plant.tx_frames == 0 and plant.tick == 3
    with plant_and_robot(live=True) as (plant, robot):
        plant.step(cmd, p.MODE_PASSIVE)
        plant.step(JointCommand.damping(STAND_Q_RAD, 1.5), p.MODE_DAMPING)
        plant.step(cmd, p.MODE_ACTIVE)
        passive, damping, active = robot.received()
    idle = wire.decode_cmd(wire.encode_cmd(wire.init_cmd()))["motorCmd"][0]
    assert all(m == idle for m in passive["motorCmd"]) and passive["levelFlag"] == 0xFF
    for i in range(12):
        m = damping["motorCmd"][i]
        assert (m["Kp"], m["tau"], m["Kd"], m["mode"]) == (0.0, 0.0, 1.5, wire.MODE_SERVO)
        m = active["motorCmd"][i]
        assert m["q"] == pytest.approx(STAND_Q_RAD[i] + 0.01, rel=1e-6) and m["dq"] == 0.5
        assert (m["Kp"], m["Kd"]) == (60.0, 2.5) and m["tau"] == pytest.approx(cmd.tau_ff_nm[i], abs=1 / 256)
    assert all(m == idle for m in active["motorCmd"][12:])  # slots 12..19 stay idle


def test_close_sends_damping_frames_when_live_and_nothing_when_dry():
    with plant_and_robot(live=True, close_frames=5) as (plant, robot):
        robot.send(1, motorState=motor_states(STAND_Q_RAD))
        settle(plant)
        plant.close()
        frames = robot.received()
        plant.close()  # a second close is a no-op
    assert len(frames) == 5 and plant.tx_frames == 5
    assert all(all(m["Kp"] == 0.0 and m["tau"] == 0.0 and m["Kd"] == 1.5 for m in f["motorCmd"][:12]) for f in frames)
    with plant_and_robot(close_frames=5) as (plant, robot):
        plant.close()
        assert robot.received() == []


def test_sending_to_a_closed_port_is_counted_not_raised():
    port = free_udp_port()  # nothing listens there
    with plant_and_robot(live=True) as (plant, _):
        plant.sock.connect(("127.0.0.1", port))
        for _ in range(5):
            plant.step(JointCommand(), p.MODE_PASSIVE)
            plant.sense()
        assert plant.tx_frames + plant.tx_errors == 5 and plant.rx_valid == 0


def test_tick_advance_wraps_at_32_bits():
    assert tick_advanced(5, None) and tick_advanced(6, 5) and not tick_advanced(5, 5) and not tick_advanced(4, 5)
    assert tick_advanced(3, 2**32 - 2)  # wrapped forward
    assert not tick_advanced(2**32 - 2, 3)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (dict(robot_ip="192.168.123"), "--robot-ip"),
        (dict(robot_ip="robot.local"), "--robot-ip"),
        (dict(robot_port=0), "--robot-port"),
        (dict(local_port=70000), "--local-port"),
        (dict(reply_wait_s=0.5), "needs --live"),
    ],
)
def test_bad_udp_settings_say_which_flag(config, message):
    with pytest.raises(ValueError, match=message):
        HardwarePlant(UdpConfig(**config))


def test_a_taken_local_port_is_a_clear_error():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("0.0.0.0", 0))
        port = taken.getsockname()[1]
        with pytest.raises(ValueError, match=f"--local-port {port}.*another bridge"):
            HardwarePlant(UdpConfig(robot_ip="127.0.0.1", local_port=port))


def test_the_hardware_bridge_imports_no_simulator_and_no_compiler():
    code = (
        "import sys; import a1studio.link.bridge, a1studio.link.hardware, a1studio.link.cli, "
        "a1studio.link.bridge_record; "
        "print('mujoco' in sys.modules, 'numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "False False", out.stderr
