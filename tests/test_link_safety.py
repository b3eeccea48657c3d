"""The bridge's command gate and watchdog, driven with an explicit clock."""

from __future__ import annotations

import math

import numpy as np
import pytest

from a1studio.link import protocol as p
from a1studio.link.safety import SafetyConfig, SafetyGate
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, STAND_Q_RAD, TORQUE_LIMIT_NM, JointCommand

Q = STAND_Q_RAD.copy()


def hold(kp: float = 60.0, tau: float = 1.0) -> JointCommand:
    return JointCommand(q_des_rad=Q.copy(), kp_nm_per_rad=np.full(12, kp), kd_nms_per_rad=np.full(12, 2.0),
                        tau_ff_nm=np.full(12, tau))


def armed_gate(**config) -> SafetyGate:
    gate = SafetyGate(SafetyConfig(**config))
    gate.arm(0.0)
    return gate


def is_damping(cmd: JointCommand, q=Q) -> bool:
    return bool(np.array_equal(cmd.q_des_rad, q) and not cmd.kp_nm_per_rad.any() and not cmd.tau_ff_nm.any()
                and np.all(cmd.kd_nms_per_rad == 1.5))


def test_starts_disarmed_and_passive_and_refuses_commands():
    gate = SafetyGate()
    assert gate.mode == p.MODE_PASSIVE and not gate.armed
    assert not gate.submit(p.pack_cmd(1, hold()), 0.0)
    assert gate.counters.rejected["disarmed"] == 1
    cmd = gate.update(0.0, Q)
    assert not cmd.kp_nm_per_rad.any() and not cmd.kd_nms_per_rad.any() and not cmd.tau_ff_nm.any()


def test_arm_holds_damping_then_a_command_goes_active():
    gate = armed_gate()
    assert gate.mode == p.MODE_DAMPING and is_damping(gate.update(0.0, Q))
    assert gate.submit(p.pack_cmd(1, hold(tau=2.0)), 0.001)
    out = gate.update(0.002, Q)
    assert gate.mode == p.MODE_ACTIVE and np.all(out.tau_ff_nm == 2.0) and np.all(out.kp_nm_per_rad == 60.0)
    assert gate.counters.accepted == 1 and gate.last_cmd_seq == 1


def test_each_bad_message_is_counted_by_cause_and_changes_nothing():
    gate = armed_gate()
    assert gate.submit(p.pack_cmd(10, hold(tau=2.0)), 0.0)
    nan = hold()
    nan.q_des_rad[0] = math.nan
    good = p.pack_cmd(11, hold(tau=-5.0))
    bad = {
        "malformed": b"\x00" * len(good),
        "version": good[:2] + bytes([p.VERSION + 1]) + good[3:],
        "replay": p.pack_cmd(10, hold(tau=-5.0)),
        "non_finite": p.pack_cmd(12, nan),
        "size": good + bytes(2000),
        "type": p.pack_estop(13),
    }
    for cause, data in bad.items():
        assert not gate.submit(data, 0.001), cause
    assert gate.counters.rejected == dict.fromkeys(p.REJECT_CAUSES, 0) | dict.fromkeys(bad, 1)
    assert gate.counters.accepted == 1 and gate.last_cmd_seq == 10
    assert np.all(gate.update(0.002, Q).tau_ff_nm == 2.0)  # the robot still gets the last good command


def test_targets_torques_and_gains_are_clipped():
    gate = armed_gate(kp_max=100.0, kd_max=5.0)
    wild = JointCommand(q_des_rad=np.full(12, 10.0), dq_des_radps=np.full(12, -100.0),
                        kp_nm_per_rad=np.full(12, 1e4), kd_nms_per_rad=np.full(12, -3.0), tau_ff_nm=np.full(12, 500.0))
    assert gate.submit(p.pack_cmd(1, wild), 0.0)
    out = gate.update(0.0, Q)
    np.testing.assert_array_equal(out.q_des_rad, JOINT_UPPER_RAD)
    assert np.all(out.tau_ff_nm == TORQUE_LIMIT_NM) and np.all(out.kp_nm_per_rad == 100.0)
    assert np.all(out.kd_nms_per_rad == 0.0) and np.all(out.dq_des_radps == -21.0)
    assert gate.counters.clipped == 1
    low = hold()
    low.q_des_rad[:] = -10.0
    gate.submit(p.pack_cmd(2, low), 0.0)
    np.testing.assert_array_equal(gate.update(0.0, Q).q_des_rad, JOINT_LOWER_RAD)
    gate.submit(p.pack_cmd(3, hold()), 0.0)
    assert gate.counters.clipped == 2  # an in-range command is not counted


