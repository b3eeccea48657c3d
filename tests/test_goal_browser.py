"""Click to go and drag to push in a real headless Chromium (1400 x 900), as a person does them."""

from __future__ import annotations

import math
import shutil
import time

import numpy as np
import pytest
from studio_fixture import running_studio, wait_until
from test_ui_browser import CHROMIUM, studio_page

from a1studio.control.rotation import quat_to_rot

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(shutil.which(CHROMIUM) is None, reason=f"{CHROMIUM} is not installed (apt install chromium)"),
]

CANVAS_JS = (
    "() => { const r = document.querySelector('canvas').getBoundingClientRect(); "
    "return [r.x, r.y, r.width, r.height]; }"
)


def _pixel(studio, page, point_m: np.ndarray) -> tuple[float, float]:
    """Where the world point `point_m` is drawn in the page [px]: the browser's camera as it reported it (R, t:
    camera -> world, OpenCV axes: x right, y down, z forward; vertical field of view)."""
    client = next(iter(studio.server.get_clients().values()))
    camera = client.camera
    rot = quat_to_rot(np.asarray(camera.wxyz, float))
    local = rot.T @ (point_m - np.asarray(camera.position, float))
    x0, y0, width, height = page.evaluate(CANVAS_JS)
    focal = 0.5 * height / math.tan(0.5 * camera.fov)
    return x0 + 0.5 * width + focal * local[0] / local[2], y0 + 0.5 * height + focal * local[1] / local[2]


def _click_checkbox(page, label: str) -> None:
    """Click the checkbox labelled exactly `label` through the DOM, once the page has it (a browser's own folder,
    "Follow robot", is sent after the page connects: on a loaded machine after the robot is drawn)."""
    find = "label => [...document.querySelectorAll('label')].find(e => e.textContent === label && e.control)"
    page.wait_for_function(find, arg=label, timeout=60_000)
    page.evaluate(f"label => ({find})(label).control.click()", label)


def _freeze_camera(studio, page) -> None:
    """A free camera (the follow would move it between the projection and the click)."""
    _click_checkbox(page, "Follow robot")
    wait_until(lambda: not studio.scene._follow, what="the camera to be free")
    time.sleep(1.0)  # the last camera report reaches the server


def test_a_click_on_the_ground_in_go_to_mode_walks_the_robot_there(tmp_path):
    with running_studio() as studio, studio_page(studio.url) as page:
        session, block = studio.session, studio.goal
        assert block is not None
        _freeze_camera(studio, page)
        _click_checkbox(page, "Go to: click the ground")
        wait_until(lambda: block._clicks_on, what="Go-to mode")
        pose = session.frame.shown
        c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        goal = np.array([pose.x_m + c * 1.0 - s * 0.5, pose.y_m + s * 1.0 + c * 0.5, 0.0])
        for _ in range(5):  # the first clicks may come before the page takes scene clicks
            page.mouse.click(*_pixel(studio, page, goal))
            try:
                wait_until(lambda: block.source.goal is not None, timeout_s=5.0, what="the clicked goal")
                break
            except AssertionError:
                continue
        clicked = block.source.goal
        assert clicked is not None and math.hypot(clicked.x_m - goal[0], clicked.y_m - goal[1]) < 0.03
        page.wait_for_function("() => window.__viserMutable.nodeRefFromName['/goal']?.visible === true", timeout=20_000)
        wait_until(lambda: block.source.ended == "reached", timeout_s=120.0, what="the goal to be reached")
        reached_s = session.frame.time_s
        wait_until(lambda: session.frame.time_s > reached_s + 1.0, timeout_s=30.0, what="1 s standing")
        now = session.frame.shown
        assert math.hypot(now.x_m - goal[0], now.y_m - goal[1]) < 0.05


def test_a_ctrl_drag_on_the_trunk_pulls_it_toward_the_cursor_with_the_arrow_drawn(tmp_path):
    with running_studio() as studio, studio_page(studio.url) as page:
        session, block = studio.session, studio.drag
        assert block is not None
        _freeze_camera(studio, page)
        trunk = session.frame.qpos[:3].copy()
        rot = quat_to_rot(session.frame.qpos[3:7])
        grab = trunk + rot @ np.array([0.0, 0.0, 0.05])  # the top of the trunk
        start = _pixel(studio, page, grab)
        end = _pixel(studio, page, grab + rot @ np.array([0.0, 0.3, 0.0]))  # 0.3 m to the robot's left
        page.keyboard.down("Control")
        page.mouse.move(*start)
        page.mouse.down()
        for i in range(1, 11):
            page.mouse.move(start[0] + (end[0] - start[0]) * i / 10, start[1] + (end[1] - start[1]) * i / 10)
            time.sleep(0.03)
        wait_until(lambda: session.frame.drag is not None, timeout_s=20.0, what="the spring")
        held_at_s = session.frame.time_s
        page.wait_for_function("() => window.__viserMutable.nodeRefFromName['/drag']?.visible === true", timeout=20_000)
        wait_until(lambda: session.frame.time_s >= held_at_s + 1.0, timeout_s=30.0, what="1 s held")
        moved = rot.T @ (session.frame.qpos[:3] - trunk)
        page.mouse.up()
        page.keyboard.up("Control")
        assert moved[1] >= 0.02  # toward the drag
        wait_until(lambda: session.frame.drag is None, timeout_s=20.0, what="mouse-up to let go")
