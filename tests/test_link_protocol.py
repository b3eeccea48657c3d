"""The zenoh link's wire format: round trips, exact sizes, and every kind of bad message."""

from __future__ import annotations

import math
import random
import struct

import numpy as np
import pytest

from a1studio.link import protocol as p
from a1studio.link.remote import RemoteState
from a1studio.robot import JointCommand, RobotState


def a_state() -> RobotState:
    rng = np.random.default_rng(1)
    return RobotState(
        time_s=1.234,
        tick=1234,
        q_rad=rng.normal(size=12),
        dq_radps=rng.normal(size=12),
        tau_est_nm=rng.normal(size=12),
        quat_wxyz=np.array([0.9, 0.1, -0.2, 0.3]),
        gyro_radps=rng.normal(size=3),
        acc_mps2=rng.normal(size=3),
        foot_force_n=rng.uniform(0, 80, 4),
    )


def a_command() -> JointCommand:
    rng = np.random.default_rng(2)
    return JointCommand(*(rng.normal(size=12) for _ in range(5)))


def test_state_round_trip_is_exact_to_float32():
    state = a_state()
    data = p.pack_state(7, state, last_cmd_seq=41, robot_tick=2**32 - 5, foot_raw=(-3, 140, 900, 32767))
    assert len(data) == p.HEADER.size + 8 + 8 + 8 + 4 + 1 + 50 * 4 + 4 * 2 == 249
    msg = p.unpack_state(data)
    assert (msg.seq, msg.last_cmd_seq, msg.state.tick, msg.state.time_s) == (7, 41, 1234, 1.234)
    assert (msg.robot_tick, msg.feet_calibrated, msg.foot_raw) == (2**32 - 5, True, (-3, 140, 900, 32767))
    for name in ("q_rad", "dq_radps", "tau_est_nm", "quat_wxyz", "gyro_radps", "acc_mps2", "foot_force_n"):
        expected = getattr(state, name).astype(np.float32).astype(float)
        np.testing.assert_array_equal(getattr(msg.state, name), expected, err_msg=name)


def test_uncalibrated_feet_travel_as_nan_and_nowhere_else():
    state = a_state()
    state.foot_force_n[:] = math.nan
    msg = p.unpack_state(p.pack_state(1, state, 0, feet_calibrated=False, foot_raw=(1, 2, 3, 4)))
    assert not msg.feet_calibrated and np.isnan(msg.state.foot_force_n).all() and msg.foot_raw == (1, 2, 3, 4)
    assert cause_of(p.pack_state(1, state, 0, feet_calibrated=True), p.unpack_state) == "non_finite"
    state.gyro_radps[1] = math.nan
    assert cause_of(p.pack_state(1, state, 0, feet_calibrated=False), p.unpack_state) == "non_finite"


def test_remote_round_trip():
    remote = RemoteState(frozenset({"L2", "B", "up"}), lx=0.5, ly=-1.0, rx=0.25, ry=0.0, l2=0.75)
    msg = p.unpack_remote(p.pack_remote(9, 123456, remote))
    assert (msg.seq, msg.robot_tick, msg.remote) == (9, 123456, remote)
    nan = RemoteState(lx=math.nan)
    assert cause_of(p.pack_remote(1, 0, nan), p.unpack_remote) == "non_finite"


def test_command_round_trip_keeps_fields_apart():
    cmd = a_command()
    msg = p.unpack_cmd(p.pack_cmd(99, cmd, mode=p.MODE_DAMPING, ttl_ms=20))
    assert (msg.seq, msg.mode, msg.ttl_ms) == (99, p.MODE_DAMPING, 20)
    for name in ("q_des_rad", "dq_des_radps", "kp_nm_per_rad", "kd_nms_per_rad", "tau_ff_nm"):
        np.testing.assert_allclose(getattr(msg.command, name), getattr(cmd, name), rtol=1e-6, err_msg=name)


def test_layout_is_little_endian_header_first():
    data = p.pack_cmd(0x0102030405060708, JointCommand())
    assert data[:2] == b"A1" and data[2] == p.VERSION and data[3] == p.MSG_CMD
    assert data[4:12] == bytes([8, 7, 6, 5, 4, 3, 2, 1])
    # the first float of the body (after mode B and ttl H) is q_des[0]
    data = p.pack_cmd(1, JointCommand(q_des_rad=np.arange(12) + 0.5))
    assert struct.unpack_from("<f", data, 12 + 3)[0] == 0.5


