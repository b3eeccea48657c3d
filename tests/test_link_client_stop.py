"""A stop from this client ends an exchange in flight at once (the first half of the re-arm flake, issue 10).

Before, an exchange whose command the bridge refused (it was e-stopped
meanwhile) waited out the whole state timeout; the studio's loop sat in it
while the bridge's one-second wait for a first command after a re-arm ran out.
Here the state timeout is 60 s: only the stop can end the wait.
"""

from __future__ import annotations

import json
import subprocess
import threading

import pytest
from test_link_bridge import a1studio, bridge, observer, stand_command

from a1studio.link import protocol as p
from a1studio.link.client import ClientConfig, LinkError, ZenohRobot
from a1studio.link.config import LinkConfig


@pytest.mark.parametrize("stop", ["disarm", "estop"])
def test_disarm_or_estop_ends_an_exchange_in_flight(stop):
    rid = f"stop{stop}"
    with bridge(rid, "--pace", "lockstep") as (endpoint, _), observer(endpoint, rid) as obs:
        config = ClientConfig(robot_id=rid, link=LinkConfig(connect=[endpoint]), state_timeout_s=60.0)
        robot = ZenohRobot(config)
        try:
            robot.arm()
            for _ in range(50):
                robot.exchange(stand_command())
            obs.put("estop", p.pack_estop(1, "cli"))  # the bridge now refuses every command
            obs.wait_status(lambda s: s.estopped)
            errors: list[Exception] = []

            def exchange() -> None:
                try:
                    robot.exchange(stand_command())
                except LinkError as err:
                    errors.append(err)

            in_flight = threading.Thread(target=exchange, daemon=True)
            in_flight.start()
            in_flight.join(0.5)
            assert in_flight.is_alive()  # waiting for an acknowledgement that will not come
            getattr(robot, stop)()
            in_flight.join(10.0)
            assert not in_flight.is_alive(), "the exchange waited on after the stop"
            assert len(errors) == 1 and "disarmed or e-stopped" in str(errors[0])
        finally:
            robot.close()


def test_a_scenario_the_robot_stops_ends_cleanly_and_says_why():
    rid = "stopscenario"
    with bridge(rid, "--pace", "lockstep") as (endpoint, _), observer(endpoint, rid) as obs:
        ctrl = subprocess.Popen(
            a1studio(
                "scenario", "--robot", "zenoh", "--connect", endpoint, "--robot-id", rid, "--duration", "30", "--json"
            ),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 200, timeout_s=60.0)
            obs.put("estop", p.pack_estop(1, "cli"))
            out, err = ctrl.communicate(timeout=60)
        finally:
            if ctrl.poll() is None:
                ctrl.kill()
                ctrl.wait(timeout=5)
    assert ctrl.returncode == 1, err
    result = json.loads(out)
    assert "not accepting" in result["stopped_by_robot"] and 0 < result["simulated_s"] < 30
    assert len([line for line in err.splitlines() if line.strip()]) == 1 and "ended the run" in err
