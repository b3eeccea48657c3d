"""The studio on the real path: the same session and page against `a1studio bridge --sim` over zenoh.

A bridge runs in its own process on a free 127.0.0.1 port (lockstep pace, so a
loaded machine slows the simulation instead of tripping the watchdog); the
studio runs in-process on a `ZenohRobot`, and a headless websocket client
clicks the page's buttons as a browser would. An observer session watches the
bridge's own status. Every wait is bounded; the bridge is stopped in `finally`.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import time
from collections.abc import Iterator

from studio_fixture import studio_on, wait_until
from test_link_bridge import a1studio, bridge, observer, stand_command

from a1studio.link import protocol as p
from a1studio.link.client import open_zenoh_robot
from a1studio.session import Session, robot_capabilities
from a1studio.ui.actions import ACTIONS
from a1studio.ui.app import BLOCKS, Studio
from a1studio.ui.headless import HeadlessClient
from a1studio.ui.panel_spec import ActionEntry, BlockEntry, load_panels, visible_panels
from a1studio.ui.robot_link import RobotLinkBlock


@contextlib.contextmanager
def zenoh_studio(endpoint: str, robot_id: str) -> Iterator[Studio]:
    """`a1studio serve --robot zenoh` in-process: the studio's session on a ZenohRobot, never auto-armed."""
    with open_zenoh_robot([endpoint], [], robot_id, auto_arm=False) as robot, studio_on(robot) as studio:
        yield studio


def link_state(session: Session) -> str:
    status = session.link_status()
    assert status is not None, "the session has no link"
    return str(status["state"])


def robot_link(studio: Studio) -> RobotLinkBlock:
    assert studio.robot_link is not None, "the page has no Robot panel"
    return studio.robot_link


def bridge_status_json(endpoint: str, robot_id: str) -> dict:
    out = subprocess.run(
        a1studio("status", "--connect", endpoint, "--robot-id", robot_id, "--json"),
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_arm_estop_and_deadman_over_zenoh():
    rid = "studio"
    with (
        bridge(rid, "--pace", "lockstep") as (endpoint, _),
        zenoh_studio(endpoint, rid) as studio,
        observer(endpoint, rid) as obs,
    ):
        session = studio.session
        client = HeadlessClient(studio.url)
        try:
            wait_until(lambda: link_state(session) == "connected", what="the link to connect")
            wait_until(lambda: "link **connected**" in robot_link(studio).link.content, what="the page to show it")
            for label in ("E-STOP", "Arm", "Payload [kg]", "Push", "Reset robot"):  # the bridge says sim
                client.wait_for_label(label)
            assert "Speed" not in client.gui_uuid  # the clock is the bridge's: no speed, pause or step

            idle = obs.wait_status(lambda s: s.controller_alive)
            assert not idle.armed and idle.accepted == 0 and idle.rejected["disarmed"] == 0  # nothing sent
            assert not session.arming.armed

            client.send_gui_value("Arm", True)
            active = obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 100, timeout_s=10.0)
            assert active.armed and session.arming.armed
            view = bridge_status_json(endpoint, rid)
            assert view["armed"] is True and view["mode"] == "active"
            wait_until(lambda: "**ARMED**" in robot_link(studio).arming.content, what="the page to show armed")

            client.send_gui_value("E-STOP", True)
            stopped = obs.wait_status(lambda s: s.estopped)
            assert stopped.mode == p.MODE_DAMPING and not stopped.armed
            assert session.arming.estopped and not session.arming.armed
            obs.put("cmd", p.pack_cmd(stopped.last_cmd_seq + 1000, stand_command()))  # anyone's command
            refused = obs.wait_status(lambda s: s.rejected["estopped"] >= 1)
            assert refused.estopped and refused.mode == p.MODE_DAMPING
            assert refused.accepted == stopped.accepted  # the studio sends nothing while e-stopped
            wait_until(lambda: "E-STOPPED" in robot_link(studio).arming.content, what="the page to show the e-stop")

            client.send_gui_value("Arm", True)
            obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and not s.estopped, timeout_s=10.0)
        finally:
            client.close()  # the browser that armed the robot leaves: deadman
        damped = obs.wait_status(lambda s: s.mode != p.MODE_ACTIVE, timeout_s=10.0)
        assert damped.mode == p.MODE_DAMPING and not damped.armed and damped.controller_alive
        assert not session.arming.armed and "deadman" in session.arming.reason
        assert bridge_status_json(endpoint, rid)["armed"] is False
        tick = session.tick
        time.sleep(0.3)
        assert session.running and session.tick == tick  # disarmed: the loop polls, sends nothing


def test_a_lost_link_is_shown_and_retried_while_the_page_stays_alive():
    rid = "studiolost"
    with bridge(rid, "--pace", "lockstep") as (endpoint, proc), zenoh_studio(endpoint, rid) as studio:
        session = studio.session
        session.arm()
        wait_until(lambda: session.arming.armed and session.tick > 100, what="the armed loop to run")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)
        killed_s = time.monotonic()
        wait_until(lambda: link_state(session) == "lost", timeout_s=5.0, what="the link to be lost")
        wait_until(lambda: "link **lost**" in robot_link(studio).link.content, timeout_s=5.0, what="lost in the page")
        wait_until(lambda: session.link_error != "", timeout_s=10.0, what="the failed exchange in the page")
        assert any("robot link" in m.text for m in session.messages.latest())
        wait_until(lambda: "retrying" in robot_link(studio).link.content, timeout_s=5.0, what="the retry in the page")
        elapsed_s = time.monotonic() - killed_s
        assert session.running
        assert session.link_failures <= 1 + elapsed_s / session.config.retry_s  # retried, not spinning


def test_a_real_robot_gets_no_sim_panels():
    panels = load_panels(set(ACTIONS), BLOCKS)

    def shown(kind: str, embedded: bool) -> tuple[set[str], set[str]]:
        visible = visible_panels(panels, robot_capabilities(kind, embedded))
        items = {
            e.action if isinstance(e, ActionEntry) else e.block
            for panel in visible
            for e in panel.entries
            if isinstance(e, (ActionEntry, BlockEntry))
        }
        return {panel.title for panel in visible}, items

    real_titles, real_items = shown("real", embedded=False)
    assert {"Payload", "Push"}.isdisjoint(real_titles)
    assert {"reset", "push", "push_presets", "payload_toggle", "simulation"}.isdisjoint(real_items)
    assert {"Robot", "Drive", "Controller", "Status"} <= real_titles and "robot_link" in real_items
    bridged_titles, bridged_items = shown("sim", embedded=False)
    assert {"Payload", "Push"} <= bridged_titles and "reset" in bridged_items and "simulation" not in bridged_items
    embedded_titles, embedded_items = shown("sim", embedded=True)
    assert embedded_titles == {panel.title for panel in panels} and "simulation" in embedded_items
    assert robot_capabilities("real", embedded=False) == frozenset()