def test_status_round_trip_with_counters():
    rejected = {cause: i + 1 for i, cause in enumerate(p.REJECT_CAUSES)}
    trips = {cause: 10 + i for i, cause in enumerate(p.TRIP_CAUSES[1:])}
    status = p.StatusMsg(
        seq=3,
        mode=p.MODE_ACTIVE,
        armed=True,
        estopped=False,
        controller_alive=True,
        robot_lost=True,
        tick=10,
        last_cmd_seq=9,
        cmd_age_ms=1.5,
        robot_age_ms=12.0,
        accepted=100,
        clipped=2,
        overruns=5,
        trips=trips,
        rejected=rejected,
        last_trip="velocity",
        last_trip_cmd_age_ms=3.25,
        last_trip_value=31.5,
        last_trip_joint=7,
        robot_tick=2**32 - 1,
        rx_valid=70,
        rx_bad=3,
        tx_frames=81,
        link_security="insecure",
    )
    assert p.unpack_status(p.pack_status(status)) == status
    never = p.unpack_status(p.pack_status(p.StatusMsg()))
    assert never.cmd_age_ms == math.inf and never.as_dict()["cmd_age_ms"] is None
    assert never.as_dict()["robot_age_ms"] is None and never.as_dict()["last_trip_value"] is None
    view = status.as_dict()
    assert view["mode"] == "active" and view["watchdog_trips"] == 10 + 11 and view["rejected"]["replay"] == 6
    assert view["robot_lost"] is True and view["trips"]["velocity"] == trips["velocity"]
    assert view["link_security"] == "insecure" and never.link_security == "plain"
    assert (view["last_trip"], view["last_trip_value"], view["last_trip_unit"], view["last_trip_joint"]) == (
        "velocity",
        31.5,
        "rad/s",
        "RR_thigh",
    )
    with pytest.raises(p.ProtocolError, match="joint"):
        p.unpack_status(p.pack_status(p.StatusMsg(last_trip_joint=12)))


def test_estop_arm_and_truth_round_trip():
    assert p.unpack_estop(p.pack_estop(1, "cli")) == "cli"
    assert p.unpack_arm(p.pack_arm(1, True)) is True and p.unpack_arm(p.pack_arm(2, False)) is False
    truth = p.unpack_truth(p.pack_truth(4, 77, [1, 2, 3], [1, 0, 0, 0], [0.1, 0, 0], [0, 0, 0.2], 0.05))
    assert truth.tick == 77 and truth.ground_z_m == 0.05 and list(truth.pos_m) == [1, 2, 3]


def cause_of(data: bytes, unpack=p.unpack_cmd) -> str:
    with pytest.raises(p.ProtocolError) as err:
        unpack(data)
    return err.value.cause


def test_every_bad_command_is_rejected_with_its_cause():
    good = p.pack_cmd(5, a_command())
    garbage = b"\x00\x00" + random.Random(0).randbytes(len(good) - 2)
    assert cause_of(garbage) == "malformed"
    assert cause_of(b"") == "malformed"
    assert cause_of(good[:5]) == "malformed"
    assert cause_of(good[:2] + bytes([p.VERSION + 1]) + good[3:]) == "version"
    assert cause_of(p.pack_state(1, a_state(), 0)) == "type"
    assert cause_of(good + b"\x00") == "size"
    assert cause_of(good[:-4]) == "size"
    assert cause_of(good + bytes(4096)) == "size"
    assert cause_of(good[:12] + bytes([7]) + good[13:]) == "malformed"  # mode 7 does not exist
    for bad in (math.nan, math.inf, -math.inf):
        cmd = a_command()
        cmd.tau_ff_nm[3] = bad
        assert cause_of(p.pack_cmd(6, cmd)) == "non_finite"
    assert p.unpack_cmd(good).seq == 5  # and the good one still passes


def test_state_with_nan_is_rejected():
    state = a_state()
    state.q_rad[0] = math.nan
    assert cause_of(p.pack_state(1, state, 0), p.unpack_state) == "non_finite"


def test_keys_refuse_wildcards_in_the_robot_id():
    assert p.keys("dog1")["cmd"] == "a1studio/dog1/cmd"
    assert p.keys("dog1")["alive/controller"] == "a1studio/dog1/alive/controller"
    for bad in ("", "a/b", "*", "a$"):
        with pytest.raises(ValueError, match="robot-id"):
            p.keys(bad)
