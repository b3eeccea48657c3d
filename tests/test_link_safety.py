"""The bridge's command gate, watchdog, ramp and robot limits, driven with an explicit clock."""

from __future__ import annotations

import math

import numpy as np
import pytest

from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.link import protocol as p
from a1studio.link.limits import LimitConfig, RobotReading, roll_pitch_yaw_rad, tilt_deg
from a1studio.link.safety import SafetyConfig, SafetyGate
from a1studio.robot import JOINT_LOWER_RAD, JOINT_UPPER_RAD, STAND_Q_RAD, TORQUE_LIMIT_NM, JointCommand

Q = STAND_Q_RAD.copy()
LEVEL = np.array([1.0, 0.0, 0.0, 0.0])


def at(q=Q, dq=None, tau=None, quat=LEVEL, temperature=None, fresh=True) -> RobotReading:
    """A robot reading: joint angles q, speeds dq, torques tau (zeros by default), level, fresh."""
    zeros = np.zeros(12)
    return RobotReading(
        np.asarray(q, dtype=float),
        zeros if dq is None else np.asarray(dq, dtype=float),
        zeros if tau is None else np.asarray(tau, dtype=float),
        np.asarray(quat, dtype=float),
        None if temperature is None else np.asarray(temperature, dtype=float),
        fresh,
    )


def hold(kp: float = 60.0, tau: float = 1.0) -> JointCommand:
    return JointCommand(
        q_des_rad=Q.copy(), kp_nm_per_rad=np.full(12, kp), kd_nms_per_rad=np.full(12, 2.0), tau_ff_nm=np.full(12, tau)
    )


def armed_gate(**config) -> SafetyGate:
    """A gate armed at t = 0 after one fresh reading; no ramp unless asked (the ramp has its own tests)."""
    config.setdefault("ramp_s", 0.0)
    gate = SafetyGate(SafetyConfig(**config))
    gate.update(0.0, at())
    assert gate.arm(0.0) == ""
    return gate


def is_damping(cmd: JointCommand, q=Q) -> bool:
    return bool(
        np.array_equal(cmd.q_des_rad, q)
        and not cmd.kp_nm_per_rad.any()
        and not cmd.tau_ff_nm.any()
        and np.all(cmd.kd_nms_per_rad == 1.5)
    )


def test_starts_disarmed_and_passive_and_refuses_commands():
    gate = SafetyGate()
    assert gate.mode == p.MODE_PASSIVE and not gate.armed
    assert not gate.submit(p.pack_cmd(1, hold()), 0.0)
    assert gate.counters.rejected["disarmed"] == 1
    cmd = gate.update(0.0, at())
    assert not cmd.kp_nm_per_rad.any() and not cmd.kd_nms_per_rad.any() and not cmd.tau_ff_nm.any()


def test_arm_holds_damping_then_a_command_goes_active():
    gate = armed_gate()
    assert gate.mode == p.MODE_DAMPING and is_damping(gate.update(0.0, at()))
    assert gate.submit(p.pack_cmd(1, hold(tau=2.0)), 0.001)
    out = gate.update(0.002, at())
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
    assert np.all(gate.update(0.002, at()).tau_ff_nm == 2.0)  # the robot still gets the last good command


def test_targets_torques_and_gains_are_clipped():
    gate = armed_gate(kp_max=100.0, kd_max=5.0)
    wild = JointCommand(
        q_des_rad=np.full(12, 10.0),
        dq_des_radps=np.full(12, -100.0),
        kp_nm_per_rad=np.full(12, 1e4),
        kd_nms_per_rad=np.full(12, -3.0),
        tau_ff_nm=np.full(12, 500.0),
    )
    assert gate.submit(p.pack_cmd(1, wild), 0.0)
    out = gate.update(0.0, at())
    np.testing.assert_array_equal(out.q_des_rad, JOINT_UPPER_RAD)
    assert np.all(out.tau_ff_nm == TORQUE_LIMIT_NM) and np.all(out.kp_nm_per_rad == 100.0)
    assert np.all(out.kd_nms_per_rad == 0.0) and np.all(out.dq_des_radps == -21.0)
    assert gate.counters.clipped == 1
    low = hold()
    low.q_des_rad[:] = -10.0
    gate.submit(p.pack_cmd(2, low), 0.0)
    np.testing.assert_array_equal(gate.update(0.0, at()).q_des_rad, JOINT_LOWER_RAD)
    gate.submit(p.pack_cmd(3, hold()), 0.0)
    assert gate.counters.clipped == 2  # an in-range command is not counted


