"""Arming, e-stop and the deadman (a1studio/arming.py) against a fake link, and the session's arm ordering.

The fake link records what the robot side is told, in order. The last test
drives a whole `Session` over a fake linked robot whose exchange is held in
flight while the test presses E-STOP and Arm: the robot must be armed only
after the refused exchange has returned, and get its first command right after
(a bridge drops to passive when no command follows an arm within its window).
"""

from __future__ import annotations

import threading

import pytest
from studio_fixture import wait_until

from a1studio.arming import ArmingControl
from a1studio.link.client import LinkError
from a1studio.params import ParamStore, load_preset
from a1studio.robot import JointCommand, RobotState
from a1studio.session import Session
from a1studio.sim.mujoco_robot import MujocoRobot


class FakeLink:
    """Records arm / disarm / estop in order; `arm` can run a hook (a stop racing the arm)."""

    def __init__(self) -> None:
        self.events: list[str] = []
        self.on_arm = lambda: None

    def arm(self) -> None:
        self.events.append("arm")
        self.on_arm()

    def disarm(self) -> None:
        self.events.append("disarm")

    def estop(self, source: str = "ui") -> None:
        self.events.append("estop")

    def link_status(self) -> dict:
        return {"state": "connected"}


def control(link: FakeLink | None = None) -> tuple[ArmingControl, list[tuple[str, str]]]:
    messages: list[tuple[str, str]] = []
    return ArmingControl(link, lambda level, text: messages.append((level, text))), messages


def test_a_linked_robot_starts_disarmed_and_is_armed_only_by_the_loop():
    link = FakeLink()
    arming, _ = control(link)
    assert not arming.armed and "click Arm" in arming.reason
    assert arming.request_arm(holder=7)
    assert link.events == [] and not arming.armed  # a request alone tells the robot nothing
    assert arming.arm_if_requested()
    assert link.events == ["arm"] and arming.armed and arming.holder == 7
    assert not arming.arm_if_requested()  # one request, one arm
    assert not arming.request_arm() and link.events == ["arm"]  # already armed


def test_an_embedded_robot_starts_armed():
    arming, _ = control(None)
    assert arming.armed and arming.reason == ""


def test_estop_latches_and_tells_the_link_at_once():
    link = FakeLink()
    arming, messages = control(link)
    arming.request_arm()
    arming.arm_if_requested()
    arming.estop("test")
    assert link.events == ["arm", "estop"] and not arming.armed and arming.estopped
    assert any("E-STOP latched" in text for _, text in messages)
    arming.disarm("later")
    assert arming.estopped  # a disarm does not clear the latch
    arming.request_arm()
    arming.arm_if_requested()
    assert arming.armed and not arming.estopped  # only an arm does


def test_a_stop_before_the_loop_arms_cancels_the_request():
    link = FakeLink()
    arming, _ = control(link)
    arming.request_arm()
    arming.disarm("changed my mind")
    assert not arming.arm_if_requested()
    assert link.events == ["disarm"] and not arming.armed


def test_a_stop_racing_the_link_arm_wins_and_is_undone_on_the_link():
    link = FakeLink()
    arming, _ = control(link)
    link.on_arm = lambda: arming.estop("pressed while arming")
    arming.request_arm()
    with pytest.raises(RuntimeError, match="cancelled"):
        arming.arm_if_requested()
    assert link.events == ["arm", "estop", "estop"]  # the stop, then the undo of the arm
    assert not arming.armed and arming.estopped


def test_the_deadman_is_the_holder_only():
    link = FakeLink()
    arming, _ = control(link)
    arming.request_arm(holder="browser-a")
    arming.arm_if_requested()
    assert not arming.holder_left("browser-b") and arming.armed
    assert arming.holder_left("browser-a")
    assert not arming.armed and "deadman" in arming.reason and link.events == ["arm", "disarm"]
    assert arming.holder is None


def test_the_deadman_also_cancels_a_pending_arm_of_its_holder():
    link = FakeLink()
    arming, _ = control(link)
    arming.request_arm(holder="browser-a")
    assert arming.holder_left("browser-a")
    assert not arming.arm_if_requested() and link.events == ["disarm"]


def test_the_robot_stopping_on_its_side_disarms_without_telling_it():
    link = FakeLink()
    arming, _ = control(link)
    arming.request_arm()
    arming.arm_if_requested()
    arming.robot_stopped("bridge passive", estopped=False)
    assert not arming.armed and link.events == ["arm"]


class FakeLinkedRobot(FakeLink):
    """A real-looking robot behind a link (kind "real", no sim extras) on top of an in-process A1.

    Like the bridge: commands are accepted only while armed; exchange number `hold_at` is held
    in flight until the test releases it. Events: arm / estop / disarm and, per exchange,
    "accepted" or "refused" when it returns.
    """

    kind = "real"
    sim_extras = None

    def __init__(self, hold_at: int):
        super().__init__()
        self.plant = MujocoRobot()
        self.dt_s = self.plant.dt_s
        self.accepting = False
        self.exchanges = 0
        self.hold_at = hold_at
        self.in_flight = threading.Event()
        self.release = threading.Event()

    def arm(self) -> None:
        super().arm()
        self.accepting = True

    def disarm(self) -> None:
        super().disarm()
        self.accepting = False

    def estop(self, source: str = "ui") -> None:
        super().estop(source)
        self.accepting = False

    def read_state(self) -> RobotState:
        return self.plant.read_state()

    def exchange(self, cmd: JointCommand) -> RobotState:
        self.exchanges += 1
        if self.exchanges == self.hold_at:
            self.in_flight.set()
            assert self.release.wait(10.0), "the test never released the exchange"
        if not self.accepting:
            self.events.append("refused")
            raise LinkError("the bridge is not accepting commands (mode damping, armed False, e-stopped True)")
        self.events.append("accepted")
        return self.plant.exchange(cmd)

    def close(self) -> None:
        pass


def test_the_session_arms_the_link_right_before_its_first_command_even_after_an_exchange_in_flight():
    robot = FakeLinkedRobot(hold_at=50)
    session = Session(robot, ParamStore(load_preset("iros2021")))
    session.start()
    try:
        session.arm()
        assert robot.in_flight.wait(10.0)  # the loop is inside exchange 50, driving the robot
        session.estop("test")
        session.arm()
        robot.release.set()
        wait_until(
            lambda: robot.events.count("arm") == 2 and robot.events[-1] == "accepted" and session.arming.armed,
            what="the re-arm and its first command",
        )
    finally:
        session.stop()
    after_estop = robot.events[robot.events.index("estop") :]
    assert after_estop[:3] == ["estop", "refused", "arm"]  # the arm waits for the exchange in flight ...
    assert after_estop[3] == "accepted"  # ... and the first command follows it directly
