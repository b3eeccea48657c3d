"""Drag to push: a spring from the grabbed point of the trunk toward the cursor (the embedded simulation only)."""

from __future__ import annotations

import numpy as np
import pytest
from studio_fixture import running_studio, wait_until

from a1studio.params import ParamStore, load_preset
from a1studio.session import Session
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim_extras import Drag
from a1studio.ui.headless import HeadlessClient


def test_the_spring_pulls_toward_the_target_and_is_capped():
    drag = Drag((0.1, 0.0, 0.0), (1.0, 2.0, 0.0), 100.0, 50.0)
    assert drag.force_n(np.array([1.0, 1.9, 0.0])) == pytest.approx([0.0, 10.0, 0.0])
    capped = drag.force_n(np.array([1.0, -8.0, 0.0]))
    assert np.linalg.norm(capped) == pytest.approx(50.0) and capped[1] > 0


def _advance(session: Session, ticks: int) -> None:
    target = session.tick + ticks
    session.step(ticks)
    wait_until(lambda: session.tick >= target, what=f"{ticks} ticks")


def test_a_held_drag_pulls_the_simulated_trunk_and_letting_go_ends_it():
    session = Session(MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021")))
    session.pause(True)
    session.start()
    try:
        _advance(session, 200)
        start = session.frame.qpos[:3].copy()
        session.drag((0.0, 0.0, 0.0), (start[0], start[1] + 0.3, start[2]))  # 0.3 m to the left
        _advance(session, 1000)
        assert session.frame.qpos[1] - start[1] >= 0.02
        assert session.frame.drag is not None
        point, force = session.frame.drag
        assert force[1] > 0 and np.linalg.norm(force) <= 400.0
        session.set_param("drag.stiffness_n_per_m", 5000.0)
        session.drag((0.0, 0.0, 0.0), (start[0], start[1] + 5.0, start[2]))
        _advance(session, 10)  # the frame is drawn every 5 ticks
        assert session.frame.drag is not None
        assert np.linalg.norm(session.frame.drag[1]) == pytest.approx(400.0)  # drag.max_force_n
        session.release_drag()
        _advance(session, 10)
        assert session.frame.drag is None
        assert not session.robot.data.xfrc_applied.any()
        assert [e["kind"] for e in session.log.inputs() if e["kind"] == "drag"] == ["drag", "drag", "drag"]
    finally:
        session.stop()


@pytest.fixture
def studio():
    with running_studio() as s:
        yield s


def test_a_ctrl_drag_on_the_trunk_in_the_page_pulls_it_with_the_arrow_drawn_until_mouse_up(studio):
    session, block = studio.session, studio.drag
    assert block is not None
    client = HeadlessClient(studio.url)
    try:
        wait_until(lambda: session.clients == 1, what="the browser to connect")
        wait_until(lambda: session.frame.time_s > 0.5, what="the robot to stand")
        trunk = session.frame.qpos[:3].copy()
        client.send_drag("/trunk/grab", "start", tuple(trunk), tuple(trunk))
        client.send_drag("/trunk/grab", "update", tuple(trunk), (trunk[0], trunk[1] + 0.3, trunk[2]))
        wait_until(lambda: session.frame.drag is not None, what="the spring")
        held_at_s = session.frame.time_s
        wait_until(lambda: block.arrow.visible, what="the drag arrow")
        wait_until(lambda: session.frame.time_s >= held_at_s + 1.0, timeout_s=30.0, what="1 s held")
        assert session.frame.qpos[1] - trunk[1] >= 0.02  # toward the drag, within 1 s
        assert block.arrow.visible
        client.send_drag("/trunk/grab", "end", tuple(trunk), (trunk[0], trunk[1] + 0.3, trunk[2]))
        wait_until(lambda: session.frame.drag is None, what="mouse-up to let go")
        wait_until(lambda: not block.arrow.visible, what="the arrow to go")
        # A drag without Ctrl is the camera's: no spring.
        client.send_drag("/trunk/grab", "start", tuple(trunk), tuple(trunk), modifier=None)
        client.send_drag("/trunk/grab", "update", tuple(trunk), (trunk[0], trunk[1] + 0.3, trunk[2]), modifier=None)
        tick = session.tick
        wait_until(lambda: session.tick > tick + 50, what="50 ticks")
        assert session.frame.drag is None and not block.held
        # A browser that leaves while holding lets go.
        client.send_drag("/trunk/grab", "start", tuple(trunk), tuple(trunk))
        client.send_drag("/trunk/grab", "update", tuple(trunk), (trunk[0], trunk[1] + 0.3, trunk[2]))
        wait_until(lambda: session.frame.drag is not None, what="the spring again")
    finally:
        client.close()
    wait_until(lambda: session.frame.drag is None and not block.held, what="the leaving browser to let go")
