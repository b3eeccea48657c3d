"""A bridge killed and started again on the same endpoint, or paused: the same client drives it again once armed
(a1studio/link/client.py, a1studio/soak_link.py). Real bridges in child processes, plain TCP on 127.0.0.1."""

from __future__ import annotations

import time

import pytest
from test_link_bridge import stand_command

from a1studio.link.client import LinkError, open_zenoh_robot
from a1studio.soak_link import ROBOT_ID, BridgeChild

RECONNECT_TIMEOUT_S = 30.0


def drive_again(robot, timeout_s: float = RECONNECT_TIMEOUT_S) -> int:
    """Arm once the link is back and exchange 200 commands; the number of arm attempts it took."""
    deadline, attempts = time.monotonic() + timeout_s, 0
    while True:
        try:
            if robot.link_status()["state"] == "connected":
                attempts += 1
                robot.arm()
                for _ in range(200):
                    robot.exchange(stand_command())
                return attempts
        except LinkError:
            if time.monotonic() > deadline:
                raise
        time.sleep(0.2)


def test_a_client_drives_a_restarted_bridge_again_after_arming(tmp_path):
    """The new bridge's state messages count from 1 again: the client took them for old ones it had already
    returned, and every exchange failed ("not accepting commands") until the new count passed the old one."""
    bridge = BridgeChild(tmp_path / "bridge.stderr")
    bridge.start()
    try:
        with open_zenoh_robot([bridge.endpoint], [], ROBOT_ID, auto_arm=False) as robot:
            drive_again(robot)
            until = time.monotonic() + 8.0  # the first bridge's state count runs ahead of a fresh one's in the test
            while time.monotonic() < until:
                robot.exchange(stand_command())
            bridge.kill_and_restart(down_s=0.5)
            assert drive_again(robot) <= 3
            assert robot.read_state().tick > 0
            bridge.pause(1.5)  # the bridge's watchdog trips when it goes on: the client arms and drives again
            assert drive_again(robot) <= 3
    finally:
        bridge.close()
    assert bridge.starts == 2 and bridge.tracebacks() == []


def test_a_failed_bridge_start_says_so(tmp_path):
    bridge = BridgeChild(tmp_path / "bridge.stderr")
    bridge.argv.append("--no-such-flag")
    with pytest.raises(RuntimeError, match="did not start"):
        bridge.start()
    bridge.close()