def test_stale_command_drops_to_damping_at_50_ms_then_passive_after_1_s():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 1.0)
    gate.update(1.049, at())
    assert gate.mode == p.MODE_ACTIVE
    q_now = Q + 0.1
    assert is_damping(gate.update(1.051, at(q_now)), q_now)
    assert gate.mode == p.MODE_DAMPING and gate.counters.trips["stale"] == 1 and gate.last_trip.cause == "stale"
    assert 50.0 < gate.last_trip.cmd_age_ms < 52.0 and gate.last_trip.value == gate.last_trip.cmd_age_ms
    gate.update(2.0, at())
    assert gate.mode == p.MODE_DAMPING and gate.armed
    gate.update(2.052, at())
    assert gate.mode == p.MODE_PASSIVE and not gate.armed
    assert not gate.submit(p.pack_cmd(2, hold()), 2.1) and gate.counters.rejected["disarmed"] == 1


def test_commands_resuming_within_the_damping_window_recover_active():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.update(0.2, at())
    assert gate.mode == p.MODE_DAMPING
    assert gate.submit(p.pack_cmd(2, hold()), 0.3)
    gate.update(0.301, at())
    assert gate.mode == p.MODE_ACTIVE


def test_a_shorter_time_to_live_wins():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold(), ttl_ms=10), 0.0)
    gate.update(0.009, at())
    assert gate.mode == p.MODE_ACTIVE
    gate.update(0.011, at())
    assert gate.mode == p.MODE_DAMPING


def test_losing_the_controller_damps_at_once_and_disarms():
    gate = armed_gate()
    gate.controller_presence(True, 0.0)
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.controller_presence(False, 0.003)
    assert gate.mode == p.MODE_DAMPING and not gate.armed and gate.counters.trips["liveliness"] == 1
    assert gate.last_trip.cause == "liveliness" and gate.last_trip.cmd_age_ms == pytest.approx(3.0)
    assert is_damping(gate.update(0.004, at()))
    assert not gate.submit(p.pack_cmd(2, hold()), 0.005)


def test_estop_latches_until_an_explicit_arm():
    gate = armed_gate()
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.estop(0.01)
    for k in range(2, 50):
        assert not gate.submit(p.pack_cmd(k, hold(tau=20.0)), 0.01 + k * 0.002)
        assert gate.mode != p.MODE_ACTIVE
        assert not gate.update(0.01 + k * 0.002, at()).tau_ff_nm.any()
    assert gate.counters.rejected["estopped"] == 48 and gate.estopped
    gate.disarm(0.2)
    assert gate.estopped  # disarming does not clear the latch
    gate.update(0.3, at())
    gate.arm(0.3)
    assert not gate.estopped and gate.submit(p.pack_cmd(1, hold(tau=20.0)), 0.301)  # fresh seq window
    assert np.all(gate.update(0.302, at()).tau_ff_nm == 20.0)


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
    gate.update(0.5, at())  # still damping, e-stopped (passive comes 1 s after the last command)
    gate.update(5.0, at())
    gate.arm(5.0)  # re-armed seconds later, while still holding damping
    assert is_damping(gate.update(5.05, at())) and gate.armed  # not dropped to passive on the spot
    assert gate.submit(p.pack_cmd(1, hold(tau=3.0)), 5.1)
    assert gate.mode == p.MODE_ACTIVE and np.all(gate.update(5.101, at()).tau_ff_nm == 3.0)