def test_stale_command_drops_to_damping_at_50_ms_then_passive_after_1_s():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 1.0)
    gate.update(1.049, Q)
    assert gate.mode == p.MODE_ACTIVE
    q_now = Q + 0.1
    assert is_damping(gate.update(1.051, q_now), q_now)
    assert gate.mode == p.MODE_DAMPING and gate.counters.stale_trips == 1 and gate.last_trip == "stale"
    assert 50.0 < gate.last_trip_cmd_age_ms < 52.0
    gate.update(2.0, Q)
    assert gate.mode == p.MODE_DAMPING and gate.armed
    gate.update(2.052, Q)
    assert gate.mode == p.MODE_PASSIVE and not gate.armed
    assert not gate.submit(p.pack_cmd(2, hold()), 2.1) and gate.counters.rejected["disarmed"] == 1


def test_commands_resuming_within_the_damping_window_recover_active():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.update(0.2, Q)
    assert gate.mode == p.MODE_DAMPING
    assert gate.submit(p.pack_cmd(2, hold()), 0.3)
    gate.update(0.301, Q)
    assert gate.mode == p.MODE_ACTIVE


def test_a_shorter_time_to_live_wins():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold(), ttl_ms=10), 0.0)
    gate.update(0.009, Q)
    assert gate.mode == p.MODE_ACTIVE
    gate.update(0.011, Q)
    assert gate.mode == p.MODE_DAMPING


def test_losing_the_controller_damps_at_once_and_disarms():
    gate = armed_gate()
    gate.controller_presence(True, 0.0)
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.controller_presence(False, 0.003)
    assert gate.mode == p.MODE_DAMPING and not gate.armed and gate.counters.liveliness_trips == 1
    assert gate.last_trip == "liveliness" and gate.last_trip_cmd_age_ms == pytest.approx(3.0)
    assert is_damping(gate.update(0.004, Q))
    assert not gate.submit(p.pack_cmd(2, hold()), 0.005)


def test_estop_latches_until_an_explicit_arm():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.estop(0.01)
    for k in range(2, 50):
        assert not gate.submit(p.pack_cmd(k, hold(tau=20.0)), 0.01 + k * 0.002)
        assert gate.mode != p.MODE_ACTIVE
        assert not gate.update(0.01 + k * 0.002, Q).tau_ff_nm.any()
    assert gate.counters.rejected["estopped"] == 48 and gate.estopped
    gate.disarm(0.2)
    assert gate.estopped  # disarming does not clear the latch
    gate.arm(0.3)
    assert not gate.estopped and gate.submit(p.pack_cmd(1, hold(tau=20.0)), 0.301)  # fresh seq window
    assert np.all(gate.update(0.302, Q).tau_ff_nm == 20.0)


def test_status_reports_the_gate():
    gate = armed_gate()
    gate.submit(p.pack_cmd(4, hold()), 1.0)
    gate.submit(b"junk", 1.0)
    status = gate.status(seq=2, tick=500, now_s=1.012)
    assert status.mode == p.MODE_ACTIVE and status.armed and status.last_cmd_seq == 4
    assert status.cmd_age_ms == pytest.approx(12.0) and status.rejected["malformed"] == 1
    assert p.unpack_status(p.pack_status(status)).as_dict()["rejected"]["malformed"] == 1


def test_config_is_validated():
    with pytest.raises(ValueError, match="stale-ms"):
        SafetyGate(SafetyConfig(stale_ms=0.0))


def test_arming_long_after_an_estop_waits_afresh_for_the_first_command():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.estop(0.01)
    gate.update(0.5, Q)  # still damping, e-stopped (passive comes 1 s after the last command)
    gate.arm(5.0)  # re-armed seconds later, while still holding damping
    assert is_damping(gate.update(5.05, Q)) and gate.armed  # not dropped to passive on the spot
    assert gate.submit(p.pack_cmd(1, hold(tau=3.0)), 5.1)
    assert gate.mode == p.MODE_ACTIVE and np.all(gate.update(5.101, Q).tau_ff_nm == 3.0)
