"""Click to go in the studio, over its websocket with a headless client (no browser): a click on the ground in
Go-to mode walks the simulated robot there; any manual drive input cancels the goal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from studio_fixture import running_studio, wait_until

from a1studio.ui.goal_panel import ground_point
from a1studio.ui.headless import HeadlessClient


@pytest.fixture
def studio():
    with running_studio() as s:
        yield s


@pytest.fixture
def client(studio):
    c = HeadlessClient(studio.url)
    try:
        yield c
    finally:
        c.close()


def _click_ground_at(client: HeadlessClient, x_m: float, y_m: float) -> None:
    """Click the ground point (x, y) from a camera 1.5 m behind-right of it and 1.2 m up."""
    origin = np.array([x_m - 1.0, y_m - 1.1, 1.2])
    direction = np.array([x_m, y_m, 0.0]) - origin
    direction /= np.linalg.norm(direction)
    client.send_scene_click((origin[0], origin[1], origin[2]), (direction[0], direction[1], direction[2]))


def _ahead(studio, forward_m: float, left_m: float) -> tuple[float, float]:
    """A ground point `forward_m` ahead and `left_m` to the left of the robot as the scene shows it."""
    pose = studio.session.frame.shown
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return pose.x_m + c * forward_m - s * left_m, pose.y_m + s * forward_m + c * left_m


def test_a_ray_from_the_camera_meets_the_ground_where_it_points():
    assert ground_point((0.0, 0.0, 2.0), (0.6, 0.0, -0.8)) == pytest.approx((1.5, 0.0))
    assert ground_point((0.0, 0.0, 2.0), (0.0, 0.6, 0.8)) is None  # toward the sky


def test_a_click_in_go_to_mode_walks_the_robot_there_within_5_cm(studio, client):
    session, block = studio.session, studio.goal
    assert block is not None
    wait_until(lambda: session.clients == 1, what="the browser to connect")
    goal_x, goal_y = _ahead(studio, 1.0, 0.5)
    _click_ground_at(client, goal_x, goal_y)  # not in Go-to mode: an ordinary click (orbit), no goal
    client.send_gui_value("Go to: click the ground", True)
    wait_until(lambda: block._clicks_on, what="Go-to mode")
    assert block.source.goal is None
    _click_ground_at(client, goal_x, goal_y)
    wait_until(lambda: block.source.goal is not None, what="the clicked goal")
    goal = block.source.goal
    assert goal is not None and (goal.x_m, goal.y_m) == pytest.approx((goal_x, goal_y), abs=1e-6)
    wait_until(lambda: block.marker.visible, what="the goal marker")
    wait_until(
        lambda: session.params["command.gait"] == "walk" and session.params["command.vx_mps"] > 0.1,
        what="the robot to walk toward the goal",
    )
    wait_until(lambda: block.source.ended == "reached", timeout_s=90.0, what="the goal to be reached")
    assert session.params["command.gait"] == "stand" and session.params["command.vx_mps"] == 0.0
    reached_s = session.frame.time_s
    wait_until(lambda: session.frame.time_s > reached_s + 1.0, timeout_s=30.0, what="1 s standing")
    pose = session.frame.shown
    assert math.hypot(pose.x_m - goal_x, pose.y_m - goal_y) < 0.05
    assert not session.fallen
    wait_until(lambda: not block.marker.visible, what="the marker to go once the goal is reached")


@pytest.mark.parametrize("manual", ["W key", "speed slider"])
def test_a_manual_drive_input_cancels_the_goal(studio, client, manual):
    session, block = studio.session, studio.goal
    assert block is not None
    wait_until(lambda: session.clients == 1, what="the browser to connect")
    client.send_gui_value("Go to: click the ground", True)
    wait_until(lambda: block._clicks_on, what="Go-to mode")
    _click_ground_at(client, *_ahead(studio, 2.0, 0.0))
    wait_until(lambda: session.params["command.vx_mps"] > 0.1, what="the robot to walk toward the goal")
    if manual == "W key":
        studio.drive.key("vx", +1)  # what the W hotkey does
        sources: tuple[str, ...] = ("keyboard", "decay")  # the key's step, then its decay once no key comes
    else:
        client.send_gui_value("Forward speed [m/s]", 0.05)
        sources = ("page",)
    wait_until(lambda: block.source.goal is None, what="the goal to be cancelled")
    assert block.source.ended == "cancelled: manual drive input"
    wait_until(lambda: session.command_source in sources, what="the manual input in the controller")
    tick = session.tick
    wait_until(lambda: session.tick > tick + 100, what="100 more ticks")
    assert session.command_source in sources  # the goal wrote no more
    if manual == "speed slider":
        assert session.params["command.vx_mps"] == 0.05
    assert any("manual drive input" in m.text for m in session.messages.latest(20))
    wait_until(lambda: not block.marker.visible, what="the marker to go")