# -- the ramp after arming -----------------------------------------------------------------
def test_kp_and_q_des_ramp_in_over_half_a_second_after_arming():
    gate = armed_gate(ramp_s=0.5)
    q0 = Q + 0.2  # where the joints are when the controller takes over
    target = hold(kp=80.0, tau=1.5)
    assert gate.submit(p.pack_cmd(1, target), 1.0)
    for t, r in ((1.0, 0.0), (1.125, 0.25), (1.25, 0.5), (1.4, 0.8)):
        gate.submit(p.pack_cmd(int(t * 1000), target), t)
        out = gate.update(t, at(q0 if t == 1.0 else Q))  # q0 is taken at the ramp's first tick
        np.testing.assert_allclose(out.kp_nm_per_rad, r * 80.0)
        np.testing.assert_allclose(out.q_des_rad, q0 + r * (Q - q0))
        np.testing.assert_array_equal(out.tau_ff_nm, target.tau_ff_nm)  # only kp and q_des are ramped
    gate.submit(p.pack_cmd(2000, target), 1.5)
    out = gate.update(1.5, at())
    np.testing.assert_array_equal(out.kp_nm_per_rad, 80.0)
    np.testing.assert_allclose(out.q_des_rad, Q, rtol=1e-6)  # the command travelled as float32


def test_the_ramp_starts_again_when_commands_resume_after_a_stale_trip():
    gate = armed_gate(ramp_s=0.5)
    gate.submit(p.pack_cmd(1, hold(kp=60.0)), 0.0)
    gate.update(0.0, at())
    gate.submit(p.pack_cmd(2, hold(kp=60.0)), 0.6)
    assert np.all(gate.update(0.6, at()).kp_nm_per_rad == 60.0)
    gate.update(0.7, at())
    assert gate.mode == p.MODE_DAMPING  # stale
    gate.submit(p.pack_cmd(3, hold(kp=60.0)), 0.8)
    np.testing.assert_allclose(gate.update(0.84, at()).kp_nm_per_rad, 60.0 * 0.08)


# -- robot limits -----------------------------------------------------------------------------
def active_gate(**limits) -> SafetyGate:
    gate = armed_gate(limits=LimitConfig(**limits))
    gate.submit(p.pack_cmd(1, hold()), 0.0)
    gate.update(0.0, at())
    assert gate.mode == p.MODE_ACTIVE
    return gate


def assert_tripped(gate: SafetyGate, cause: str, value: float | None = None, joint: int = -1) -> None:
    assert gate.mode == p.MODE_DAMPING and not gate.armed, gate.mode
    assert gate.last_trip.cause == cause and gate.counters.trips[cause] == 1 and gate.last_trip.joint == joint
    if value is not None:
        assert gate.last_trip.value == pytest.approx(value)
    status = p.unpack_status(p.pack_status(gate.status(1, 0, 0.0)))
    assert status.last_trip == cause and status.trips[cause] == 1 and status.last_trip_joint == joint


def test_a_silent_robot_is_lost_after_10_ms_and_arming_waits_for_it():
    gate = active_gate()
    for k in range(1, 11):  # fresh at 0 ms, then nothing new: still within 10 ms
        gate.update(k * 0.001, at(fresh=False))
        assert gate.mode == p.MODE_ACTIVE and not gate.monitor.robot_lost(k * 0.001)
    damped = gate.update(0.011, at(q=Q + 0.1, fresh=False))
    assert_tripped(gate, "robot_lost", value=11.0)
    assert is_damping(damped, Q + 0.1) and gate.status(1, 0, 0.011).robot_lost
    assert "robot_lost" in gate.arm(0.05) and not gate.armed  # refused while the robot is silent
    gate.update(1.2, at(fresh=False))
    assert gate.mode == p.MODE_PASSIVE  # 1 s after the trip without commands
    gate.update(1.3, at())  # the robot answers again
    assert not gate.monitor.robot_lost(1.3) and gate.arm(1.3) == "" and gate.armed
    assert gate.counters.trips["robot_lost"] == 1  # one trip, not one per silent tick


def test_never_hearing_the_robot_refuses_arming():
    gate = SafetyGate()
    gate.update(0.0, at(fresh=False))
    assert gate.arm(0.0) == "cannot arm: robot_lost (no valid datagram from the robot yet)"
    assert gate.counters.trips["robot_lost"] == 0 and gate.mode == p.MODE_PASSIVE  # not armed: no trip


