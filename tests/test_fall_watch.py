"""Fall detection in the session: a fallen robot is reported and damped, Recover stands it up, no false alarms."""

from __future__ import annotations

import numpy as np
import pytest
from studio_fixture import running_studio, wait_until

from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.params import ParamStore, load_preset, spec
from a1studio.record.reader import read_recording
from a1studio.record.recorder import RecordConfig
from a1studio.record.resim import ResimRequest, resim
from a1studio.robot import JointCommand, RobotState
from a1studio.session import Session, SessionConfig
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim_extras import Payload
from a1studio.ui.headless import HeadlessClient
from a1studio.ui.status import MessagesBlock, StatusBlock

NOMINAL_HEIGHT_M = float(spec("command.height_m").default)
KD_FALL = float(spec("fall.damping_kd_nms_per_rad").default)


def run(session: Session, ticks: int) -> None:
    """Advance the (not started) session `ticks` ticks in this thread, taking posted inputs at tick boundaries."""
    session.replay([], ticks)


def is_fall_damping(command: JointCommand) -> bool:
    return (
        not command.kp_nm_per_rad.any() and not command.tau_ff_nm.any() and np.allclose(command.kd_nms_per_rad, KD_FALL)
    )


def sim_session(**values) -> Session:
    return Session(MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021") | values))


def sim_of(session: Session) -> MujocoRobot:
    assert isinstance(session.robot, MujocoRobot)
    return session.robot


def fall_with_15_kg(session: Session) -> int:
    """Stand 0.5 s, put 15 kg on the baseline; returns the ticks from the payload to the reported fall."""
    run(session, 500)
    assert not session.fallen
    session.set_param("payload.mass_kg", 15.0)
    for k in range(1, 1001):
        run(session, 1)
        if session.fallen:
            return k
    raise AssertionError("no fall reported within 1 s of simulated time of the 15 kg going on")


def test_a_falling_robot_is_reported_within_1_s_and_held_in_damping():
    session = sim_session()
    ticks = fall_with_15_kg(session)
    assert ticks * session.dt_s <= 1.0
    assert session.stats().fallen
    assert any("robot fell" in m.text for m in session.messages.latest())
    saturated = session.loop.counters.saturation_ticks
    for _ in range(500):  # from then on: damping every tick, the controller never runs
        run(session, 1)
        assert is_fall_damping(session.loop.joint_command)
        assert is_fall_damping(sim_of(session).command)
    assert session.loop.counters.saturation_ticks == saturated
    assert session.fallen


def test_recover_stands_the_robot_up_where_it_fell_and_clears_the_latch_and_counters():
    session = sim_session()
    fall_with_15_kg(session)
    run(session, 300)
    fallen_at = sim_of(session).true_pose().pos_m[:2].copy()
    session.loop.counters.saturation_ticks, session.loop.counters.qp_failures = 7, 3  # counts of the fall
    session.set_param("payload.mass_kg", 0.0)  # the operator takes the load off, then recovers
    session.recover()
    run(session, 1)
    assert not session.fallen and not session.stats().fallen
    assert session.loop.counters.saturation_ticks <= 1 and session.loop.counters.qp_failures <= 1
    assert np.allclose(sim_of(session).true_pose().pos_m[:2], fallen_at, atol=0.01)
    for _ in range(20):  # 2 s standing, never fallen again
        run(session, 100)
        assert not session.fallen
    pose = sim_of(session).true_pose()
    assert abs(pose.pos_m[2] - NOMINAL_HEIGHT_M) < 0.03
    assert np.degrees(np.abs(rpy_from_rot(quat_to_rot(pose.quat_wxyz))[:2])).max() < 5.0
    assert sim_of(session).command.tau_ff_nm.any()  # the controller drives again


def test_arming_a_simulation_that_sat_down_while_disarmed_stands_it_up_first():
    """E-STOP for a few seconds, or a studio waiting for its operator: the simulated robot sits down in damping;
    arming it then drives a standing robot, not a fall latched at the first tick."""
    session = sim_session()
    run(session, 300)
    session.estop("test")
    run(session, 3000)
    sat_at = sim_of(session).true_pose().pos_m.copy()
    assert sat_at[2] < 0.1 and not session.fallen  # down, but no fall: the controller was not driving
    session.arm()
    run(session, 1500)
    assert session.arming.armed and not session.fallen
    pose = sim_of(session).true_pose()
    assert abs(pose.pos_m[2] - NOMINAL_HEIGHT_M) < 0.03 and np.allclose(pose.pos_m[:2], sat_at[:2], atol=0.02)
    assert any(m.text.startswith("recovered") for m in session.messages.latest())


@pytest.mark.parametrize("adaptive", [False, True])
def test_a_healthy_walk_with_6_kg_never_trips_the_watch(adaptive):
    session = sim_session(**{"l1.adaptive": adaptive, "payload.mass_kg": 6.0})
    session.update_params({"command.gait": "walk", "command.vx_mps": 0.2})
    run(session, 8000)
    assert not session.fallen
    assert not any("robot fell" in m.text for m in session.messages.latest(20))
    assert sim_of(session).true_pose().pos_m[0] > 0.8  # it did walk


class StandInRealRobot:
    """A simulated A1 seen as a real robot behind a link: no sim extras, must be armed (tells who disarmed)."""

    kind = "real"

    def __init__(self) -> None:
        self.sim = MujocoRobot(SimConfig())
        self.dt_s = self.sim.dt_s
        self.armed = False

    @property
    def sim_extras(self) -> None:
        return None

    def read_state(self) -> RobotState:
        return self.sim.read_state()

    def exchange(self, cmd: JointCommand) -> RobotState:
        assert self.armed, "a command reached a disarmed robot"
        return self.sim.exchange(cmd)

    def close(self) -> None:
        pass

    def arm(self) -> None:
        self.armed = True

    def disarm(self) -> None:
        self.armed = False

    def estop(self, source: str = "ui") -> None:
        self.armed = False

    def link_status(self) -> dict:
        return {"state": "connected", "armed": self.armed, "estopped": False}


def test_a_real_robot_that_falls_is_disarmed_on_its_estimate_and_recover_only_clears_the_latch():
    robot = StandInRealRobot()
    session = Session(robot, ParamStore(load_preset("iros2021")))
    assert session.fall_watch.sim is None  # no ground truth: the estimate is watched
    with session:
        session.arm()
        wait_until(lambda: robot.armed and session.loop.state.time_s > 0.5, what="0.5 s armed")
        assert not session.fallen
        session.post("load", lambda: robot.sim.set_payload(Payload(15.0)))  # out of the studio's sight
        wait_until(lambda: session.fallen, what="the fall")
        assert not robot.armed and not session.arming.armed
        assert session.loop.state.time_s < 2.5  # within 1 s of simulated time (the load went on after 0.5 s+)
        assert any("robot fell" in m.text for m in session.messages.latest())
        session.arm()  # refused while the fall is latched
        wait_until(lambda: "Recover before arming" in session.messages.latest(1)[0].text, what="the refusal")
        assert not robot.armed
        session.recover()
        wait_until(lambda: not session.fallen, what="the latch to clear")
        assert not session.arming.armed and not robot.armed  # no auto-reset, no auto-arm

        def put_up() -> None:  # the operator takes the load off and stands the robot up
            robot.sim.set_payload(Payload())
            robot.sim.reset()

        session.post("put up", put_up)
        wait_until(lambda: session.loop.state.time_s == 0.0, what="the disarmed loop to read the robot standing")
        session.arm()
        wait_until(lambda: robot.armed and session.loop.state.time_s > 1.0, what="armed again, 1 s standing")
        assert not session.fallen and session.arming.armed


def test_the_page_shows_the_fall_and_its_recover_button_clears_it():
    with running_studio() as studio:
        session = studio.session
        status = next(b for b in studio._status if isinstance(b, StatusBlock))
        messages = next(b for b in studio._status if isinstance(b, MessagesBlock))
        client = HeadlessClient(studio.url)
        try:
            client.wait_for_label("Recover")
            client.send_gui_value("Payload [kg]", 15.0)
            wait_until(lambda: session.fallen, what="the fall")
            wait_until(
                lambda: "robot fell" in status.handle.content and "robot fell" in messages.handle.content,
                what="the page to say robot fell",
            )
            client.send_gui_value("Payload [kg]", 0.0)
            wait_until(lambda: session.live.applied["payload.mass_kg"] == 0.0, what="the load off")
            client.send_gui_value("Recover", True)
            wait_until(
                lambda: not session.fallen and "robot fell" not in status.handle.content, what="the recovery to show"
            )
        finally:
            client.close()


def test_a_recorded_fall_and_recovery_resimulate_exactly(tmp_path):
    """The fall is the loop's own (no input), the recovery an input with its spot: `resim` replays both."""
    path = tmp_path / "fall.mcap"
    session = Session(MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021")), SessionConfig(paced=False))
    session.start_recording(RecordConfig(path))
    session.set_param("payload.mass_kg", 15.0)
    with session:
        wait_until(lambda: session.fallen, what="the fall")
        session.set_param("payload.mass_kg", 0.0)
        session.recover()
        wait_until(lambda: not session.fallen and session.loop.state.time_s > 1.0, what="1 s after the recovery")
    session.stop_recording()
    recording = read_recording(path, ["/inputs", "/events/fall", "/trunk/pose"])
    assert len(recording.events()) == 1 and "recover" in [e["kind"] for e in recording.inputs()]
    result = resim(path, ResimRequest(tmp_path / "again.mcap"))
    assert result["max_deviation_m"] < 1e-9 and result["ticks_compared"] == len(recording.table("/trunk/pose"))
