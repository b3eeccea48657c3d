"""The studio session: tick-boundary parameters and actions, pacing controls, telemetry, robustness."""

from __future__ import annotations

import time

import numpy as np
import pytest
from studio_fixture import wait_until

from a1studio.params import ParamStore, load_preset
from a1studio.session import Session, SessionConfig
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.telemetry import TELEMETRY_COLUMNS, Telemetry
from a1studio.ui.actions import sit_down, stand_up

TIMEOUT_S = 10.0


@pytest.fixture
def session():
    s = Session(MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021")))
    s.pause(True)
    s.start()
    try:
        yield s
    finally:
        s.stop()
    assert not s.running


def advance(session: Session, ticks: int) -> None:
    target = session.tick + ticks
    session.step(ticks)
    wait_until(lambda: session.tick >= target, what=f"{ticks} ticks")
    assert session.tick == target


def test_paused_loop_advances_only_by_requested_steps(session):
    start = session.tick
    time.sleep(0.1)
    assert session.tick == start
    advance(session, 7)
    assert session.stats().sim_time_s == pytest.approx((start + 7) * session.dt_s)


def test_gain_change_reaches_controller_at_a_tick_boundary(session):
    session.set_param("pd.kp_z", 77.0)
    advance(session, 1)
    assert session.controller.config.kp[2] == 77.0
    assert session.param_apply_ticks <= 1


def test_out_of_range_value_is_clamped_and_reported(session):
    value, clamped = session.set_param("pd.kp_z", 1e6)
    assert clamped and value == 500.0
    advance(session, 1)
    assert session.controller.config.kp[2] == 500.0
    assert "outside" in session.messages.latest(1)[0].text


def test_exception_in_an_action_is_reported_and_the_loop_goes_on(session):
    def broken() -> None:
        raise RuntimeError("boom")

    session.post("broken", broken)
    advance(session, 3)
    assert any("broken failed: boom" in m.text for m in session.messages.latest())
    session.pause(False)
    start = session.tick
    wait_until(lambda: session.tick > start + 50, what="the loop to keep running")


def test_adaptive_switch_and_reset_adaptation(session):
    session.set_param("l1.adaptive", True)
    session.set_param("payload.mass_kg", 6.0)
    advance(session, 300)
    assert session.controller.adaptive and session.stats().controller == "adaptive (L1)"
    assert np.any(session.controller.l1.state.theta_hat != 0.0)
    session.reset_adaptation()
    advance(session, 1)
    assert np.abs(session.controller.l1.state.theta_hat).max() < 1e-3
    session.set_param("l1.adaptive", False)
    advance(session, 1)
    assert not session.controller.adaptive


def test_payload_goes_on_and_off_the_simulated_robot(session):
    robot = session.robot
    session.set_param("payload.mass_kg", 6.0)
    session.set_param("payload.offset_x_m", 0.05)
    advance(session, 1)
    assert robot.payload.current.mass_kg == 6.0
    assert robot.model.body_mass[robot.payload.body_id] == pytest.approx(6.0)
    assert robot.payload.current.offset_m[0] == 0.05
    session.set_payload_on(False)
    advance(session, 1)
    assert robot.payload.current.mass_kg == 0.0
    assert robot.model.body_mass[robot.payload.body_id] < 1e-3
    advance(session, session.config.frame_every_ticks)
    assert session.frame.payload.mass_kg == 0.0


def test_push_acts_for_its_duration_and_is_logged(session):
    session.push("left", 100.0, 0.02, "center")
    advance(session, 5)
    assert np.allclose(session.frame.push_force_n, [0.0, 100.0, 0.0])
    assert session.push_log[-1].force_n == (0.0, 100.0, 0.0)
    advance(session, 30)
    assert np.allclose(session.frame.push_force_n, 0.0)


def test_push_direction_is_the_trunks_own_after_it_turns():
    """Turned 90 deg left (facing world +y), a "front" push points along world +y, "left" along world -x."""
    import mujoco

    robot = MujocoRobot(SimConfig())
    robot.data.qpos[3:7] = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    mujoco.mj_forward(robot.model, robot.data)
    turned = Session(robot, ParamStore(load_preset("iros2021")))
    turned.pause(True)
    turned.start()
    try:
        for direction, world in (("front", (0.0, 50.0, 0.0)), ("left", (-50.0, 0.0, 0.0)), ("down", (0, 0, -50.0))):
            turned.push(direction, 50.0, 0.02, "center")
            advance(turned, 1)
            assert np.allclose(turned.push_log[-1].force_n, world, atol=1.0), (direction, turned.push_log[-1])
    finally:
        turned.stop()


def test_push_with_an_unknown_direction_is_refused(session):
    with pytest.raises(ValueError):
        session.push("up", 50.0)


def test_reset_returns_the_robot_to_the_start(session):
    advance(session, 200)
    session.reset()
    advance(session, 1)
    assert session.stats().sim_time_s == pytest.approx(session.dt_s)
    assert session.telemetry.count == 0


def test_stand_up_and_sit_down_set_the_height_command(session):
    sit_down(session)
    advance(session, 1)
    assert session.command.height_m == 0.15 and session.command.gait == "stand"
    stand_up(session)
    advance(session, 1)
    assert session.command.height_m == 0.28


def test_speed_outside_quarter_to_four_is_refused(session):
    with pytest.raises(ValueError):
        session.set_speed(8.0)
    with pytest.raises(ValueError):
        Session(session.robot, ParamStore(), SessionConfig(speed=0.1))


def test_telemetry_records_controller_internals(session):
    advance(session, 100)
    rows = session.telemetry.latest()
    assert len(rows) == 100 // session.config.telemetry_every_ticks
    t = rows[:, 0]
    assert np.all(np.diff(t) > 0)
    height = rows[:, TELEMETRY_COLUMNS.index("height_m")]
    assert np.all((height > 0.2) & (height < 0.35))
    fz = rows[:, TELEMETRY_COLUMNS.index("fz_FR_n") : TELEMETRY_COLUMNS.index("fz_RL_n") + 1]
    assert np.sum(fz[-1]) == pytest.approx(12.45 * 9.81, rel=0.2)


def test_telemetry_ring_wraps_in_order():
    ring = Telemetry(4, fields=(("t", ("t",)), ("x", ("x",))))
    for i in range(10):
        ring.write(np.array([i, 10 * i]))
    assert ring.latest()[:, 0].tolist() == [6, 7, 8, 9]
    assert ring.latest(2)[:, 1].tolist() == [80, 90]
    ring.clear()
    assert ring.latest().shape == (0, 2)


def test_running_loop_keeps_simulated_time_moving(session):
    session.pause(False)
    start = session.stats().sim_time_s
    wait_until(lambda: session.stats().sim_time_s > start + 0.2, what="simulated time to advance")
    assert session.stats().qp_failures == 0


def test_a_refused_controller_change_changes_nothing_and_says_so(session):
    session.update_params({"l1.q_scale": 100.0, "l1.adaptive": True, "command.vx_mps": 0.1})
    advance(session, 2)
    assert session.controller.config.l1.q_scale == 1.0 and not session.controller.config.adaptive
    assert not session.controller.adaptive
    assert session.params["l1.q_scale"] == 1.0 and session.params["l1.adaptive"] is False  # the page shows it
    assert session.command.vx_mps == 0.1  # the operator command of the same change still applies
    assert any("refused" in m.text and "l1.q_scale" in m.text for m in session.messages.latest())
    session.set_param("pd.kp_z", 60.0)  # the next good change applies
    advance(session, 1)
    assert session.controller.config.kp[2] == 60.0 and session.controller.config.l1.q_scale == 1.0


def test_a_zero_gain_from_the_page_is_clamped_to_its_lower_bound(session):
    value, clamped = session.set_param("pd.kp_yaw", 0.0)
    assert clamped and value > 0
    advance(session, 1)
    assert session.controller.config.kp[5] == value