def test_power_above_the_limit_trips_only_when_it_lasts():
    gate = active_gate(power_limit_w=100.0, power_hold_ms=20.0)
    tau, dq = np.zeros(12), np.zeros(12)
    tau[2], dq[2], tau[5], dq[5] = 10.0, -6.0, -5.0, 9.0  # |10 * -6| + |-5 * 9| = 105 W
    for k in range(20):  # 19 ms above, then one tick below: the timer starts over
        gate.update(0.001 * (k + 1), at(dq=dq if k < 19 else dq / 2, tau=tau))
    assert gate.mode == p.MODE_ACTIVE
    gate.submit(p.pack_cmd(2, hold()), 0.021)
    for k in range(21, 42):
        gate.update(0.001 * k, at(dq=dq, tau=tau))
    assert_tripped(gate, "power", value=105.0)


@pytest.mark.parametrize(
    ("cause", "reading", "value", "joint"),
    [
        ("velocity", dict(dq=np.r_[np.zeros(7), -31.0, np.zeros(4)]), 31.0, 7),
        ("torque", dict(tau=np.r_[np.zeros(10), 36.0, 0.0]), 36.0, 10),
        ("tilt", dict(quat=[math.cos(math.radians(61) / 2), math.sin(math.radians(61) / 2), 0, 0]), 61.0, -1),
        ("tilt", dict(quat=[math.cos(math.radians(-62) / 2), 0, math.sin(math.radians(-62) / 2), 0]), 62.0, -1),
        ("temperature", dict(temperature=np.r_[np.full(5, 40.0), 71.0, np.full(6, 40.0)]), 71.0, 5),
    ],
)
def test_each_limit_trips_damping_with_its_cause_value_and_joint(cause, reading, value, joint):
    gate = active_gate()
    gate.update(0.001, at(**reading))
    assert_tripped(gate, cause, value, joint)


@pytest.mark.parametrize(
    "reading",
    [
        dict(dq=np.full(12, 29.9)),
        dict(tau=np.full(12, -34.9)),
        dict(quat=[math.cos(math.radians(59) / 2), math.sin(math.radians(59) / 2), 0, 0]),
        dict(temperature=np.full(12, -100.0)),
        dict(temperature=np.full(12, 70.0)),
    ],
)
def test_readings_within_the_limits_do_not_trip(reading):
    gate = active_gate()
    gate.update(0.001, at(**reading))
    assert gate.mode == p.MODE_ACTIVE and gate.last_trip.cause == "none"


def test_a_nan_reading_counts_as_beyond_the_limit():
    gate = active_gate()
    gate.update(0.001, at(dq=np.r_[math.nan, np.zeros(11)]))
    assert_tripped(gate, "velocity", joint=0)


def test_limits_do_not_trip_a_disarmed_gate():
    gate = SafetyGate()
    gate.update(0.0, at(dq=np.full(12, 50.0)))
    assert gate.mode == p.MODE_PASSIVE and gate.last_trip.cause == "none"


def test_the_remote_estop_latches_with_its_own_cause():
    gate = active_gate()
    gate.estop(0.002, "remote_estop")
    assert gate.estopped and gate.last_trip.cause == "remote_estop" and gate.counters.trips["remote_estop"] == 1
    assert not gate.submit(p.pack_cmd(5, hold()), 0.003) and gate.counters.rejected["estopped"] == 1


def test_limit_config_is_validated():
    for name, bad in (("power_limit_w", 0.0), ("tilt_limit_deg", math.nan), ("robot_lost_ms", 0.0)):
        with pytest.raises(ValueError, match="expected"):
            SafetyGate(SafetyConfig(limits=LimitConfig(**{name: bad})))
    with pytest.raises(ValueError, match="--ramp-s"):
        SafetyGate(SafetyConfig(ramp_s=-1.0))


def test_tilt_agrees_with_the_controllers_roll_pitch_yaw():
    rng = np.random.default_rng(3)
    for quat in rng.normal(size=(200, 4)):
        expected = rpy_from_rot(quat_to_rot(quat / np.linalg.norm(quat)))
        np.testing.assert_allclose(roll_pitch_yaw_rad(quat), expected, atol=1e-9)
        assert tilt_deg(quat) == pytest.approx(math.degrees(max(abs(expected[0]), abs(expected[1]))), abs=1e-9)
